// The region decomposition on the committed planar datasets, through the
// command line: planar-slot in each of its two styles and in both together,
// and planar-slot-obstacle, whose drags pass an obstacle on both sides (a
// hole in the safe area), each under the ball and the robot model. The
// checks below are written from the definitions, not with the regions
// stage's own invariant checker: coverage, visibility of the exit boundary
// from every cell (by dense sampling of the segment), acyclicity of the
// successor graph, the control law from 1,000 random safe points, and, for
// the obstacle, that no region wraps around the hole.
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <queue>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "schemas/artifact.h"
#include "schemas/regions.h"
#include "schemas/safeset.h"
#include "stages/regions/regions.h"
#include "testing/cli_runner.h"

namespace demoplan {
namespace {

namespace fs = std::filesystem;
using Eigen::Vector2d;
using testing::Demoplan;

struct PlanarCase {
  std::string name;
  std::string dataset;  // folder under datasets/
  std::string skill;    // only the sessions with this skill label; "" for all
  std::string model;    // safeset.model
};

void PrintTo(const PlanarCase& c, std::ostream* out) { *out << c.name; }

// A dataset folder holding the sessions of `skill` only: the committed
// dataset.yaml filtered line by line, its session files copied, the robot
// model named by absolute path.
fs::path SubsetDataset(const fs::path& source, const std::string& skill, const fs::path& to) {
  fs::create_directories(to / "sessions");
  std::ifstream in(source / "dataset.yaml");
  std::ofstream out(to / "dataset.yaml");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("robot_urdf:", 0) == 0) {
      const std::string relative = line.substr(line.find(':') + 2);
      out << "robot_urdf: " << fs::weakly_canonical(source / relative).string() << "\n";
      continue;
    }
    const auto file_at = line.find("{file: ");
    if (file_at != std::string::npos) {
      if (line.find("skill: " + skill + ",") == std::string::npos) continue;
      const auto begin = file_at + 7;
      const std::string file = line.substr(begin, line.find(',', begin) - begin);
      fs::copy_file(source / file, to / file);
    }
    out << line << "\n";
  }
  return to;
}

struct Decomposition {
  SafeSet safe_set;
  Regions regions;
  std::string output;
};

// Runs the pipeline up to the regions stage and loads its safeset and
// regions artifacts from the store, by the keys in the run record.
Decomposition RunToRegions(const PlanarCase& c, const fs::path& root) {
  const fs::path source = fs::path(DEMOPLAN_SOURCE_DIR) / "datasets" / c.dataset;
  const fs::path dataset = c.skill.empty() ? source : SubsetDataset(source, c.skill, root / "dataset");
  const fs::path work = root / "work";
  const testing::CommandResult run =
      Demoplan("run --quiet --until regions --dataset '" + dataset.string() + "' --workdir '" +
               work.string() + "' --set safeset.model=" + c.model);
  Decomposition d;
  d.output = run.output;
  if (run.exit_code != 0) {
    ADD_FAILURE() << "demoplan run failed (" << run.exit_code << "):\n" << run.output;
    return d;
  }
  std::vector<fs::path> records;
  for (const auto& e : fs::directory_iterator(work / "runs")) records.push_back(e.path());
  std::sort(records.begin(), records.end());
  std::ifstream in(records.back());
  const nlohmann::json record = nlohmann::json::parse(in);
  std::map<std::string, std::string> keys;
  for (const auto& s : record["stages"]) keys[s["name"]] = s["key"];
  d.safe_set = SafeSet::FromArtifact(
      ReadArtifactFile((work / "store" / "safeset" / (keys.at("safeset") + ".h5")).string()));
  d.regions = Regions::FromArtifact(
      ReadArtifactFile((work / "store" / "regions" / (keys.at("regions") + ".h5")).string()));
  return d;
}

// Whether every point of the segment, sampled every 1/16 cell, lies in a
// safe cell.
bool SampledSegmentSafe(const SafeSet& s, const Vector2d& a, const Vector2d& b) {
  const int steps = std::max(1, static_cast<int>(std::ceil(16 * (b - a).norm() / s.grid.cell)));
  for (int i = 0; i <= steps; ++i) {
    if (!s.Safe(s.grid.CellOf(a + (b - a) * (static_cast<double>(i) / steps)))) return false;
  }
  return true;
}

class PlanarRegions : public ::testing::TestWithParam<PlanarCase> {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() /
            ("demoplan_planar_" + GetParam().name + "_" + std::to_string(::getpid()));
    fs::remove_all(root_);
    fs::create_directories(root_);
    d_ = RunToRegions(GetParam(), root_);
    ASSERT_FALSE(d_.regions.labels.empty()) << d_.output;
  }
  void TearDown() override { fs::remove_all(root_); }

  fs::path root_;
  Decomposition d_;
};

TEST_P(PlanarRegions, RegionsCoverTheSafeAreaOnceWithVisibleAcyclicExits) {
  const SafeSet& s = d_.safe_set;
  const Regions& r = d_.regions;
  ASSERT_EQ(r.grid.cells(), s.grid.cells());
  EXPECT_EQ(s.model, GetParam().model);
  ASSERT_GE(r.count(), 2);

  // Coverage: a safe cell carries exactly one region id; an unsafe one none.
  std::vector<long long> counted(r.count(), 0);
  long long uncovered = 0, unsafe_labelled = 0;
  for (int c = 0; c < r.grid.cells(); ++c) {
    const int label = r.labels[c];
    if (s.Safe(c)) {
      if (label < 0 || label >= r.count()) {
        ++uncovered;
      } else {
        ++counted[label];
      }
    } else if (label >= 0) {
      ++unsafe_labelled;
    }
  }
  // Under the robot model a few safe cells can lie apart from every
  // demonstration (their lifted configuration happens to be free): those
  // alone are in no region, and the coverage counts them against it.
  EXPECT_EQ(uncovered, r.invariants["unreachable_cells"].get<long long>()) << "safe cells in no region";
  EXPECT_LE(uncovered, s.SafeCount() / 100) << "safe cells in no region";
  EXPECT_EQ(unsafe_labelled, 0) << "unsafe cells in a region";
  for (int k = 0; k < r.count(); ++k) EXPECT_EQ(counted[k], r.cell_count[k]) << "region " << k;

  // Exits: each region but the goal has exit cells, all in its successors.
  std::vector<std::vector<int>> next(r.count());
  for (int k = 0; k < r.count(); ++k) {
    for (auto j = r.successor_offsets[k]; j < r.successor_offsets[k + 1]; ++j) {
      next[k].push_back(static_cast<int>(r.successors[j]));
    }
    if (k == RegionMap::kGoal) continue;
    ASSERT_LT(r.exit_offsets[k], r.exit_offsets[k + 1]) << "region " << k << " has no exit";
    for (auto j = r.exit_offsets[k]; j < r.exit_offsets[k + 1]; ++j) {
      const int owner = r.labels[r.exit_cells[j]];
      EXPECT_NE(owner, k);
      EXPECT_TRUE(std::count(next[k].begin(), next[k].end(), owner)) << "region " << k;
    }
  }

  // Acyclic: Kahn's algorithm removes every region; and every region
  // reaches the goal along its successors.
  std::vector<int> indegree(r.count(), 0);
  for (int k = 0; k < r.count(); ++k) {
    for (int j : next[k]) ++indegree[j];
  }
  std::queue<int> ready;
  for (int k = 0; k < r.count(); ++k) {
    if (indegree[k] == 0) ready.push(k);
  }
  int removed = 0;
  while (!ready.empty()) {
    const int k = ready.front();
    ready.pop();
    ++removed;
    for (int j : next[k]) {
      if (--indegree[j] == 0) ready.push(j);
    }
  }
  EXPECT_EQ(removed, r.count()) << "the successor graph has a cycle";
  EXPECT_TRUE(next[RegionMap::kGoal].empty());

  // Visibility: from every cell of every region a straight segment through
  // safe cells reaches a cell of its exit boundary.
  long long not_visible = 0;
  for (int c = 0; c < r.grid.cells(); ++c) {
    const int k = r.labels[c];
    if (k <= RegionMap::kGoal) continue;
    bool seen = false;
    for (auto j = r.exit_offsets[k]; j < r.exit_offsets[k + 1] && !seen; ++j) {
      seen = SampledSegmentSafe(s, r.grid.Centre(c), r.grid.Centre(static_cast<int>(r.exit_cells[j])));
    }
    not_visible += !seen;
  }
  EXPECT_EQ(not_visible, 0) << "cells that see no exit cell";
  std::cout << GetParam().name << ": " << r.summary << "\n";
}

TEST_P(PlanarRegions, ControlLawReachesTheGoalFromRandomSafePoints) {
  const SafeSet& s = d_.safe_set;
  const RegionMap map(d_.regions);
  const Regions& r = map.regions();
  // Safe cells connected to the goal (the others are in no region, above).
  std::vector<int> safe_cells;
  for (int c = 0; c < s.grid.cells(); ++c) {
    if (s.Safe(c) && r.labels[c] >= 0) safe_cells.push_back(c);
  }
  ASSERT_FALSE(safe_cells.empty());
  std::mt19937 rng(2026);
  std::uniform_int_distribution<std::size_t> pick(0, safe_cells.size() - 1);
  std::uniform_real_distribution<double> within(-0.45, 0.45);
  int reached = 0, unsafe_steps = 0, too_long = 0, not_nearer = 0;
  std::size_t most_steps = 0;
  for (int trial = 0; trial < 1000; ++trial) {
    const int c = safe_cells[pick(rng)];
    const Vector2d start = s.grid.Centre(c) + s.grid.cell * Vector2d(within(rng), within(rng));
    const std::vector<Vector2d> path = map.PathToGoal(start);
    ASSERT_FALSE(path.empty()) << "no path from the safe cell " << c;
    reached += map.InGoal(path.back());
    too_long += static_cast<int>(path.size()) > 2 * r.count() + 1;
    most_steps = std::max(most_steps, path.size() - 1);
    for (std::size_t i = 1; i < path.size(); ++i) {
      unsafe_steps += !SampledSegmentSafe(s, path[i - 1], path[i]);
      not_nearer += map.Locate(path[i]) > map.Locate(path[i - 1]);
    }
  }
  EXPECT_EQ(reached, 1000);
  EXPECT_EQ(unsafe_steps, 0);
  EXPECT_EQ(too_long, 0);
  EXPECT_EQ(not_nearer, 0) << "steps into a region farther from the goal";
  std::cout << GetParam().name << ": 1,000 random safe points, " << reached
            << " reached the goal in at most " << most_steps << " steps, " << unsafe_steps
            << " unsafe steps\n";
}

INSTANTIATE_TEST_SUITE_P(
    Datasets, PlanarRegions,
    ::testing::Values(PlanarCase{"slot_direct_ball", "planar-slot", "direct", "ball"},
                      PlanarCase{"slot_stepwise_ball", "planar-slot", "stepwise", "ball"},
                      PlanarCase{"slot_both_styles_ball", "planar-slot", "", "ball"},
                      PlanarCase{"slot_direct_robot", "planar-slot", "direct", "robot"},
                      PlanarCase{"slot_stepwise_robot", "planar-slot", "stepwise", "robot"},
                      PlanarCase{"slot_both_styles_robot", "planar-slot", "", "robot"},
                      PlanarCase{"obstacle_ball", "planar-slot-obstacle", "", "ball"},
                      PlanarCase{"obstacle_robot", "planar-slot-obstacle", "", "robot"}),
    [](const auto& info) { return info.param.name; });

// The largest 4-connected set of unsafe cells that does not touch the grid's
// border: a hole in the safe area.
std::vector<int> LargestHole(const SafeSet& s) {
  const PlanningGrid& g = s.grid;
  std::vector<int> component(g.cells(), -1), best;
  for (int seed = 0; seed < g.cells(); ++seed) {
    if (s.Safe(seed) || component[seed] >= 0) continue;
    std::vector<int> cells{seed};
    component[seed] = seed;
    bool border = false;
    for (std::size_t i = 0; i < cells.size(); ++i) {
      const int x = g.Column(cells[i]), y = g.Row(cells[i]);
      border = border || x == 0 || y == 0 || x == g.nx - 1 || y == g.ny - 1;
      const int dx[4] = {1, -1, 0, 0}, dy[4] = {0, 0, 1, -1};
      for (int k = 0; k < 4; ++k) {
        if (!g.Inside(x + dx[k], y + dy[k])) continue;
        const int n = g.Index(x + dx[k], y + dy[k]);
        if (!s.Safe(n) && component[n] < 0) {
          component[n] = seed;
          cells.push_back(n);
        }
      }
    }
    if (!border && cells.size() > best.size()) best = cells;
  }
  return best;
}

// Whether the cells of region `k` enclose `hole`: no 8-connected path from
// the grid's border to the hole avoids them.
bool Encloses(const Regions& r, int k, const std::vector<int>& hole) {
  const PlanningGrid& g = r.grid;
  std::vector<char> reached(g.cells(), 0);
  std::vector<int> queue;
  for (int c = 0; c < g.cells(); ++c) {
    const int x = g.Column(c), y = g.Row(c);
    const bool border = x == 0 || y == 0 || x == g.nx - 1 || y == g.ny - 1;
    if (border && r.labels[c] != k) {
      reached[c] = 1;
      queue.push_back(c);
    }
  }
  for (std::size_t i = 0; i < queue.size(); ++i) {
    const int x = g.Column(queue[i]), y = g.Row(queue[i]);
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        if (!g.Inside(x + dx, y + dy)) continue;
        const int n = g.Index(x + dx, y + dy);
        if (!reached[n] && r.labels[n] != k) {
          reached[n] = 1;
          queue.push_back(n);
        }
      }
    }
  }
  return !reached[hole.front()];
}

// planar-slot-obstacle under the ball model in the default planning space
// (ST-Isomap): the drags around the obstacle leave a hole, and the
// decomposition splits around it, so no region wraps around the hole and
// the cells bordering it belong to several regions.
TEST(PlanarObstacle, SafeAreaHasAHoleAndNoRegionWrapsAroundIt) {
  const fs::path root = fs::temp_directory_path() / ("demoplan_planar_hole_" + std::to_string(::getpid()));
  fs::remove_all(root);
  const Decomposition d = RunToRegions({"hole", "planar-slot-obstacle", "", "ball"}, root);
  fs::remove_all(root);
  ASSERT_FALSE(d.regions.labels.empty()) << d.output;
  EXPECT_EQ(d.regions.embedding, "stisomap");
  const std::vector<int> hole = LargestHole(d.safe_set);
  ASSERT_GE(static_cast<long long>(hole.size()), d.safe_set.SafeCount() / 20)
      << "the safe area has no hole of at least 5% of its size";
  const PlanningGrid& g = d.regions.grid;
  std::set<int> bordering;
  std::vector<char> in_hole(g.cells(), 0);
  for (int c : hole) in_hole[c] = 1;
  for (int c = 0; c < g.cells(); ++c) {
    if (d.regions.labels[c] < 0) continue;
    const int x = g.Column(c), y = g.Row(c);
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        if (g.Inside(x + dx, y + dy) && in_hole[g.Index(x + dx, y + dy)]) bordering.insert(d.regions.labels[c]);
      }
    }
  }
  EXPECT_GE(bordering.size(), 4u) << "regions along the hole's edge";
  for (int k = 0; k < d.regions.count(); ++k) {
    EXPECT_FALSE(Encloses(d.regions, k, hole)) << "region " << k << " wraps around the hole";
  }
  std::cout << "planar-slot-obstacle: hole of " << hole.size() << " cells in a safe area of "
            << d.safe_set.SafeCount() << "; " << bordering.size()
            << " regions border it; " << d.regions.summary << "\n";
}

}  // namespace
}  // namespace demoplan
