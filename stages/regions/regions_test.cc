#include "stages/regions/regions.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <random>
#include <set>

#include <gtest/gtest.h>

#include "common/error.h"
#include "schemas/schema.h"
#include "stages/regions/grid_geometry.h"
#include "stages/regions/regions_png.h"
#include "stages/safeset/safeset.h"

namespace demoplan {
namespace {

using Eigen::Vector2d;

// A safe set on the unit square, n x n cells, safe where `inside` holds at
// the cell centre; each goal point is a one-point demonstration.
SafeSet ShapeSafeSet(int n, const std::function<bool(const Vector2d&)>& inside,
                     const std::vector<Vector2d>& ends) {
  SafeSet s;
  s.embedding = "stisomap";
  s.model = "ball";
  s.grid.origin = Vector2d::Zero();
  s.grid.cell = 1.0 / n;
  s.grid.nx = s.grid.ny = n;
  s.safe.assign(s.grid.cells(), 0);
  s.liftable.assign(s.grid.cells(), 1);
  for (int c = 0; c < s.grid.cells(); ++c) s.safe[c] = inside(s.grid.Centre(c)) ? 1 : 0;
  s.demos.points.resize(static_cast<Eigen::Index>(ends.size()), 2);
  for (std::size_t i = 0; i < ends.size(); ++i) {
    s.demos.points.row(static_cast<Eigen::Index>(i)) = ends[i].transpose();
    s.demos.offsets.push_back(static_cast<std::int64_t>(i + 1));
    s.demos.session_ids.push_back("end" + std::to_string(i));
  }
  return s;
}

// Planar-slot-like demonstrations in the planning space (the paper's
// figure 3): from random starts near the bottom into a slot near the top.
// style 0 heads straight for the slot's mouth; style 1 rises first and
// bends in late; with `obstacle` the demonstrations pass a disc in the
// middle on the side they start on (non-homotopic: a hole).
PlanningDemos SlotDemos(int style, bool obstacle, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<Vector2d> points;
  PlanningDemos demos;
  const auto polyline = [&](const std::vector<Vector2d>& via) {
    for (std::size_t k = 0; k + 1 < via.size(); ++k) {
      const int steps = std::max(1, static_cast<int>(std::ceil((via[k + 1] - via[k]).norm() / 0.01)));
      for (int i = 0; i < steps; ++i) points.push_back(via[k] + (via[k + 1] - via[k]) * (double(i) / steps));
    }
    points.push_back(via.back());
  };
  const int count = obstacle ? 16 : 10;
  for (int d = 0; d < count; ++d) {
    const double y0 = 0.02 + (obstacle ? 0.03 : 0.1) * unit(rng);
    const Vector2d slot_mouth(0.5 + 0.02 * (unit(rng) - 0.5), 0.78);
    const Vector2d slot_end(0.5 + 0.01 * (unit(rng) - 0.5), 0.95);
    if (obstacle) {
      // Starts spread evenly along the bottom, so the safe area closes
      // below the obstacle: a hole, not a fork.
      const double x0 = 0.1 + 0.8 * (d + 0.5 * unit(rng)) / count;
      const bool left = x0 < 0.5;
      const Vector2d side(left ? 0.24 + 0.04 * unit(rng) : 0.72 + 0.04 * unit(rng), 0.42);
      polyline({Vector2d(x0, y0), side, slot_mouth, slot_end});
    } else if (style == 0) {
      const double x0 = 0.05 + 0.9 * unit(rng);
      polyline({Vector2d(x0, y0), slot_mouth, slot_end});
    } else {
      const double x0 = 0.05 + 0.9 * unit(rng);
      const Vector2d rise(x0, 0.5 + 0.1 * unit(rng));
      std::vector<Vector2d> via{Vector2d(x0, y0), rise};
      // A quarter bend toward the slot's mouth.
      for (int k = 1; k <= 6; ++k) {
        const double t = k / 6.0;
        via.push_back((1 - t) * (1 - t) * rise + 2 * t * (1 - t) * Vector2d(0.5, rise.y()) +
                      t * t * slot_mouth);
      }
      via.push_back(slot_end);
      polyline(via);
    }
    demos.offsets.push_back(static_cast<std::int64_t>(points.size()));
    demos.session_ids.push_back("demo" + std::to_string(d));
  }
  demos.points.resize(static_cast<Eigen::Index>(points.size()), 2);
  for (std::size_t i = 0; i < points.size(); ++i) {
    demos.points.row(static_cast<Eigen::Index>(i)) = points[i].transpose();
  }
  return demos;
}

SafeSet SlotSafeSet(int style, bool obstacle) {
  SafeSet s;
  s.embedding = "stisomap";
  s.model = "ball";
  s.demos = SlotDemos(style, obstacle, 7 + style);
  s.radius = 0.035;
  s.grid = GridAround(s.demos.points, 0.005, s.radius + 0.01, 1000000);
  s.safe = BallSafeCells(s.grid, s.demos, s.radius, true);
  s.liftable.assign(s.grid.cells(), 1);
  return s;
}

// Where the lead can look at the pictures; nothing is written unless the
// environment names a folder.
void MaybeWritePng(const Regions& regions, const std::string& name,
                   const std::vector<std::vector<Vector2d>>& paths = {}) {
  const char* dir = std::getenv("DEMOPLAN_REGIONS_PNG_DIR");
  if (dir == nullptr || *dir == 0) return;
  std::filesystem::create_directories(dir);
  WriteRegionsPng(regions, std::string(dir) + "/" + name + ".png", 3, paths);
}

int RegionAt(const Regions& r, const Vector2d& p) {
  const int c = r.grid.CellOf(p);
  return c < 0 ? -99 : r.labels[c];
}

void ExpectNoViolations(const Regions& r, const SafeSet& s) {
  const nlohmann::json inv = CheckRegionInvariants(r, &s);
  EXPECT_EQ(inv["violations"], 0) << inv.dump(1);
  EXPECT_EQ(inv["coverage"], 1.0) << inv.dump(1);
  EXPECT_EQ(r.invariants["violations"], 0);
}

TEST(Regions, ConvexAreaIsOneRegion) {
  const SafeSet s = ShapeSafeSet(
      80, [](const Vector2d& p) { return p.x() > 0.1 && p.x() < 0.9 && p.y() > 0.2 && p.y() < 0.8; },
      {Vector2d(0.5, 0.77)});
  const Regions r = DecomposeRegions(s, RegionsOptions{}, SilentReporter());
  MaybeWritePng(r, "shape_convex");
  EXPECT_EQ(r.count(), 2) << "the goal and one region";
  ExpectNoViolations(r, s);
}

TEST(Regions, ConvexAreaWithTheGoalInACornerIsOneRegion) {
  // The frontier reaches the far walls and parts into corner pieces; they
  // see the exit, so they stay one region.
  const SafeSet s = ShapeSafeSet(
      90, [](const Vector2d& p) { return p.x() > 0.05 && p.x() < 0.95 && p.y() > 0.3 && p.y() < 0.7; },
      {Vector2d(0.07, 0.68)});
  const Regions r = DecomposeRegions(s, RegionsOptions{}, SilentReporter());
  MaybeWritePng(r, "shape_convex_corner_goal");
  EXPECT_EQ(r.count(), 2) << "the goal and one region";
  ExpectNoViolations(r, s);
}

// A speck of four unsafe cells in a convex area, just below a wide goal:
// below regions.min_hole_cells it does not split the frontier (the cells
// behind it see the goal past it); counted as a hole it splits the area.
TEST(Regions, SmallUnsafeSpeckDoesNotSplitTheFrontier) {
  const auto area = [](const Vector2d& p) {
    return p.x() > 0.1 && p.x() < 0.9 && p.y() > 0.1 && p.y() < 0.8;
  };
  const auto speck = [](const Vector2d& p) {
    return p.x() > 0.5 && p.x() < 0.525 && p.y() > 0.65 && p.y() < 0.675;
  };
  const SafeSet s =
      ShapeSafeSet(80, [&](const Vector2d& p) { return area(p) && !speck(p); },
                   {Vector2d(0.2, 0.77), Vector2d(0.8, 0.77)});
  int speck_cells = 0;
  for (int c = 0; c < s.grid.cells(); ++c) speck_cells += area(s.grid.Centre(c)) && !s.Safe(c);
  ASSERT_EQ(speck_cells, 4) << "a 2 x 2 speck";
  const Regions kept = DecomposeRegions(s, RegionsOptions{}, SilentReporter());
  MaybeWritePng(kept, "shape_speck");
  EXPECT_EQ(kept.count(), 2) << "the goal and one region";
  ExpectNoViolations(kept, s);
  RegionsOptions every_island;
  every_island.min_hole_cells = 0;
  every_island.merge_fraction = 0.0;
  const Regions split = DecomposeRegions(s, every_island, SilentReporter());
  EXPECT_GT(split.count(), 2) << "the speck counted as a hole splits the frontier";
  ExpectNoViolations(split, s);
}

TEST(Regions, LShapedCorridorNeedsAtLeastTwoRegions) {
  const auto inside = [](const Vector2d& p) {
    const bool vertical = p.x() > 0.1 && p.x() < 0.3 && p.y() > 0.1 && p.y() < 0.9;
    const bool horizontal = p.x() > 0.1 && p.x() < 0.9 && p.y() > 0.1 && p.y() < 0.3;
    return vertical || horizontal;
  };
  const SafeSet s = ShapeSafeSet(100, inside, {Vector2d(0.2, 0.87)});
  const Regions r = DecomposeRegions(s, RegionsOptions{}, SilentReporter());
  MaybeWritePng(r, "shape_l_corridor");
  EXPECT_GE(r.count(), 3) << "the goal and at least two regions";
  // The far end of the horizontal arm cannot share a region with the top of
  // the vertical arm.
  EXPECT_NE(RegionAt(r, {0.85, 0.2}), RegionAt(r, {0.2, 0.6}));
  ExpectNoViolations(r, s);
}

TEST(Regions, AnnulusWithGoalOnOneSideGetsRegionsOnBothSidesOfTheHole) {
  const Vector2d centre(0.5, 0.5);
  const auto inside = [&](const Vector2d& p) {
    const double d = (p - centre).norm();
    return d > 0.2 && d < 0.4;
  };
  const SafeSet s = ShapeSafeSet(100, inside, {Vector2d(0.5, 0.85)});
  const Regions r = DecomposeRegions(s, RegionsOptions{}, SilentReporter());
  MaybeWritePng(r, "shape_annulus");
  const int left = RegionAt(r, {0.2, 0.5}), right = RegionAt(r, {0.8, 0.5});
  ASSERT_GT(left, 0);
  ASSERT_GT(right, 0);
  EXPECT_NE(left, right);
  // Neither side's region reaches across the hole.
  for (int c = 0; c < r.grid.cells(); ++c) {
    const Vector2d p = r.grid.Centre(c);
    if (r.labels[c] == left) EXPECT_LT(p.x(), 0.5);
    if (r.labels[c] == right) EXPECT_GT(p.x(), 0.5);
  }
  ExpectNoViolations(r, s);
}

TEST(Regions, HoleInTheMiddleOfACorridorSplitsAndRejoins) {
  // A wide corridor from the bottom to a goal at the top, with a square
  // hole in the middle: the frontier splits around it and meets again below.
  const auto inside = [](const Vector2d& p) {
    const bool corridor = p.x() > 0.2 && p.x() < 0.8 && p.y() > 0.05 && p.y() < 0.95;
    const bool hole = p.x() > 0.4 && p.x() < 0.6 && p.y() > 0.4 && p.y() < 0.6;
    return corridor && !hole;
  };
  const SafeSet s = ShapeSafeSet(100, inside, {Vector2d(0.5, 0.93)});
  const Regions r = DecomposeRegions(s, RegionsOptions{}, SilentReporter());
  MaybeWritePng(r, "shape_corridor_hole");
  EXPECT_NE(RegionAt(r, {0.3, 0.5}), RegionAt(r, {0.7, 0.5}));
  ExpectNoViolations(r, s);
}

TEST(Regions, GoalHoldsEveryDemonstrationEndPoint) {
  for (int style = 0; style < 2; ++style) {
    const SafeSet s = SlotSafeSet(style, false);
    const Regions r = DecomposeRegions(s, RegionsOptions{}, SilentReporter());
    for (int d = 0; d < s.demos.demos(); ++d) EXPECT_EQ(RegionAt(r, s.demos.End(d)), 0);
    EXPECT_FALSE(r.goal_construction.empty());
  }
}

TEST(Regions, SafeCellsCutOffFromTheGoalAreReportedNotAssigned) {
  const auto inside = [](const Vector2d& p) {
    return (p.x() > 0.1 && p.x() < 0.4 && p.y() > 0.1 && p.y() < 0.9) ||
           (p.x() > 0.6 && p.x() < 0.9 && p.y() > 0.1 && p.y() < 0.4);
  };
  const SafeSet s = ShapeSafeSet(60, inside, {Vector2d(0.25, 0.85)});
  const Regions r = DecomposeRegions(s, RegionsOptions{}, SilentReporter());
  EXPECT_EQ(RegionAt(r, {0.75, 0.25}), Regions::kUnreachable);
  EXPECT_GT(r.invariants["unreachable_cells"].get<int>(), 0);
  EXPECT_EQ(r.invariants["violations"], 0);
  EXPECT_NE(r.summary.find("not connected to the goal"), std::string::npos) << r.summary;
}

TEST(Regions, NoSafeEndPointIsAnInputError) {
  const SafeSet s = ShapeSafeSet(
      40, [](const Vector2d& p) { return p.x() < 0.3; }, {Vector2d(0.9, 0.9)});
  EXPECT_THROW(DecomposeRegions(s, RegionsOptions{}, SilentReporter()), InputError);
}

struct DatasetCase {
  std::string name;
  int style;
  bool obstacle;
};

void PrintTo(const DatasetCase& c, std::ostream* out) { *out << c.name; }

class SlotDatasets : public ::testing::TestWithParam<DatasetCase> {};

TEST_P(SlotDatasets, RegionsCoverTheSafeAreaWithVisibleAcyclicExits) {
  const SafeSet s = SlotSafeSet(GetParam().style, GetParam().obstacle);
  const Regions r = DecomposeRegions(s, RegionsOptions{}, SilentReporter());
  const nlohmann::json inv = CheckRegionInvariants(r, &s);
  EXPECT_EQ(inv["cells_in_regions"].get<long long>() + inv["unreachable_cells"].get<long long>(),
            s.SafeCount());
  EXPECT_EQ(inv["unreachable_cells"], 0);
  EXPECT_EQ(inv["cells_not_visible"], 0);
  EXPECT_EQ(inv["cycles"], 0);
  EXPECT_EQ(inv["exit_cells_not_nearer_goal"], 0);
  ExpectNoViolations(r, s);
  // Independent of the invariant checker: successors have smaller ids.
  for (int k = 0; k < r.count(); ++k) {
    for (auto j = r.successor_offsets[k]; j < r.successor_offsets[k + 1]; ++j) {
      EXPECT_LT(r.successors[j], k);
    }
  }
  EXPECT_GE(r.count(), 3);
  EXPECT_LE(r.count(), 200);
}

TEST_P(SlotDatasets, ControlLawReachesTheGoalFromRandomSafeCells) {
  const SafeSet s = SlotSafeSet(GetParam().style, GetParam().obstacle);
  const RegionMap map(DecomposeRegions(s, RegionsOptions{}, SilentReporter()));
  const Regions& r = map.regions();
  std::vector<int> cells;
  for (int c = 0; c < r.grid.cells(); ++c) {
    if (r.labels[c] >= 0) cells.push_back(c);
  }
  std::mt19937 rng(11);
  std::uniform_int_distribution<std::size_t> pick(0, cells.size() - 1);
  std::uniform_real_distribution<double> offset(-0.499, 0.499);
  std::vector<std::vector<Vector2d>> shown;
  for (WaypointPolicy policy :
       {WaypointPolicy::kCentre, WaypointPolicy::kNearest, WaypointPolicy::kCompromise}) {
    for (int trial = 0; trial < 1000; ++trial) {
      const int c = cells[pick(rng)];
      const Vector2d start = r.grid.Centre(c) + r.grid.cell * Vector2d(offset(rng), offset(rng));
      const auto path = map.PathToGoal(start, policy);
      ASSERT_GE(path.size(), 1u);
      EXPECT_TRUE(map.InGoal(path.back())) << "from cell " << c;
      EXPECT_LE(static_cast<int>(path.size()), 2 * r.count() + 1);
      // Each step enters a region nearer the goal (ids decrease), and
      // every step stays in the safe area.
      for (std::size_t i = 1; i < path.size(); ++i) {
        EXPECT_TRUE(map.SegmentSafe(path[i - 1], path[i])) << "step " << i << " from cell " << c;
        EXPECT_LE(map.Locate(path[i]), map.Locate(path[i - 1]));
      }
      if (policy == WaypointPolicy::kCompromise && trial < 12) shown.push_back(path);
    }
  }
  MaybeWritePng(r, "synthetic_" + GetParam().name, shown);
}

INSTANTIATE_TEST_SUITE_P(Synthetic, SlotDatasets,
                         ::testing::Values(DatasetCase{"planar_slot_direct", 0, false},
                                           DatasetCase{"planar_slot_bending", 1, false},
                                           DatasetCase{"planar_slot_obstacle", 0, true}),
                         [](const auto& info) { return info.param.name; });

TEST(Regions, ObstacleHoleGetsRegionsOnBothSides) {
  const SafeSet s = SlotSafeSet(0, true);
  const Regions r = DecomposeRegions(s, RegionsOptions{}, SilentReporter());
  ASSERT_FALSE(s.Safe(s.grid.CellOf({0.5, 0.42}))) << "the obstacle is a hole in the safe area";
  const int left = RegionAt(r, {0.26, 0.42}), right = RegionAt(r, {0.74, 0.42});
  ASSERT_GT(left, 0);
  ASSERT_GT(right, 0);
  EXPECT_NE(left, right);
  for (int c = 0; c < r.grid.cells(); ++c) {
    if (r.labels[c] == left) EXPECT_LT(r.grid.Centre(c).x(), 0.5);
    if (r.labels[c] == right) EXPECT_GT(r.grid.Centre(c).x(), 0.5);
  }
}

TEST(Regions, WaypointPoliciesPickCentreNearestAndBetween) {
  // A wide rectangle: the nearest exit point lies straight ahead, the centre
  // in the middle of the boundary; the compromise lies between them.
  const SafeSet s = ShapeSafeSet(
      80, [](const Vector2d& p) { return p.x() > 0.05 && p.x() < 0.95 && p.y() > 0.05 && p.y() < 0.95; },
      {Vector2d(0.5, 0.9)});
  RegionsOptions options;
  options.band_cells = 1.5;
  const RegionMap map(DecomposeRegions(s, options, SilentReporter()));
  const Vector2d x(0.15, 0.5);
  const int r = map.Locate(x);
  ASSERT_GT(r, 0);
  const auto centre = map.NextWaypoint(x, WaypointPolicy::kCentre);
  const auto nearest = map.NextWaypoint(x, WaypointPolicy::kNearest);
  const auto compromise = map.NextWaypoint(x, WaypointPolicy::kCompromise);
  ASSERT_TRUE(centre && nearest && compromise);
  const Vector2d c = map.regions().boundary_centre.row(r).transpose();
  EXPECT_NEAR((centre->point - c).norm(), 0.0, 1e-12);
  // The nearest visible exit point: no exit cell is closer.
  for (const auto& e : map.ExitBoundary(r)) {
    EXPECT_GE((e - x).norm() + 1e-12, (nearest->point - x).norm());
  }
  EXPECT_LE((compromise->point - x).norm(), (centre->point - x).norm() + 1e-12);
  EXPECT_GE((compromise->point - x).norm() + 1e-12, (nearest->point - x).norm());
  EXPECT_EQ(map.NextWaypoint(Vector2d(0.5, 0.9)), std::nullopt) << "in the goal";
  EXPECT_EQ(map.NextWaypoint(Vector2d(0.01, 0.01)), std::nullopt) << "outside every region";
}

TEST(Regions, NarrowBoundariesPullTheCompromiseTowardTheCentre) {
  const SafeSet s = SlotSafeSet(0, false);
  RegionsOptions wide_options;
  wide_options.compromise_width = 1e-6;  // every boundary counts as wide
  const Regions wide = DecomposeRegions(s, wide_options, SilentReporter());
  RegionsOptions centre_options;
  centre_options.compromise_width = 1e6;  // every boundary counts as narrow
  const Regions centred = DecomposeRegions(s, centre_options, SilentReporter());
  const RegionMap a(wide), b(centred);
  int compared = 0;
  for (int c = 0; c < wide.grid.cells(); c += 37) {
    if (wide.labels[c] <= 0) continue;
    const Vector2d x = wide.grid.Centre(c);
    const auto w = a.NextWaypoint(x, WaypointPolicy::kCompromise);
    const auto n = a.NextWaypoint(x, WaypointPolicy::kNearest);
    const auto k = b.NextWaypoint(x, WaypointPolicy::kCompromise);
    const auto z = b.NextWaypoint(x, WaypointPolicy::kCentre);
    ASSERT_TRUE(w && n && k && z);
    EXPECT_NEAR((w->point - x).norm(), (n->point - x).norm(), 1e-9);
    EXPECT_NEAR((k->point - z->point).norm(), 0.0, 0.02);
    ++compared;
  }
  EXPECT_GT(compared, 50);
}

TEST(Regions, PolygonsHaveTheAreaOfTheirCells) {
  const SafeSet s = SlotSafeSet(0, true);
  const Regions r = DecomposeRegions(s, RegionsOptions{}, SilentReporter());
  std::vector<double> area(r.count(), 0.0);
  for (std::size_t k = 0; k + 1 < r.ring_offsets.size(); ++k) {
    double twice = 0.0;
    for (auto i = r.ring_offsets[k]; i < r.ring_offsets[k + 1]; ++i) {
      const auto j = i + 1 < r.ring_offsets[k + 1] ? i + 1 : r.ring_offsets[k];
      twice += r.ring_vertices(i, 0) * r.ring_vertices(j, 1) -
               r.ring_vertices(j, 0) * r.ring_vertices(i, 1);
    }
    // Outer rings counter-clockwise (positive), holes clockwise (negative).
    if (r.ring_hole[k]) {
      EXPECT_LT(twice, 0);
    } else {
      EXPECT_GT(twice, 0);
    }
    area[r.ring_region[k]] += 0.5 * twice;
  }
  const double cell_area = r.grid.cell * r.grid.cell;
  for (int k = 0; k < r.count(); ++k) {
    EXPECT_NEAR(area[k], r.cell_count[k] * cell_area, 1e-9) << "region " << k;
  }
}

TEST(Regions, SegmentTestAgreesWithDenseSampling) {
  const SafeSet s = SlotSafeSet(0, true);
  const auto& grid = s.grid;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> ux(grid.origin.x(), grid.upper().x());
  std::uniform_real_distribution<double> uy(grid.origin.y(), grid.upper().y());
  int free_segments = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const Vector2d a(ux(rng), uy(rng));
    const Vector2d b = a + 0.15 * Vector2d(ux(rng) - grid.origin.x(), uy(rng) - grid.origin.y()) -
                       Vector2d(0.075, 0.075);
    bool sampled = true;
    const int n = 20000;
    for (int i = 0; i <= n && sampled; ++i) {
      sampled = s.Safe(grid.CellOf(a + (b - a) * (double(i) / n)));
    }
    // Random segments miss grid corners, so the cells they cross are the
    // cells dense samples land in (up to slivers thinner than a sample).
    const bool exact = SegmentFree(grid, s.safe, a, b);
    if (exact) EXPECT_TRUE(sampled) << trial;
    if (sampled && !exact) {
      ADD_FAILURE() << "segment " << trial << " reported blocked but every sample is safe";
    }
    free_segments += exact;
  }
  EXPECT_GT(free_segments, 100);
}

TEST(Regions, NearestCellsMatchBruteForce) {
  const SafeSet s = SlotSafeSet(1, false);
  const RegionMap map(DecomposeRegions(s, RegionsOptions{}, SilentReporter()));
  const auto& r = map.regions();
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-0.3, 1.3);
  for (int trial = 0; trial < 50; ++trial) {
    const Vector2d x(u(rng), u(rng));
    double best = 1e18;
    for (int c = 0; c < r.grid.cells(); ++c) {
      if (r.labels[c] >= 0) best = std::min(best, (r.grid.Centre(c) - x).norm());
    }
    const auto nearest = map.NearestRegionCell(x);
    ASSERT_TRUE(nearest);
    EXPECT_NEAR(nearest->distance, best, 1e-12);
    EXPECT_GE(nearest->region, 0);
    EXPECT_EQ(map.Locate(nearest->point), nearest->region);
    const auto safe = map.NearestSafeCell(x);
    ASSERT_TRUE(safe);
    EXPECT_LE(safe->distance, nearest->distance + 1e-12);
  }
}

TEST(Regions, ArtifactRoundTripsAndValidates) {
  const SafeSet s = SlotSafeSet(0, true);
  const Regions r = DecomposeRegions(s, RegionsOptions{}, SilentReporter());
  const Artifact a = r.ToArtifact();
  EXPECT_NO_THROW(ValidateArtifact(a, "regions"));
  const Regions back = Regions::FromArtifact(a);
  EXPECT_EQ(back.labels, r.labels);
  EXPECT_EQ(back.exit_cells, r.exit_cells);
  EXPECT_EQ(back.successors, r.successors);
  EXPECT_EQ(back.count(), r.count());
  EXPECT_EQ(back.waypoint_policy, r.waypoint_policy);
  EXPECT_EQ(CheckRegionInvariants(back)["violations"], 0);
  const Artifact sa = s.ToArtifact();
  EXPECT_NO_THROW(ValidateArtifact(sa, "safeset"));
  const SafeSet sback = SafeSet::FromArtifact(sa);
  EXPECT_EQ(sback.safe, s.safe);
  EXPECT_EQ(sback.demos.offsets, s.demos.offsets);
  EXPECT_EQ(a.ComputeContentHash(), Regions::FromArtifact(a).ToArtifact().ComputeContentHash());
}

TEST(Regions, DecompositionIsDeterministic) {
  const SafeSet s = SlotSafeSet(1, false);
  const Regions a = DecomposeRegions(s, RegionsOptions{}, SilentReporter());
  const Regions b = DecomposeRegions(s, RegionsOptions{}, SilentReporter());
  EXPECT_EQ(a.labels, b.labels);
  EXPECT_EQ(a.exit_cells, b.exit_cells);
}

TEST(Regions, MergingSliversKeepsTheInvariantsAndNeverAddsRegions) {
  for (int style = 0; style < 2; ++style) {
    const SafeSet s = SlotSafeSet(style, style == 1);
    RegionsOptions unmerged;
    unmerged.merge_fraction = 0.0;
    RegionsOptions coarse;
    coarse.merge_fraction = 0.05;
    const Regions a = DecomposeRegions(s, unmerged, SilentReporter());
    const Regions b = DecomposeRegions(s, RegionsOptions{}, SilentReporter());
    const Regions c = DecomposeRegions(s, coarse, SilentReporter());
    EXPECT_LE(b.count(), a.count());
    EXPECT_LE(c.count(), b.count());
    EXPECT_EQ(a.cost["regions_merged"], 0);
    EXPECT_EQ(c.cost["regions_swept"], a.count());
    ExpectNoViolations(b, s);
    ExpectNoViolations(c, s);
  }
}

TEST(Regions, OptionsCheckNamesTheParameter) {
  RegionsOptions o;
  std::string error;
  EXPECT_TRUE(o.Check(&error));
  o.band_cells = 1.0;
  EXPECT_FALSE(o.Check(&error));
  EXPECT_NE(error.find("regions.band_cells"), std::string::npos);
  o = RegionsOptions{};
  o.waypoint = "fastest";
  EXPECT_FALSE(o.Check(&error));
  EXPECT_NE(error.find("regions.waypoint"), std::string::npos);
  EXPECT_THROW(ParseWaypointPolicy("fastest"), InputError);
}

TEST(Regions, ParametersDeclareThePlanningEmbeddingLikeTheOtherStages) {
  const auto& decls = RegionsParams().Decls();
  ASSERT_FALSE(decls.empty());
  EXPECT_EQ(decls[0].name, "planning.embedding");
  EXPECT_EQ(decls[0].kind, ParamKind::kChoice);
  EXPECT_EQ(decls[0].default_value, "stisomap");
  EXPECT_EQ(decls[0].choices, (std::vector<std::string>{"svd", "isomap", "stisomap"}));
  bool waypoint = false;
  for (const auto& d : decls) waypoint = waypoint || d.name == "regions.waypoint";
  EXPECT_TRUE(waypoint);
}

}  // namespace
}  // namespace demoplan
