// `demoplan plan` through the real binary, on a workdir whose newest run
// record points at artifacts of a small synthetic world.
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "pipeline/store.h"
#include "testing/plan_test_world.h"

namespace demoplan {
namespace {

namespace fs = std::filesystem;

struct Result {
  int exit_code = -1;
  std::string output;  // stdout and stderr
};

Result Demoplan(const std::string& arguments) {
  const std::string command = std::string("'") + DEMOPLAN_BINARY + "' " + arguments + " 2>&1";
  Result result;
  FILE* pipe = popen(command.c_str(), "r");
  char buffer[4096];
  while (std::fgets(buffer, sizeof buffer, pipe) != nullptr) result.output += buffer;
  const int status = pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

std::string Join(const Eigen::VectorXd& q) {
  std::ostringstream text;
  text.precision(17);
  for (Eigen::Index j = 0; j < q.size(); ++j) text << (j ? "," : "") << q(j);
  return text.str();
}

class CliPlan : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // ctest runs each test in its own process, possibly at once: one folder each.
    workdir_ = new std::string(::testing::TempDir() + "/cli_plan_workdir_" + std::to_string(::getpid()));
    fs::remove_all(*workdir_);
    world_ = new plan_test::World(plan_test::MakeWorld());
    Store store(*workdir_);
    nlohmann::json stages = nlohmann::json::array();
    auto put = [&](const std::string& stage, Artifact artifact) {
      // The store trusts an artifact filed under the key its header gives.
      artifact.header().stage = stage;
      const std::string key = CacheKeyOf(artifact.header());
      store.Put(artifact.type(), key, artifact);
      stages.push_back({{"name", stage}, {"type", artifact.type()}, {"key", key}});
    };
    put("denoise", world_->trajectories.ToArtifact());
    put("lift", world_->lift.ToArtifact());
    put("regions", world_->regions.ToArtifact());
    store.WriteRunRecord("20260101T000000000Z-1",
                         {{"status", "ok"},
                          {"stages", stages},
                          {"params", {{"plan.policy", "refuse"}, {"planning.embedding", "stisomap"}}}});
  }
  static void TearDownTestSuite() {
    fs::remove_all(*workdir_);
    delete workdir_;
    delete world_;
  }
  static std::string* workdir_;
  static plan_test::World* world_;
};

std::string* CliPlan::workdir_ = nullptr;
plan_test::World* CliPlan::world_ = nullptr;

TEST_F(CliPlan, PlansFromADemonstrationStartAndWritesTheTrajectoryCsv) {
  const std::string out = *workdir_ + "/plan.csv";
  const Eigen::VectorXd q = world_->trajectories.sessions[3].q.row(0).transpose();
  const Result r = Demoplan("plan --workdir '" + *workdir_ + "' --from " + Join(q) + " --out '" +
                            out + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream csv(out);
  std::string header, first;
  std::getline(csv, header);
  std::getline(csv, first);
  EXPECT_EQ(header, "time,j1,j2,j3,j4,j5,j6,j7");
  EXPECT_EQ(first.substr(0, 2), "0,");
  int rows = 1;
  for (std::string line; std::getline(csv, line);) ++rows;
  EXPECT_GT(rows, 10);
  EXPECT_NE(r.output.find("regions"), std::string::npos) << r.output;
}

TEST_F(CliPlan, StartOutsideTheDemonstratedAreaIsRefusedWithExitCode3) {
  Eigen::VectorXd q = plan_test::Sheet(0.0, -0.5);
  q(6) += 1.0;
  const std::string out = *workdir_ + "/refused.csv";
  const Result r = Demoplan("plan --workdir '" + *workdir_ + "' --from " + Join(q) + " --out '" +
                            out + "'");
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("outside the demonstrated area"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("operator must guide the arm"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(CliPlan, NearestRegionPolicyPlansFromOutside) {
  Eigen::VectorXd q = plan_test::Sheet(0.0, -0.5);
  q(6) += 0.3;
  const Result r = Demoplan("plan --workdir '" + *workdir_ + "' --policy nearest-region --from " +
                            Join(q));
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("policy nearest-region"), std::string::npos) << r.output;
}

TEST_F(CliPlan, MalformedStartIsABadInputWithExitCode2) {
  const Result wrong_count = Demoplan("plan --workdir '" + *workdir_ + "' --from 0.1,0.2");
  EXPECT_EQ(wrong_count.exit_code, 2) << wrong_count.output;
  EXPECT_NE(wrong_count.output.find("--from"), std::string::npos) << wrong_count.output;
  const Result not_number =
      Demoplan("plan --workdir '" + *workdir_ + "' --from 0,0,0,x,0,0,0");
  EXPECT_EQ(not_number.exit_code, 2) << not_number.output;
  const Result no_start = Demoplan("plan --workdir '" + *workdir_ + "'");
  EXPECT_EQ(no_start.exit_code, 2) << no_start.output;
  const Result no_run = Demoplan("plan --workdir '" + *workdir_ + "/nothing' --from 0,0,0,0,0,0,0");
  EXPECT_EQ(no_run.exit_code, 2) << no_run.output;
}

TEST_F(CliPlan, FromFilePlansEveryRow) {
  const std::string starts = *workdir_ + "/starts.csv";
  {
    std::ofstream f(starts);
    f << "j1,j2,j3,j4,j5,j6,j7\n";
    f << Join(world_->trajectories.sessions[1].q.row(0).transpose()) << "\n";
    f << Join(world_->trajectories.sessions[5].q.row(0).transpose()) << "\n";
  }
  const Result r = Demoplan("plan --workdir '" + *workdir_ + "' --from-file '" + starts + "'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("plan,time,j1"), std::string::npos) << r.output.substr(0, 200);
  EXPECT_NE(r.output.find("\n2,"), std::string::npos);
}

TEST_F(CliPlan, FromFilePlansEveryRowPastARefusedOneAndReportsEachOutcome) {
  const std::string starts = *workdir_ + "/mixed.csv";
  Eigen::VectorXd outside = plan_test::Sheet(0.0, -0.5);
  outside(6) += 1.0;
  {
    std::ofstream f(starts);
    f << "j1,j2,j3,j4,j5,j6,j7\n";
    f << Join(world_->trajectories.sessions[1].q.row(0).transpose()) << "\n";
    f << Join(outside) << "\n";
    f << Join(world_->trajectories.sessions[5].q.row(0).transpose()) << "\n";
  }
  const std::string out = *workdir_ + "/mixed_plans.csv";
  const Result r = Demoplan("plan --workdir '" + *workdir_ + "' --from-file '" + starts +
                            "' --out '" + out + "'");
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("plan 2 (line 3): refused"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("plan 3 (line 4): "), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("2 of 3 starts planned; 1 refused"), std::string::npos) << r.output;
  // The plans that could be made are written, numbered by their row.
  std::ifstream csv(out);
  std::set<std::string> numbers;
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line.substr(0, 10), "plan,time,");
  while (std::getline(csv, line)) numbers.insert(line.substr(0, line.find(',')));
  EXPECT_EQ(numbers, (std::set<std::string>{"1", "3"}));

  const std::string command = std::string("'") + DEMOPLAN_BINARY + "' plan --json --workdir '" +
                              *workdir_ + "' --from-file '" + starts + "' 2>/dev/null";
  FILE* pipe = popen(command.c_str(), "r");
  std::string text;
  char buffer[4096];
  while (std::fgets(buffer, sizeof buffer, pipe) != nullptr) text += buffer;
  EXPECT_EQ(WEXITSTATUS(pclose(pipe)), 3);
  const nlohmann::json outcomes = nlohmann::json::parse(text);
  ASSERT_EQ(outcomes.size(), 3u);
  EXPECT_EQ(outcomes[0].at("outcome"), "planned");
  EXPECT_EQ(outcomes[1].at("outcome"), "refused");
  EXPECT_EQ(outcomes[1].at("line"), 3);
  EXPECT_FALSE(outcomes[1].at("reason").get<std::string>().empty());
  EXPECT_GT(outcomes[2].at("samples").get<int>(), 10);
}

}  // namespace
}  // namespace demoplan
