// The command line's contract: exit codes, messages that name the place,
// and the parameter names users' scripts rely on (docs/design.md §5).
#include <unistd.h>

#include <filesystem>
#include <algorithm>
#include <fstream>
#include <map>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "testing/cli_runner.h"

namespace demoplan {
namespace {

using testing::Demoplan;
namespace fs = std::filesystem;

fs::path Scratch(const std::string& name) {
  fs::path dir = fs::temp_directory_path() / ("demoplan_cli_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

TEST(Cli, HelpListsTheCommands) {
  const auto r = Demoplan("--help");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  for (const char* command : {"run", "status", "params", "dag", "inspect", "verify", "stage"}) {
    EXPECT_NE(r.output.find(command), std::string::npos) << command;
  }
}

TEST(Cli, UnknownCommandOrOptionIsUsageErrorTwo) {
  EXPECT_EQ(Demoplan("frobnicate").exit_code, 2);
  EXPECT_EQ(Demoplan("run --no-such-option").exit_code, 2);
}

TEST(Cli, ContractParameterNamesAreDeclared) {
  const auto r = Demoplan("params --json");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const auto params = nlohmann::json::parse(r.output);
  std::set<std::string> names;
  for (const auto& p : params) names.insert(p["name"].get<std::string>());
  for (const char* name :
       {"denoise.resample_hz", "denoise.smoother", "denoise.trim_idle", "denoise.drop_duplicates",
        "neighbours.k", "neighbours.connect", "neighbours.st_K", "neighbours.st_window",
        "neighbours.st_trivial_window", "neighbours.st_c_ctn", "neighbours.st_c_atn",
        "neighbours.st_spatial_edges", "embed.dims", "embed.landmarks", "planning.embedding",
        "safeset.model", "safeset.radius", "safeset.resolution", "regions.waypoint",
        "plan.policy"}) {
    EXPECT_TRUE(names.count(name)) << name << " is not declared";
  }
}

TEST(Cli, UnknownParameterSuggestsTheNearName) {
  const fs::path dir = Scratch("unknown");
  const auto r = Demoplan("run --workdir " + (dir / "w").string() + " --set neighbours.kk=3");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("unknown parameter 'neighbours.kk'"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("did you mean 'neighbours.k'"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "w" / "store")) << "a refused run wrote to the store";
  fs::remove_all(dir);
}

TEST(Cli, OutOfRangeValueNamesParameterValueAndRange) {
  const auto r = Demoplan("run --workdir /tmp/never --set neighbours.k=0");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("neighbours.k = 0: expected an integer in [1"), std::string::npos)
      << r.output;
}

TEST(Cli, MalformedParamsFileNamesLine) {
  const fs::path dir = Scratch("yaml");
  std::ofstream(dir / "p.yaml") << "neighbours:\n  k: 10\n  st_K: [3\n";
  const auto r = Demoplan("run --workdir " + (dir / "w").string() + " --params " +
                          (dir / "p.yaml").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find((dir / "p.yaml").string() + ":"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("malformed YAML"), std::string::npos) << r.output;
  fs::remove_all(dir);
}

TEST(Cli, MissingDatasetIsExitTwo) {
  const fs::path dir = Scratch("nodataset");
  const auto r = Demoplan("run --dataset /no/such/dataset --workdir " + (dir / "w").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("/no/such/dataset"), std::string::npos) << r.output;
  fs::remove_all(dir);
}

TEST(Cli, InspectOfANonArtifactIsExitTwo) {
  const fs::path dir = Scratch("inspect");
  std::ofstream(dir / "x.h5") << "not hdf5";
  const auto r = Demoplan("inspect " + (dir / "x.h5").string());
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("not an HDF5 file"), std::string::npos) << r.output;
  EXPECT_EQ(Demoplan("inspect /no/such.h5").exit_code, 2);
  fs::remove_all(dir);
}

TEST(Cli, UnknownStageSuggestsTheNearName) {
  const auto r = Demoplan("stage embedd --out /tmp/x.h5");
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("did you mean one of 'embed.svd', 'embed.isomap', 'embed.stisomap'"),
            std::string::npos)
      << r.output;
  const auto one = Demoplan("stage embed.isomp --out /tmp/x.h5");
  EXPECT_EQ(one.exit_code, 2) << one.output;
  EXPECT_NE(one.output.find("did you mean 'embed.isomap'"), std::string::npos) << one.output;
}

TEST(Cli, VerifyOfAnEmptyWorkdirChecksNothing) {
  const fs::path dir = Scratch("verify");
  const auto r = Demoplan("verify --workdir " + dir.string());
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("checked 0 artifacts"), std::string::npos) << r.output;
  fs::remove_all(dir);
}

TEST(Cli, DagListsEveryStageWithItsInputs) {
  const auto r = Demoplan("dag");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  for (const char* stage : {"ingest", "denoise", "neighbours.isomap", "neighbours.stisomap",
                            "embed.svd", "embed.isomap", "embed.stisomap", "residual", "assess",
                            "lift", "safeset", "regions", "plan", "report"}) {
    EXPECT_NE(r.output.find(stage), std::string::npos) << stage;
  }
}

TEST(Cli, ParamsJsonGivesTheAllowedValuesAsBoundsAndChoices) {
  const auto r = Demoplan("params --json", false);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::map<std::string, nlohmann::json> allowed;
  for (const auto& p : nlohmann::json::parse(r.output)) allowed[p.at("name")] = p.at("allowed");
  // neighbours.k is a count of at least 1; the smoother one of three words.
  EXPECT_EQ(allowed.at("neighbours.k").at("min"), 1);
  EXPECT_FALSE(allowed.at("neighbours.k").contains("choices"));
  EXPECT_EQ(allowed.at("denoise.smoother").at("choices"),
            nlohmann::json({"none", "whittaker", "savgol"}));
  EXPECT_EQ(allowed.at("denoise.trim_idle").at("choices"), nlohmann::json({true, false}));
  EXPECT_TRUE(allowed.at("embed.landmarks").at("choices").is_array());
  for (const auto& [name, a] : allowed) {
    EXPECT_TRUE(a.at("text").is_string()) << name;
    if (a.contains("min") && a.contains("max")) EXPECT_LE(a.at("min"), a.at("max")) << name;
  }
}

TEST(Cli, DagAndVerifyHaveJson) {
  const auto dag = Demoplan("dag --json", false);
  ASSERT_EQ(dag.exit_code, 0) << dag.output;
  std::map<std::string, nlohmann::json> stages;
  for (const auto& s : nlohmann::json::parse(dag.output)) stages[s.at("name")] = s;
  EXPECT_EQ(stages.size(), 14u);
  EXPECT_TRUE(stages.at("ingest").at("reads_dataset").get<bool>());
  EXPECT_EQ(stages.at("denoise").at("inputs"), nlohmann::json({"ingest"}));
  EXPECT_NE(std::find(stages.at("neighbours.isomap").at("params").begin(),
                      stages.at("neighbours.isomap").at("params").end(), "neighbours.k"),
            stages.at("neighbours.isomap").at("params").end());
  // The planning stages read the embedding planning.embedding names, and
  // that one only.
  EXPECT_EQ(stages.at("lift").at("inputs"), nlohmann::json({"embed.stisomap", "denoise", "ingest"}));
  EXPECT_EQ(stages.at("lift").at("input_templates")[0], "embed.{planning.embedding}");
  const auto isomap = Demoplan("dag --json --set planning.embedding=isomap", false);
  ASSERT_EQ(isomap.exit_code, 0) << isomap.output;
  for (const auto& s : nlohmann::json::parse(isomap.output)) {
    if (s.at("name") == "regions") {
      EXPECT_EQ(s.at("inputs"), nlohmann::json({"safeset", "embed.isomap"}));
    }
  }
  const fs::path dir = Scratch("verify_json");
  const auto verify = Demoplan("verify --json --workdir " + dir.string(), false);
  ASSERT_EQ(verify.exit_code, 0) << verify.output;
  EXPECT_EQ(nlohmann::json::parse(verify.output),
            nlohmann::json({{"checked", 0}, {"corrupt", nlohmann::json::array()}}));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace demoplan
