#include "datasets/simulator.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "common/error.h"

namespace demoplan {
namespace {

namespace fs = std::filesystem;

std::string ReadFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// dataset.yaml names the robot model by a path relative to the dataset
// folder; a dataset written elsewhere names the same file another way.
std::string WithoutRobotLine(const std::string& yaml) {
  std::istringstream in(yaml);
  std::string line, out;
  while (std::getline(in, line)) {
    if (line.rfind("robot_urdf:", 0) != 0) out += line + "\n";
  }
  return out;
}

class TempDir {
 public:
  TempDir() {
    path_ = fs::temp_directory_path() /
            (std::string("demoplan_simulate_") +
             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

void ExpectRegeneratesCommittedDataset(const std::string& scenario) {
  const fs::path committed = fs::path(DEMOPLAN_SOURCE_DIR) / "datasets" / scenario;
  ASSERT_TRUE(fs::exists(committed / "dataset.yaml")) << committed;
  TempDir out;
  SimulateOptions options;
  options.scenario = scenario;
  const SimulateResult result = Simulate(options, out.path().string());
  ASSERT_GT(result.files.size(), 1u);
  for (const auto& file : result.files) {
    const std::string expected = ReadFile(committed / file);
    const std::string actual = ReadFile(out.path() / file);
    if (file == "dataset.yaml") {
      EXPECT_EQ(WithoutRobotLine(actual), WithoutRobotLine(expected)) << file;
    } else {
      EXPECT_TRUE(actual == expected) << scenario << "/" << file << " differs from the committed file";
    }
  }
  // No committed session is left over that the simulator no longer writes.
  int committed_sessions = 0;
  for (const auto& entry : fs::directory_iterator(committed / "sessions")) {
    (void)entry;
    ++committed_sessions;
  }
  EXPECT_EQ(committed_sessions + 1, static_cast<int>(result.files.size()));
}

TEST(Simulate, RegeneratesWamTouch3FromItsSeed) { ExpectRegeneratesCommittedDataset("wam-touch3"); }
TEST(Simulate, RegeneratesPlanarSlotFromItsSeed) { ExpectRegeneratesCommittedDataset("planar-slot"); }
TEST(Simulate, RegeneratesPlanarSlotObstacleFromItsSeed) {
  ExpectRegeneratesCommittedDataset("planar-slot-obstacle");
}

TEST(Simulate, SameSeedSameBytesOtherSeedOtherBytes) {
  TempDir a, b;
  SimulateOptions options;
  options.scenario = "planar-slot";
  options.sessions_per_style = 2;
  Simulate(options, (a.path() / "one").string());
  Simulate(options, (a.path() / "two").string());
  options.seed = 2;
  Simulate(options, b.path().string());
  const std::string file = "sessions/direct_01.csv";
  EXPECT_EQ(ReadFile(a.path() / "one" / file), ReadFile(a.path() / "two" / file));
  EXPECT_NE(ReadFile(a.path() / "one" / file), ReadFile(b.path() / file));
}

TEST(Simulate, RefusesAnUnknownScenario) {
  SimulateOptions options;
  options.scenario = "juggling";
  EXPECT_THROW(Simulate(options, "/tmp/demoplan_simulate_never"), InputError);
}

}  // namespace
}  // namespace demoplan
