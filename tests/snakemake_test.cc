// `demoplan export snakemake` run by Snakemake itself: 2 embedded datasets x
// 2 values of neighbours.k. Each stage's artifact must have the content hash
// `demoplan run` gives for the same dataset and parameters, and a stage the
// grid points share must be one file, made once.
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "schemas/artifact.h"
#include "testing/cli_runner.h"

namespace demoplan {
namespace {

namespace fs = std::filesystem;
using testing::Demoplan;

std::string Slurp(const fs::path& path) { return testing::Slurp(path.string()); }

TEST(Snakemake, ExportedSweepMatchesDemoplanRunStageByStage) {
  const fs::path root =
      fs::path(::testing::TempDir()) / ("snakemake_test_" + std::to_string(::getpid()));
  fs::remove_all(root);
  const fs::path wf = root / "wf";
  const std::vector<std::string> datasets = {"datasets/planar-slot", "datasets/planar-slot-obstacle"};
  const auto exported =
      Demoplan("export snakemake --dataset " + datasets[0] + " --dataset " + datasets[1] +
               " --grid neighbours.k=8,10 --out '" + wf.string() + "'");
  ASSERT_EQ(exported.exit_code, 0) << exported.output;

  const std::string snakemake = "cd '" + wf.string() + "' && snakemake --cores 2 --quiet > '" +
                                (root / "snakemake.log").string() + "' 2>&1";
  const int status = std::system(snakemake.c_str());
  ASSERT_EQ(status, 0) << Slurp(root / "snakemake.log");

  const nlohmann::json workflow = nlohmann::json::parse(Slurp(wf / "workflow.json"));
  ASSERT_EQ(workflow.at("points").size(), 4u);
  std::set<std::string> files;
  for (const auto& p : workflow.at("points")) {
    for (const auto& [stage, file] : p.at("stages").items()) files.insert(file);
  }
  // Only the Isomap branch, residual and report read k (planning.embedding
  // is stisomap, without spatial ST edges): per dataset the other 10 stages
  // are shared by both values, and 4 are made per value.
  EXPECT_EQ(files.size(), 2u * (10 + 2 * 4));
  std::size_t made = 0;
  for (const auto& entry : fs::recursive_directory_iterator(wf / "store")) {
    made += entry.is_regular_file() && entry.path().extension() == ".h5";
  }
  EXPECT_EQ(made, files.size());

  // The reference: `demoplan run` on each combination (k = 8, then 10 in
  // the same workdir).
  std::map<std::string, std::map<std::string, std::string>> run_hashes;  // dataset|k -> stage -> hash
  std::map<std::string, double> run_r2;                                   // dataset|k -> isomap R(2)
  for (std::size_t d = 0; d < datasets.size(); ++d) {
    const fs::path workdir = root / ("run" + std::to_string(d));
    for (int k : {8, 10}) {
      const auto run = Demoplan("run --quiet --json --dataset " + datasets[d] + " --workdir '" +
                                    workdir.string() + "' --set neighbours.k=" + std::to_string(k),
                                false);
      ASSERT_EQ(run.exit_code, 0) << run.output;
      const nlohmann::json record = nlohmann::json::parse(run.output);
      const std::string id = fs::path(datasets[d]).filename().string() + "|" + std::to_string(k);
      for (const auto& s : record.at("stages")) {
        run_hashes[id][s.at("name")] = s.at("content_hash");
      }
      const nlohmann::json summary = nlohmann::json::parse(Slurp(workdir / "report" / "summary.json"));
      run_r2[id] = summary.at("residual_variance").at("isomap").at(1).get<double>();
    }
  }
  for (const auto& p : workflow.at("points")) {
    const std::string id = p.at("dataset_name").get<std::string>() + "|" +
                           std::to_string(p.at("grid").at("neighbours.k").get<int>());
    ASSERT_EQ(run_hashes.count(id), 1u) << id;
    ASSERT_EQ(p.at("stages").size(), run_hashes.at(id).size()) << id;
    for (const auto& [stage, file] : p.at("stages").items()) {
      const Artifact artifact = ReadArtifactFile((wf / file.get<std::string>()).string());
      EXPECT_EQ(artifact.header().content_hash, run_hashes.at(id).at(stage)) << id << " " << stage;
    }
  }

  // The sweep table: a row per dataset x grid point with the run's figures.
  std::ifstream table(wf / "sweep.csv");
  std::string header;
  std::getline(table, header);
  EXPECT_EQ(header.rfind("dataset,neighbours.k,", 0), 0u) << header;
  int rows = 0;
  for (std::string line; std::getline(table, line); ++rows) {
    std::vector<std::string> cells;
    std::stringstream fields(line);
    for (std::string cell; std::getline(fields, cell, ',');) cells.push_back(cell);
    ASSERT_GE(cells.size(), 4u) << line;
    const std::string id = cells[0] + "|" + cells[1];
    ASSERT_EQ(run_r2.count(id), 1u) << line;
    EXPECT_EQ(std::stod(cells[3]), run_r2.at(id)) << "isomap R(2) of " << id;
  }
  EXPECT_EQ(rows, 4);
  // And its figure beside it: R(2) against neighbours.k, PNG and SVG.
  for (const char* ext : {".png", ".svg"}) {
    const fs::path figure = wf / (std::string("sweep_residual_variance") + ext);
    ASSERT_TRUE(fs::exists(figure)) << figure;
    EXPECT_GT(fs::file_size(figure), 10'000u) << figure;
    // Declared as the sweep rule's output, so that Snakemake tracks it.
    EXPECT_NE(Slurp(wf / "Snakefile").find(figure.filename().string() + "\","),
              std::string::npos);
  }
  fs::remove_all(root);
}

TEST(Snakemake, BadGridIsExitTwoAndWritesNothing) {
  const fs::path out =
      fs::path(::testing::TempDir()) / ("snakemake_bad_" + std::to_string(::getpid()));
  fs::remove_all(out);
  for (const std::string grid : {"neighbours.kk=8,10", "neighbours.k=8,,10", "neighbours.k",
                                 "neighbours.k=0,8"}) {
    const auto r = Demoplan("export snakemake --dataset datasets/planar-slot --grid '" + grid +
                            "' --out '" + out.string() + "'");
    EXPECT_EQ(r.exit_code, 2) << grid << ": " << r.output;
    EXPECT_FALSE(fs::exists(out)) << grid;
  }
}

}  // namespace
}  // namespace demoplan
