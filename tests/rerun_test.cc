// Fine-grained re-runs through the real binary: one stage per graph and per
// embedding, and planning stages that read only the embedding they plan in,
// so a parameter re-runs exactly the stages that read it (directly or
// through an input whose content it changed).
#include <unistd.h>

#include <filesystem>
#include <map>
#include <set>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "testing/cli_runner.h"

namespace demoplan {
namespace {

namespace fs = std::filesystem;
using testing::Demoplan;

// The run record printed by `run --json`.
nlohmann::json RunJson(const fs::path& workdir, const std::string& sets) {
  const auto r = Demoplan("run --quiet --json --dataset datasets/planar-slot --workdir '" +
                              workdir.string() + "' " + sets,
                          false);
  EXPECT_EQ(r.exit_code, 0) << r.output;
  return r.exit_code == 0 ? nlohmann::json::parse(r.output) : nlohmann::json::object();
}

std::set<std::string> Computed(const nlohmann::json& record) {
  std::set<std::string> names;
  for (const auto& s : record.value("stages", nlohmann::json::array())) {
    if (s.at("computed").get<bool>()) names.insert(s.at("name").get<std::string>());
  }
  return names;
}

std::set<std::string> Reused(const nlohmann::json& record) {
  std::set<std::string> names;
  for (const auto& s : record.value("stages", nlohmann::json::array())) {
    if (s.at("reused").get<bool>()) names.insert(s.at("name").get<std::string>());
  }
  return names;
}

nlohmann::json StageOf(const nlohmann::json& record, const std::string& name) {
  for (const auto& s : record.at("stages")) {
    if (s.at("name") == name) return s;
  }
  ADD_FAILURE() << "no stage " << name;
  return nlohmann::json::object();
}

const std::set<std::string> kPlanning = {"lift", "safeset", "regions", "plan"};

class Rerun : public ::testing::Test {
 protected:
  // One default run (planning.embedding = stisomap, no spatial ST edges),
  // copied into each test's own workdir.
  static void SetUpTestSuite() {
    base_ = fs::path(::testing::TempDir()) / ("rerun_test_" + std::to_string(::getpid()));
    fs::remove_all(base_);
    first_ = RunJson(base_ / "base", "");
  }
  static void TearDownTestSuite() { fs::remove_all(base_); }
  fs::path Copy(const std::string& name) const {
    const fs::path to = base_ / name;
    fs::copy(base_ / "base", to, fs::copy_options::recursive);
    return to;
  }
  static fs::path base_;
  static nlohmann::json first_;
};
fs::path Rerun::base_;
nlohmann::json Rerun::first_;

TEST_F(Rerun, FirstRunComputesOneStagePerGraphAndPerEmbedding) {
  EXPECT_EQ(Computed(first_),
            (std::set<std::string>{"ingest", "denoise", "neighbours.isomap", "neighbours.stisomap",
                                   "embed.svd", "embed.isomap", "embed.stisomap", "residual",
                                   "assess", "lift", "safeset", "regions", "plan", "report"}));
  // Each stage's key holds only the parameters it reads: the ST graph
  // without spatial edges does not read neighbours.k, SVD reads only the
  // dimension.
  EXPECT_FALSE(StageOf(first_, "neighbours.stisomap").at("params").contains("neighbours.k"));
  EXPECT_TRUE(StageOf(first_, "neighbours.isomap").at("params").contains("neighbours.k"));
  EXPECT_EQ(StageOf(first_, "embed.svd").at("params"), nlohmann::json({{"embed.dims", 10}}));
  // lift plans in ST-Isomap: its input is that embedding's artifact.
  EXPECT_EQ(StageOf(first_, "lift").at("inputs")[0], StageOf(first_, "embed.stisomap").at("content_hash"));
}

TEST_F(Rerun, NeighboursKReRunsTheIsomapBranchAndNoPlanningStage) {
  const nlohmann::json second = RunJson(Copy("k"), "--set neighbours.k=10");
  EXPECT_EQ(Computed(second),
            (std::set<std::string>{"neighbours.isomap", "embed.isomap", "residual", "report"}));
  for (const auto& stage : kPlanning) EXPECT_TRUE(Reused(second).count(stage)) << stage;
  for (const char* stage : {"neighbours.stisomap", "embed.stisomap", "embed.svd", "assess"}) {
    EXPECT_TRUE(Reused(second).count(stage)) << stage;
    EXPECT_EQ(StageOf(second, stage).at("key"), StageOf(first_, stage).at("key")) << stage;
  }
  EXPECT_EQ(StageOf(second, "neighbours.isomap").at("param_diff"),
            nlohmann::json::array({"neighbours.k 8 -> 10"}));
}

// Stages load their inputs on several threads; HDF5's own error printing
// must be off on each (a failed probe printed an HDF5-DIAG block).
TEST_F(Rerun, ReusingArtifactsPrintsNothingOfHdf5sOwn) {
  const auto r = Demoplan("run --dataset datasets/planar-slot --workdir '" + Copy("quiet").string() +
                          "' --set neighbours.k=10");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("reused"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("HDF5"), std::string::npos) << r.output;
}

TEST_F(Rerun, AnStIsomapParameterReRunsThePlanningHalfAndNotTheIsomapBranch) {
  const nlohmann::json second = RunJson(Copy("st"), "--set neighbours.st_c_ctn=20");
  EXPECT_EQ(Computed(second),
            (std::set<std::string>{"neighbours.stisomap", "embed.stisomap", "residual", "assess",
                                   "lift", "safeset", "regions", "plan", "report"}));
  for (const char* stage : {"ingest", "denoise", "neighbours.isomap", "embed.isomap", "embed.svd"}) {
    EXPECT_TRUE(Reused(second).count(stage)) << stage;
  }
}

TEST_F(Rerun, WithSpatialStEdgesNeighboursKReachesTheStGraph) {
  const fs::path work = Copy("spatial");
  // The graphs are what this is about: --until neighbours builds both.
  const nlohmann::json on = RunJson(work, "--until neighbours --set neighbours.st_spatial_edges=true");
  EXPECT_TRUE(Computed(on).count("neighbours.stisomap"));
  EXPECT_TRUE(Reused(on).count("neighbours.isomap"));
  EXPECT_EQ(StageOf(on, "neighbours.stisomap").at("params").at("neighbours.k"), 8);
  EXPECT_EQ(Reused(on), (std::set<std::string>{"ingest", "denoise", "neighbours.isomap"}));
  const nlohmann::json k =
      RunJson(work, "--until neighbours --set neighbours.st_spatial_edges=true --set neighbours.k=10");
  EXPECT_EQ(Computed(k), (std::set<std::string>{"neighbours.isomap", "neighbours.stisomap"}));
  EXPECT_EQ(StageOf(k, "neighbours.stisomap").at("param_diff"),
            nlohmann::json::array({"neighbours.k 8 -> 10"}));
}

TEST_F(Rerun, PlanningInIsomapReadsThatEmbeddingAndFollowsK) {
  const fs::path work = Copy("isomap");
  // Every embedding is already there: only the planning half moves.
  const nlohmann::json isomap = RunJson(work, "--set planning.embedding=isomap");
  for (const char* stage : {"embed.svd", "embed.isomap", "embed.stisomap", "residual", "assess"}) {
    EXPECT_TRUE(Reused(isomap).count(stage)) << stage;
  }
  for (const auto& stage : kPlanning) EXPECT_TRUE(Computed(isomap).count(stage)) << stage;
  EXPECT_EQ(StageOf(isomap, "lift").at("inputs")[0], StageOf(first_, "embed.isomap").at("content_hash"));
  EXPECT_EQ(StageOf(isomap, "lift").at("param_diff"),
            nlohmann::json::array({"planning.embedding stisomap -> isomap"}));
  const nlohmann::json k = RunJson(work, "--set planning.embedding=isomap --set neighbours.k=10");
  for (const auto& stage : kPlanning) EXPECT_TRUE(Computed(k).count(stage)) << stage;
  EXPECT_TRUE(Reused(k).count("embed.stisomap"));
  EXPECT_TRUE(Reused(k).count("assess"));
}

TEST_F(Rerun, StatusNamesTheStagesAParameterMakesStale) {
  const fs::path work = base_ / "base";
  const auto r = Demoplan("status --json --dataset datasets/planar-slot --workdir '" + work.string() +
                              "' --set neighbours.k=10",
                          false);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::set<std::string> stale;
  const nlohmann::json status = nlohmann::json::parse(r.output);
  for (const auto& s : status.at("stages")) {
    if (s.at("state") == "stale") stale.insert(s.at("name").get<std::string>());
  }
  EXPECT_EQ(stale, (std::set<std::string>{"neighbours.isomap", "embed.isomap", "residual", "report"}))
      << r.output;
}

}  // namespace
}  // namespace demoplan
