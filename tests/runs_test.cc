// Two runs of one workdir, through the real binary: `diff`, `report --out`,
// `status --exit-code` and the report's comparison with the previous run.
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "testing/cli_runner.h"

namespace demoplan {
namespace {

namespace fs = std::filesystem;
using testing::Demoplan;

std::string Slurp(const fs::path& path) { return testing::Slurp(path.string()); }

std::string RunIdIn(const std::string& output) {
  std::smatch m;
  const std::regex id("run (\\d{8}T\\d{9}Z-\\d+): ");
  return std::regex_search(output, m, id) ? m[1].str() : "";
}

std::string FourDigits(double x) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.4g", x);
  return buffer;
}

class Runs : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::path(::testing::TempDir()) / ("runs_test_" + std::to_string(::getpid()));
    fs::remove_all(root_);
    fs::create_directories(root_);
    workdir_ = (root_ / "w").string();
  }
  void TearDown() override { fs::remove_all(root_); }
  std::string Run(const std::string& extra) {
    const auto r = Demoplan("run --quiet --dataset datasets/planar-slot --workdir '" + workdir_ +
                            "' " + extra);
    EXPECT_EQ(r.exit_code, 0) << r.output;
    return RunIdIn(r.output);
  }
  std::string W() const { return " --workdir '" + workdir_ + "'"; }
  fs::path root_;
  std::string workdir_;
};

TEST_F(Runs, TwoRunsWithAnotherKAreComparedExportedAndTheirStatusScripted) {
  const std::string first = Run("");
  ASSERT_FALSE(first.empty());
  const fs::path report = fs::path(workdir_) / "report";
  const std::string summary1 = Slurp(report / "summary.json");
  const std::string index1 = Slurp(report / "index.html");
  EXPECT_NE(index1.find("first report of this workdir"), std::string::npos);

  // status --exit-code: 0 when up to date, 1 when a parameter change makes stages stale.
  const std::string status = "status --exit-code --dataset datasets/planar-slot" + W();
  EXPECT_EQ(Demoplan(status).exit_code, 0);
  const auto stale = Demoplan(status + " --set neighbours.k=10");
  EXPECT_EQ(stale.exit_code, 1) << stale.output;
  EXPECT_NE(stale.output.find("stale"), std::string::npos) << stale.output;
  EXPECT_EQ(Demoplan("status --dataset datasets/planar-slot --set neighbours.k=10" + W()).exit_code,
            0)
      << "without --exit-code, stale is not a failure";

  // run --json: the run record on standard output, and nothing else there.
  const auto second_run = Demoplan("run --quiet --json --dataset datasets/planar-slot --workdir '" +
                                       workdir_ + "' --set neighbours.k=10",
                                   false);
  ASSERT_EQ(second_run.exit_code, 0) << second_run.output;
  const nlohmann::json record = nlohmann::json::parse(second_run.output);
  const std::string second = record.at("run_id").get<std::string>();
  EXPECT_EQ(record.at("status"), "ok");
  EXPECT_EQ(record.at("params").at("neighbours.k"), 10);
  EXPECT_EQ(nlohmann::json::parse(Slurp(fs::path(workdir_) / "runs" / (second + ".json"))), record);
  ASSERT_NE(first, second);
  const nlohmann::json s1 = nlohmann::json::parse(summary1);
  const nlohmann::json s2 = nlohmann::json::parse(Slurp(report / "summary.json"));
  const double r2_before = s1.at("residual_variance").at("isomap").at(1).get<double>();
  const double r2_after = s2.at("residual_variance").at("isomap").at(1).get<double>();
  ASSERT_NE(r2_before, r2_after) << "k = 8 and k = 10 should give other Isomap graphs";

  // The report of the second run compares itself with the first.
  const std::string index2 = Slurp(report / "index.html");
  EXPECT_NE(index2.find("Compared with the previous run"), std::string::npos);
  EXPECT_NE(index2.find(first), std::string::npos);
  EXPECT_NE(index2.find("neighbours.k"), std::string::npos);
  EXPECT_NE(index2.find("residual_variance.isomap.R(2)"), std::string::npos);

  // diff: the last two runs by default.
  const auto text = Demoplan("diff" + W());
  ASSERT_EQ(text.exit_code, 0) << text.output;
  EXPECT_TRUE(std::regex_search(text.output, std::regex("\\n  neighbours\\.k +8 +10\\n")))
      << text.output;
  EXPECT_TRUE(std::regex_search(
      text.output, std::regex("residual_variance\\.isomap\\.R\\(2\\) +" +
                              std::regex_replace(FourDigits(r2_before), std::regex("\\."), "\\.") +
                              " +" +
                              std::regex_replace(FourDigits(r2_after), std::regex("\\."), "\\."))))
      << text.output;
  EXPECT_EQ(text.output.find("denoise.smoother"), std::string::npos) << "only what differs";

  const auto json = Demoplan("diff --json " + first.substr(0, 19) + " " + second + W(), false);
  ASSERT_EQ(json.exit_code, 0) << json.output;
  const nlohmann::json diff = nlohmann::json::parse(json.output);
  EXPECT_EQ(diff.at("a").at("run"), first);
  EXPECT_EQ(diff.at("params").at("neighbours.k").at("a"), 8);
  EXPECT_EQ(diff.at("params").at("neighbours.k").at("b"), 10);
  EXPECT_EQ(diff.at("params").size(), 1u) << diff.at("params").dump();
  const nlohmann::json& r2 = diff.at("metrics").at("residual_variance.isomap.R(2)");
  EXPECT_EQ(r2.at("a").get<double>(), r2_before);
  EXPECT_EQ(r2.at("b").get<double>(), r2_after);
  for (const auto& [name, row] : diff.at("metrics").items()) {
    EXPECT_NE(row.at("a"), row.at("b")) << name << " did not move";
  }

  // report RUN --out: the first run's report, as it was written then.
  const fs::path out = root_ / "first-report";
  const auto exported = Demoplan("report " + first + " --out '" + out.string() + "'" + W());
  ASSERT_EQ(exported.exit_code, 0) << exported.output;
  EXPECT_EQ(Slurp(out / "summary.json"), summary1);
  EXPECT_EQ(Slurp(out / "index.html"), index1);
  for (const auto& entry : fs::directory_iterator(report)) {
    EXPECT_TRUE(fs::exists(out / entry.path().filename())) << entry.path().filename();
  }
  // Exported again over itself: an earlier export may be replaced.
  EXPECT_EQ(Demoplan("report " + first + " --out '" + out.string() + "'" + W()).exit_code, 0);

  // A folder of other files is left alone.
  const fs::path mine = root_ / "mine";
  fs::create_directories(mine);
  std::ofstream(mine / "keep.txt") << "mine\n";
  const auto refused = Demoplan("report --out '" + mine.string() + "'" + W());
  EXPECT_EQ(refused.exit_code, 2) << refused.output;
  EXPECT_NE(refused.output.find("other files than a demoplan report"), std::string::npos)
      << refused.output;
  EXPECT_EQ(Slurp(mine / "keep.txt"), "mine\n");

  // stage --in ROLE=FILE: by upstream stage or unique artifact type, in any order.
  std::map<std::string, std::string> file_of, hash_of;
  for (const auto& st : record.at("stages")) {
    file_of[st.at("name")] = (fs::path(workdir_) / "store" / st.at("type").get<std::string>() /
                              (st.at("key").get<std::string>() + ".h5"))
                                 .string();
    hash_of[st.at("name")] = st.at("content_hash");
  }
  const std::string embed_out = (root_ / "embed.h5").string();
  const auto named = Demoplan("stage embed.isomap --set neighbours.k=10 --in neighbours.isomap='" +
                              file_of.at("neighbours.isomap") + "' --in trajectories='" +
                              file_of.at("denoise") + "' --out '" + embed_out + "'");
  ASSERT_EQ(named.exit_code, 0) << named.output;
  EXPECT_NE(named.output.find("content " + hash_of.at("embed.isomap").substr(0, 12)),
            std::string::npos)
      << named.output;
  const auto mixed = Demoplan("stage embed.isomap --in neighbours.isomap='" +
                              file_of.at("neighbours.isomap") + "' --in '" + file_of.at("denoise") +
                              "' --out '" + embed_out + "'");
  EXPECT_EQ(mixed.exit_code, 2) << mixed.output;
  EXPECT_NE(mixed.output.find("denoise=FILE (trajectories)"), std::string::npos) << mixed.output;
  // The planning embedding is the one planning.embedding names: lift takes
  // embed.stisomap by default, and refuses it as embed.isomap's role.
  const std::string lift_out = (root_ / "lift.h5").string();
  const auto lift = Demoplan("stage lift --in ingest='" + file_of.at("ingest") +
                             "' --in embedding='" + file_of.at("embed.stisomap") +
                             "' --in denoise='" + file_of.at("denoise") + "' --out '" + lift_out + "'");
  ASSERT_EQ(lift.exit_code, 0) << lift.output;
  EXPECT_NE(lift.output.find("content " + hash_of.at("lift").substr(0, 12)), std::string::npos)
      << lift.output;
  const auto wrong = Demoplan("stage lift --in ingest='" + file_of.at("ingest") +
                              "' --in embed.isomap='" + file_of.at("embed.isomap") +
                              "' --in denoise='" + file_of.at("denoise") + "' --out '" + lift_out + "'");
  EXPECT_EQ(wrong.exit_code, 2) << wrong.output;
  EXPECT_NE(wrong.output.find("embed.stisomap=FILE (embedding)"), std::string::npos) << wrong.output;

  const auto unknown = Demoplan("diff 1999 " + second + W());
  EXPECT_EQ(unknown.exit_code, 2) << unknown.output;
  EXPECT_NE(unknown.output.find(second), std::string::npos) << "names the runs there are";
}

TEST_F(Runs, DiffAndReportNeedFinishedRuns) {
  const auto none = Demoplan("diff" + W());
  EXPECT_EQ(none.exit_code, 2) << none.output;
  EXPECT_NE(none.output.find("needs two"), std::string::npos) << none.output;
  const auto no_report = Demoplan("report --out '" + (root_ / "r").string() + "'" + W());
  EXPECT_EQ(no_report.exit_code, 2) << no_report.output;
  EXPECT_FALSE(fs::exists(root_ / "r"));
}

}  // namespace
}  // namespace demoplan
