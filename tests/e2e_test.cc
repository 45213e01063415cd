// The default pipeline end to end, through the command line, on the
// embedded dataset: reuse, re-runs after a change, the report's summary,
// the store's integrity, and kill -9 in the middle of a run.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <random>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "testing/cli_runner.h"

namespace demoplan {
namespace {

using testing::Demoplan;
namespace fs = std::filesystem;

nlohmann::json ReadJson(const fs::path& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

nlohmann::json NewestRecord(const fs::path& workdir) {
  std::vector<fs::path> records;
  for (const auto& e : fs::directory_iterator(workdir / "runs")) records.push_back(e.path());
  std::sort(records.begin(), records.end());
  return ReadJson(records.back());
}

std::map<std::string, nlohmann::json> ByStage(const nlohmann::json& record) {
  std::map<std::string, nlohmann::json> out;
  for (const auto& s : record["stages"]) out[s["name"]] = s;
  return out;
}

class EndToEnd : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = fs::temp_directory_path() / ("demoplan_e2e_" + std::to_string(::getpid()));
    fs::remove_all(root_);
    fs::create_directories(root_);
    first_ = Demoplan("run --quiet --workdir " + Work().string());
  }
  static void TearDownTestSuite() { fs::remove_all(root_); }
  static fs::path Work() { return root_ / "work"; }

  static fs::path root_;
  static testing::CommandResult first_;
};
fs::path EndToEnd::root_;
testing::CommandResult EndToEnd::first_;

TEST_F(EndToEnd, DefaultRunSucceedsAndWritesTheReport) {
  ASSERT_EQ(first_.exit_code, 0) << first_.output;
  EXPECT_NE(first_.output.find("report: "), std::string::npos) << first_.output;
  EXPECT_TRUE(fs::exists(Work() / "report" / "index.html"));
  const auto record = NewestRecord(Work());
  EXPECT_EQ(record["status"], "ok");
  EXPECT_EQ(record["stages"].size(), 14u);
  for (const auto& s : record["stages"]) EXPECT_TRUE(s["computed"].get<bool>()) << s["name"];
}

TEST_F(EndToEnd, SummaryHoldsTheContractFigures) {
  ASSERT_EQ(first_.exit_code, 0) << first_.output;
  const auto summary = ReadJson(Work() / "report" / "summary.json");
  for (const char* key : {"residual_variance", "residual_variance_by_group", "elbow", "stages",
                          "regions", "plans", "assessment"}) {
    ASSERT_TRUE(summary.contains(key)) << key;
  }
  for (const char* method : {"svd", "isomap", "stisomap"}) {
    ASSERT_TRUE(summary["residual_variance"].contains(method)) << method;
    const auto& rv = summary["residual_variance"][method];
    ASSERT_GE(rv.size(), 2u);
    for (const auto& r : rv) {
      EXPECT_GE(r.get<double>(), -1e-9);
      EXPECT_LE(r.get<double>(), 1.0 + 1e-9);
    }
    EXPECT_TRUE(summary["elbow"].contains(method)) << method;
  }
  EXPECT_EQ(summary["stages"].size(), 14u);
  for (const char* key : {"count", "coverage", "invariant_violations"}) {
    EXPECT_TRUE(summary["regions"].contains(key)) << key;
  }
  EXPECT_EQ(summary["regions"]["invariant_violations"], 0);
  for (const char* key : {"attempted", "succeeded", "margins", "lengths"}) {
    EXPECT_TRUE(summary["plans"].contains(key)) << key;
  }
  // Every plan from a demonstration start or a safe cell has every lifted
  // sample inside the safe area and the joint limits, or it would not count.
  EXPECT_GT(summary["plans"]["attempted"].get<int>(), 0);
  EXPECT_EQ(summary["plans"]["succeeded"], summary["plans"]["attempted"]);
  ASSERT_FALSE(summary["assessment"].empty());
  for (const auto& a : summary["assessment"]) {
    for (const char* key : {"demonstrator", "sessions", "label", "score", "level"}) {
      EXPECT_TRUE(a.contains(key)) << key;
    }
  }
}

TEST_F(EndToEnd, StIsomapLosesLessThanIsomapAtTwoDimensions) {
  ASSERT_EQ(first_.exit_code, 0) << first_.output;
  const auto rv = ReadJson(Work() / "report" / "summary.json")["residual_variance"];
  EXPECT_LT(rv["stisomap"][1].get<double>(), rv["isomap"][1].get<double>());
}

TEST_F(EndToEnd, SecondRunReusesEveryStage) {
  ASSERT_EQ(first_.exit_code, 0) << first_.output;
  const auto again = Demoplan("run --quiet --workdir " + Work().string());
  ASSERT_EQ(again.exit_code, 0) << again.output;
  const auto record = NewestRecord(Work());
  for (const auto& s : record["stages"]) EXPECT_TRUE(s["reused"].get<bool>()) << s["name"];
  const auto status = Demoplan("status --json --workdir " + Work().string());
  ASSERT_EQ(status.exit_code, 0) << status.output;
  EXPECT_TRUE(nlohmann::json::parse(status.output)["up_to_date"].get<bool>());
}

TEST_F(EndToEnd, DownstreamChangeReRunsOnlyItsStageAndDependants) {
  ASSERT_EQ(first_.exit_code, 0) << first_.output;
  const fs::path work = root_ / "downstream";
  fs::create_directories(work);
  fs::copy(Work(), work, fs::copy_options::recursive | fs::copy_options::overwrite_existing);
  fs::remove(work / "lock");
  const auto before = ByStage(NewestRecord(work));
  const std::string old_waypoint = before.at("regions")["params"]["regions.waypoint"];
  const std::string new_waypoint = old_waypoint == "nearest" ? "centre" : "nearest";
  const auto r = Demoplan("run --workdir " + work.string() +
                          " --set regions.waypoint=" + new_waypoint);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("regions: re-run (regions.waypoint " + old_waypoint + " -> " +
                          new_waypoint + ")"),
            std::string::npos)
      << r.output;
  const auto after = ByStage(NewestRecord(work));
  for (const char* upstream : {"ingest", "denoise", "neighbours.isomap", "neighbours.stisomap",
                               "embed.svd", "embed.isomap", "embed.stisomap", "residual", "assess",
                               "lift", "safeset"}) {
    EXPECT_TRUE(after.at(upstream)["reused"].get<bool>()) << upstream;
  }
  EXPECT_TRUE(after.at("regions")["computed"].get<bool>());
  EXPECT_EQ(after.at("regions")["param_diff"],
            nlohmann::json::array({"regions.waypoint " + old_waypoint + " -> " + new_waypoint}));
}

TEST_F(EndToEnd, VerifyFindsAFlippedByte) {
  ASSERT_EQ(first_.exit_code, 0) << first_.output;
  const fs::path work = root_ / "flip";
  fs::create_directories(work);
  fs::copy(Work(), work, fs::copy_options::recursive | fs::copy_options::overwrite_existing);
  EXPECT_EQ(Demoplan("verify --workdir " + work.string()).exit_code, 0);
  const std::string key = ByStage(NewestRecord(work)).at("embed.stisomap")["key"];
  const fs::path file = work / "store" / "embedding" / (key + ".h5");
  const auto size = fs::file_size(file);
  std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
  f.seekg(static_cast<std::streamoff>(size * 3 / 4));
  char c = 0;
  f.get(c);
  f.seekp(static_cast<std::streamoff>(size * 3 / 4));
  f.put(static_cast<char>(c ^ 0x40));
  f.close();
  const auto r = Demoplan("verify --workdir " + work.string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find(file.string()), std::string::npos) << r.output;
  const auto inspect = Demoplan("inspect " + (work / "store" / "trajectories").string() + "/" +
                                ByStage(NewestRecord(work)).at("ingest")["key"].get<std::string>() +
                                ".h5");
  EXPECT_EQ(inspect.exit_code, 0) << inspect.output;
  EXPECT_NE(inspect.output.find("schema        trajectories v1"), std::string::npos) << inspect.output;
}

// kill -9 at a few moments of a cold run; the next run completes and every
// stage's output agrees with the clean run's.
TEST_F(EndToEnd, KillNineMidRunThenTheNextRunAgreesWithACleanOne) {
  ASSERT_EQ(first_.exit_code, 0) << first_.output;
  const auto clean = ByStage(NewestRecord(Work()));
  const fs::path work = root_ / "killed";
  for (int delay_ms : {150, 600, 1500}) {
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      ::execl(DEMOPLAN_BINARY, DEMOPLAN_BINARY, "run", "--quiet", "--dataset",
              (fs::path(DEMOPLAN_SOURCE_DIR) / "datasets" / "wam-touch3").c_str(), "--workdir",
              work.c_str(), static_cast<char*>(nullptr));
      ::_exit(127);
    }
    ::usleep(static_cast<useconds_t>(delay_ms) * 1000);
    ::kill(child, SIGKILL);
    ::waitpid(child, nullptr, 0);
  }
  const auto r = Demoplan("run --quiet --workdir " + work.string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const auto& [name, s] : ByStage(NewestRecord(work))) {
    EXPECT_EQ(s["content_hash"], clean.at(name)["content_hash"]) << name;
  }
  EXPECT_EQ(Demoplan("verify --workdir " + work.string()).exit_code, 0);
}

}  // namespace
}  // namespace demoplan
