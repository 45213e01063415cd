// `demoplan assess` through the binary: on a dataset it runs what it
// needs, prints the tables and the baselines, writes JSON, and scores new
// sessions against the run's model.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "testing/cli_runner.h"

namespace demoplan {
namespace {

namespace fs = std::filesystem;
using testing::Demoplan;

#define EXPECT_CONTAINS(text, part) \
  EXPECT_NE(std::string(text).find(part), std::string::npos) << "output: " << (text)

class AssessCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    workdir_ = (fs::temp_directory_path() / ("demoplan_assess_cli_" + std::to_string(::getpid()))).string();
    fs::remove_all(workdir_);
    first_ = Demoplan("assess --dataset datasets/wam-touch3 --workdir " + workdir_);
  }
  static void TearDownTestSuite() { fs::remove_all(workdir_); }
  static nlohmann::json Json(const std::string& args) {
    const auto r = Demoplan(args);
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return nlohmann::json::parse(r.output);
  }
  static std::string workdir_;
  static testing::CommandResult first_;
};
std::string AssessCli::workdir_;
testing::CommandResult AssessCli::first_;

TEST_F(AssessCli, OnADatasetItRunsWhatItNeedsAndPrintsTheBaselines) {
  ASSERT_EQ(first_.exit_code, 0) << first_.output;
  EXPECT_CONTAINS(first_.output, "assess      computed");
  EXPECT_CONTAINS(first_.output, "rank  demonstrator");
  EXPECT_CONTAINS(first_.output, "each feature's share of the score");
  EXPECT_CONTAINS(first_.output, "each feature alone and combined");
  EXPECT_CONTAINS(first_.output, "combined score");
  EXPECT_CONTAINS(first_.output, "supervised (held out)");
  EXPECT_CONTAINS(first_.output, "AUC (highest level against lowest): the combined score's");
  // Nothing past the assessment was run.
  EXPECT_EQ(first_.output.find("regions"), std::string::npos);
  // A second time everything is reused.
  const auto again = Demoplan("assess --dataset datasets/wam-touch3 --workdir " + workdir_);
  EXPECT_EQ(again.exit_code, 0);
  EXPECT_CONTAINS(again.output, "assess      reused");
}

TEST_F(AssessCli, JsonHoldsTheTableTheFeaturesAndTheVerdict) {
  const nlohmann::json j = Json("assess --workdir " + workdir_ + " --json");
  ASSERT_EQ(j["demonstrators"].size(), 6u);
  for (const auto& d : j["demonstrators"]) {
    for (const char* key : {"demonstrator", "sessions", "label", "score", "level", "features", "contributions"}) {
      EXPECT_TRUE(d.contains(key)) << key;
    }
    EXPECT_TRUE(d["features"].contains("task_time"));
  }
  ASSERT_FALSE(j["features"].empty());
  for (const auto& f : j["features"]) {
    EXPECT_TRUE(f.contains("auc"));
    EXPECT_TRUE(f.contains("spearman_level"));
    EXPECT_TRUE(f.contains("spearman_rating"));
  }
  EXPECT_EQ(j["sessions"].size(), 12u);
  EXPECT_TRUE(j["auc"].is_number());
  EXPECT_TRUE(j["supervised"]["accuracy"].is_number());
  EXPECT_EQ(j["supervised"]["folds"], 6);
  EXPECT_FALSE(j["verdict"].get<std::string>().empty());
  EXPECT_TRUE(j["feature_formulas"].contains("sparc"));
}

TEST_F(AssessCli, ADemonstratorsOwnSessionsScoreAsInTheTable) {
  const nlohmann::json table = Json("assess --workdir " + workdir_ + " --json");
  double stored = std::nan("");
  for (const auto& d : table["demonstrators"]) {
    if (d["demonstrator"] == "novice2") stored = d["score"].get<double>();
  }
  const nlohmann::json s = Json("assess --workdir " + workdir_ +
                                " --session datasets/wam-touch3/sessions/novice2_s1.csv"
                                " --session datasets/wam-touch3/sessions/novice2_s2.csv --demonstrator novice2 --json");
  EXPECT_NEAR(s["score"].get<double>(), stored, 1e-9);
  EXPECT_EQ(s["sessions"].size(), 2u);
  EXPECT_TRUE(s["supervised_score"].is_number());
  // One session: scored without the features of a set of sessions.
  const auto one = Demoplan("assess --workdir " + workdir_ + " --session datasets/wam-touch3/sessions/expert1_s1.csv");
  EXPECT_EQ(one.exit_code, 0) << one.output;
  EXPECT_CONTAINS(one.output, "would rank");
  EXPECT_CONTAINS(one.output, "one session: residual and variability");
}

TEST_F(AssessCli, ABadSessionFileIsNamed) {
  const fs::path bad = fs::path(workdir_) / "bad.csv";
  std::ofstream(bad) << "time,wam_j1,wam_j2\n0,0,0\n0.01,0,0\n";
  const auto r = Demoplan("assess --workdir " + workdir_ + " --session " + bad.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_CONTAINS(r.output, bad.string() + ":1");
  EXPECT_CONTAINS(r.output, "lacks channel 'wam_j3'");
  const auto missing = Demoplan("assess --workdir " + workdir_ + " --session /nonexistent/s.csv");
  EXPECT_EQ(missing.exit_code, 2) << missing.output;
  EXPECT_CONTAINS(missing.output, "/nonexistent/s.csv");
  const auto unused = Demoplan("assess --workdir " + workdir_ + " --set assess.clip=2");
  EXPECT_EQ(unused.exit_code, 2) << unused.output;
  EXPECT_CONTAINS(unused.output, "give --dataset too");
}

TEST(AssessParams, ListTheFeatureFormulas) {
  const auto r = Demoplan("params assess");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_CONTAINS(r.output, "assess.score_features");
  EXPECT_CONTAINS(r.output, "features (each per session and per demonstrator):");
  for (const char* f : {"residual:", "task_time [s]:", "idle_time [s]:", "economy:", "sparc:", "ldlj:",
                        "submovements:", "variability:", "spread:", "tremor:", "path_length:<group>:", "score:",
                        "supervised:"}) {
    EXPECT_CONTAINS(r.output, f);
  }
}

}  // namespace
}  // namespace demoplan
