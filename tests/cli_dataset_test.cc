// Datasets on the command line: a folder of CSVs without dataset.yaml runs,
// `init` writes the manifest it infers, and a bad log exits 2 with nothing
// in the store.
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "testing/cli_runner.h"

namespace demoplan {
namespace {

using testing::Demoplan;
namespace fs = std::filesystem;

fs::path Scratch(const std::string& name) {
  fs::path dir = fs::temp_directory_path() /
                 ("demoplan_cli_dataset_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// The embedded wam-touch3 sessions, without their manifest.
fs::path CsvFolder(const fs::path& dir) {
  const fs::path logs = dir / "logs";
  fs::create_directories(logs);
  for (const auto& e : fs::directory_iterator(fs::path(DEMOPLAN_SOURCE_DIR) / "datasets" /
                                              "wam-touch3" / "sessions")) {
    fs::copy_file(e.path(), logs / e.path().filename());
  }
  return logs;
}

std::string Quote(const fs::path& p) { return "'" + p.string() + "'"; }

TEST(CliDataset, AFolderOfCsvsRunsWithAnInferredManifest) {
  const fs::path dir = Scratch("infer");
  const fs::path logs = CsvFolder(dir);
  const auto r = Demoplan("run --quiet --until ingest --dataset " + Quote(logs) + " --workdir " +
                          Quote(dir / "w") + " --demonstrator-pattern '^([a-z]+[0-9])_'");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("has no dataset.yaml; the manifest inferred"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("{file: expert1_s1.csv, demonstrator: expert1}"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("read 12 sessions from 6 demonstrators"), std::string::npos) << r.output;
  EXPECT_TRUE(fs::exists(dir / "w" / "dataset.inferred.yaml"));

  const auto init = Demoplan("init " + Quote(logs) + " --demonstrator-pattern '^([a-z]+[0-9])_'");
  ASSERT_EQ(init.exit_code, 0) << init.output;
  const std::string yaml = testing::Slurp((logs / "dataset.yaml").string());
  EXPECT_NE(yaml.find("channels: [wam_j1, wam_j2, wam_j3, wam_j4, wam_j5, wam_j6, wam_j7]"),
            std::string::npos)
      << yaml;
  // The written manifest gives the same trajectories: the ingest artifact
  // is reused.
  const auto again = Demoplan("run --quiet --until ingest --dataset " + Quote(logs) +
                              " --workdir " + Quote(dir / "w"));
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_EQ(Demoplan("init " + Quote(logs)).exit_code, 2);  // dataset.yaml exists
  fs::remove_all(dir);
}

TEST(CliDataset, ABadLogExitsTwoNamingItWithNothingStored) {
  const fs::path dir = Scratch("bad");
  const fs::path logs = CsvFolder(dir);
  std::ofstream(logs / "zz_broken.bag") << "#ROSBAG V2.0\n\x04";
  const auto r = Demoplan("run --quiet --until ingest --dataset " + Quote(logs) + " --workdir " +
                          Quote(dir / "w"));
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find((logs / "zz_broken.bag").string() + ": not a readable ROS bag"),
            std::string::npos)
      << r.output;
  // No artifact in the store.
  const fs::path store = dir / "w" / "store";
  if (fs::exists(store)) {
    for (const auto& e : fs::recursive_directory_iterator(store)) {
      EXPECT_FALSE(e.is_regular_file()) << e.path();
    }
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace demoplan
