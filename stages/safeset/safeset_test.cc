#include "stages/safeset/safeset.h"

#include <cmath>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <random>

#include <fcl/geometry/shape/sphere.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "common/error.h"
#include "schemas/schema.h"
#include "stages/safeset/robot_safe_area.h"

namespace demoplan {
namespace {

using ::testing::Property;
using ::testing::Throws;

using Eigen::Vector2d;

// Sessions of 2 channels from polylines in (j1, j2), and an embedding whose
// planning space is the channel space itself, so that the lift map is the
// identity on the demonstrations.
struct World {
  Trajectories trajectories;
  Embeddings embeddings;
};

World MakeWorld(const std::vector<std::vector<Vector2d>>& polylines, double step,
                const std::string& urdf = "") {
  World w;
  w.trajectories.dataset_name = "test";
  w.trajectories.channel_names = {"j1", "j2"};
  w.trajectories.channel_units = {"rad", "rad"};
  w.trajectories.robot_urdf = urdf;
  std::vector<Vector2d> all;
  for (std::size_t s = 0; s < polylines.size(); ++s) {
    std::vector<Vector2d> samples;
    const auto& via = polylines[s];
    for (std::size_t k = 0; k + 1 < via.size(); ++k) {
      const int n = std::max(1, static_cast<int>(std::ceil((via[k + 1] - via[k]).norm() / step)));
      for (int i = 0; i < n; ++i) samples.push_back(via[k] + (via[k + 1] - via[k]) * (double(i) / n));
    }
    samples.push_back(via.back());
    Session session;
    session.id = "s" + std::to_string(s);
    session.demonstrator = "d";
    session.time_s.resize(static_cast<Eigen::Index>(samples.size()));
    session.q.resize(static_cast<Eigen::Index>(samples.size()), 2);
    for (std::size_t i = 0; i < samples.size(); ++i) {
      session.time_s[static_cast<Eigen::Index>(i)] = 0.01 * static_cast<double>(i);
      session.q.row(static_cast<Eigen::Index>(i)) = samples[i].transpose();
    }
    w.trajectories.sessions.push_back(session);
    all.insert(all.end(), samples.begin(), samples.end());
  }
  MethodEmbedding e;
  e.coords.resize(static_cast<Eigen::Index>(all.size()), 2);
  for (std::size_t i = 0; i < all.size(); ++i) {
    e.coords.row(static_cast<Eigen::Index>(i)) = all[i].transpose();
    e.point_index.push_back(static_cast<std::int64_t>(i));
  }
  e.eigenvalues = Eigen::Vector2d(1.0, 1.0);
  w.embeddings.dmax = 2;
  w.embeddings.methods["stisomap"] = e;
  return w;
}

LiftMap LiftOf(const World& w) {
  LiftOptions options;
  options.planning_embedding = "stisomap";
  return LiftMap(BuildLiftMap(w.embeddings, w.trajectories, nullptr, options, SilentReporter()));
}

double DistanceToSegment(const Vector2d& p, const Vector2d& a, const Vector2d& b) {
  const Vector2d ab = b - a;
  const double t = ab.squaredNorm() > 0 ? std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

TEST(SafeSet, BallCellsAreThoseWithinTheRadiusOfAPointOrSegment) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  PlanningDemos demos;
  std::vector<Vector2d> points;
  for (int s = 0; s < 4; ++s) {
    Vector2d p(u(rng), u(rng));
    for (int i = 0; i < 15; ++i) {
      points.push_back(p);
      p += 0.06 * Vector2d(u(rng) - 0.5, u(rng) - 0.3);
    }
    demos.offsets.push_back(static_cast<std::int64_t>(points.size()));
    demos.session_ids.push_back("s");
  }
  demos.points.resize(static_cast<Eigen::Index>(points.size()), 2);
  for (std::size_t i = 0; i < points.size(); ++i) demos.points.row(i) = points[i].transpose();
  const double radius = 0.045;
  const PlanningGrid grid = GridAround(demos.points, 0.01, radius + 0.02, 1000000);
  for (bool segments : {false, true}) {
    const auto safe = BallSafeCells(grid, demos, radius, segments);
    int disagreements = 0, count = 0;
    for (int c = 0; c < grid.cells(); ++c) {
      const Vector2d p = grid.Centre(c);
      double best = 1e9;
      for (int s = 0; s < demos.demos(); ++s) {
        for (auto i = demos.offsets[s]; i < demos.offsets[s + 1]; ++i) {
          const Vector2d a = demos.points.row(i).transpose();
          best = std::min(best, (p - a).norm());
          if (segments && i + 1 < demos.offsets[s + 1]) {
            best = std::min(best, DistanceToSegment(p, a, demos.points.row(i + 1).transpose()));
          }
        }
      }
      disagreements += (best <= radius) != (safe[c] != 0);
      count += safe[c];
    }
    EXPECT_EQ(disagreements, 0) << "segments " << segments;
    EXPECT_GT(count, 100);
  }
}

TEST(SafeSet, GridCoversTheBoundsPlusTheMargin) {
  Eigen::MatrixX2d points(3, 2);
  points << 0.0, 0.0, 2.0, 1.0, 1.0, -0.5;
  const PlanningGrid grid = GridAround(points, 0.1, 0.25, 100000);
  EXPECT_LE(grid.origin.x(), -0.25 + 1e-12);
  EXPECT_LE(grid.origin.y(), -0.75 + 1e-12);
  EXPECT_GE(grid.upper().x(), 2.25 - 1e-12);
  EXPECT_GE(grid.upper().y(), 1.25 - 1e-12);
  EXPECT_EQ(grid.CellOf(grid.Centre(17)), 17);
  EXPECT_EQ(grid.CellOf(Vector2d(-10, 0)), -1);
  EXPECT_THAT([&] { GridAround(points, 1e-4, 0.0, 1000); },
              Throws<InputError>(Property(&InputError::where, "safeset.resolution")));
}

TEST(SafeSet, DemonstrationsFollowTheSessionsAndSkipDroppedPoints) {
  World w = MakeWorld({{{0, 0}, {1, 0}}, {{0, 1}, {1, 1}}}, 0.25);
  // Drop stacked row 1 (session 0) from the embedding.
  MethodEmbedding& e = w.embeddings.methods["stisomap"];
  Eigen::MatrixXd coords(e.coords.rows() - 1, 2);
  coords << e.coords.topRows(1), e.coords.bottomRows(e.coords.rows() - 2);
  e.coords = coords;
  e.point_index.erase(e.point_index.begin() + 1);
  const PlanningDemos demos = PlanningDemonstrations(w.embeddings, w.trajectories, "stisomap");
  ASSERT_EQ(demos.demos(), 2);
  EXPECT_EQ(demos.offsets[1], 4);
  EXPECT_EQ(demos.End(0), Vector2d(1, 0));
  EXPECT_EQ(demos.Start(1), Vector2d(0, 1));
  EXPECT_THROW(PlanningDemonstrations(w.embeddings, w.trajectories, "isomap"), InputError);
}

TEST(SafeSet, DatasetWithoutRobotModelUsesTheBallModelAndSaysSo) {
  const World w = MakeWorld({{{0, 0}, {1, 0.2}}, {{0, 0.3}, {1, 0.25}}, {{0.1, 1}, {1, 0.3}}}, 0.02);
  const LiftMap lift = LiftOf(w);
  SafeSetOptions options;
  options.model = "robot";
  options.resolution = 0.01;
  const SafeSet s = ComputeSafeSet(w.embeddings, lift, w.trajectories, options, SilentReporter());
  EXPECT_EQ(s.model, "ball");
  EXPECT_NE(s.model_note.find("no robot model"), std::string::npos);
  EXPECT_NE(s.summary.find("no robot model"), std::string::npos) << s.summary;
  EXPECT_GT(s.SafeCount(), 0);
  EXPECT_NO_THROW(ValidateArtifact(s.ToArtifact(), "safeset"));
}

TEST(SafeSet, BallCellsOutsideTheTriangulationAreUnsafe) {
  const World w = MakeWorld({{{0, 0}, {1, 0}}, {{0, 0.5}, {1, 0.5}}}, 0.05);
  const LiftMap lift = LiftOf(w);
  SafeSetOptions options;
  options.model = "ball";
  options.resolution = 0.01;
  options.radius = 0.05;
  const SafeSet inside = ComputeSafeSet(w.embeddings, lift, w.trajectories, options, SilentReporter());
  options.within_triangulation = false;
  const SafeSet all = ComputeSafeSet(w.embeddings, lift, w.trajectories, options, SilentReporter());
  EXPECT_LT(inside.SafeCount(), all.SafeCount());
  for (int c = 0; c < inside.grid.cells(); ++c) {
    // Outside the triangulation only cells a demonstration crosses (or
    // passes within a cell of) are safe.
    const bool located = lift.Locate(inside.grid.Centre(c)).has_value();
    if (inside.safe[c] && !located) EXPECT_TRUE(inside.demonstrated[c]);
    EXPECT_EQ(inside.liftable[c] != 0, located || inside.demonstrated[c] != 0);
  }
}

// Every cell a demonstration's embedded path passes through: the path
// sampled every 1/32 cell (an independent reference for the rasterisation).
std::vector<int> CrossedCells(const SafeSet& s) {
  std::vector<int> cells;
  for (int d = 0; d < s.demos.demos(); ++d) {
    for (auto i = s.demos.offsets[d]; i + 1 < s.demos.offsets[d + 1]; ++i) {
      const Vector2d a = s.demos.points.row(i).transpose(), b = s.demos.points.row(i + 1).transpose();
      const int steps = 1 + static_cast<int>(32.0 * (b - a).norm() / s.grid.cell);
      for (int k = 0; k <= steps; ++k) cells.push_back(s.grid.CellOf(a + (b - a) * (double(k) / steps)));
    }
  }
  return cells;
}

TEST(SafeSet, CrossedCellsAreExactlyTheCellsTheSegmentsPass) {
  // Independent reference: a cell is crossed when the segment meets its open
  // square (a point of dense sampling falls strictly inside), and no cell is
  // crossed that the segment does not come within a hair of. Axis-parallel
  // segments, segments on cell edges and through corners included.
  PlanningGrid grid;
  grid.cell = 0.1;
  grid.origin = Vector2d(-1.0, -1.0);
  grid.nx = grid.ny = 20;
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.95, 0.95);
  std::vector<std::pair<Vector2d, Vector2d>> segments = {
      {{0.0, -0.5}, {0.0, 0.5}},   {{-0.5, 0.25}, {0.5, 0.25}}, {{0.05, -0.5}, {0.05, 0.5}},
      {{-0.3, -0.3}, {0.3, 0.3}},  {{0.2, 0.2}, {0.2, 0.2}},    {{0.5, 0.45}, {-0.5, 0.45}}};
  for (int k = 0; k < 40; ++k) segments.push_back({{u(rng), u(rng)}, {u(rng), u(rng)}});
  for (const auto& [a, b] : segments) {
    PlanningDemos demos;
    demos.points.resize(2, 2);
    demos.points.row(0) = a.transpose();
    demos.points.row(1) = b.transpose();
    demos.offsets = {0, 2};
    demos.session_ids = {"s"};
    std::vector<std::uint8_t> crossed;
    DemonstratedCells(grid, demos, {}, &crossed);
    const int steps = 20000;
    std::vector<std::uint8_t> met(grid.cells(), 0);
    for (int i = 0; i <= steps; ++i) {
      const Vector2d p = (a + (b - a) * (double(i) / steps) - grid.origin) / grid.cell;
      const Vector2d f = p - p.array().floor().matrix();
      if (f.minCoeff() > 1e-6 && f.maxCoeff() < 1.0 - 1e-6) met[grid.CellOf(a + (b - a) * (double(i) / steps))] = 1;
    }
    for (int c = 0; c < grid.cells(); ++c) {
      if (met[c]) EXPECT_TRUE(crossed[c]) << "cell " << c << " of " << a.transpose() << " -> " << b.transpose();
      if (!crossed[c]) continue;
      // Distance from the segment to the cell's closed square.
      const Vector2d lo = grid.Centre(c) - Vector2d::Constant(0.5 * grid.cell);
      const Vector2d hi = lo + Vector2d::Constant(grid.cell);
      double nearest = 1e9;
      for (int i = 0; i <= steps; ++i) {
        const Vector2d p = a + (b - a) * (double(i) / steps);
        nearest = std::min(nearest, (p - p.cwiseMax(lo).cwiseMin(hi)).norm());
      }
      EXPECT_LE(nearest, 1e-3 * grid.cell) << "cell " << c << " of " << a.transpose() << " -> " << b.transpose();
    }
  }
}

TEST(SafeSet, EveryCellADemonstrationCrossesIsSafeEvenOutsideTheTriangulation) {
  // Two strokes that cross, and a thin one whose cells' centres lie outside
  // the triangulation of its own points.
  for (const double resolution : {0.01, 0.037}) {
    const World w =
        MakeWorld({{{0, 0}, {1, 0.3}}, {{0, 0.3}, {1, 0}}, {{0.1, 0.6}, {0.9, 0.61}}}, 0.05);
    const LiftMap lift = LiftOf(w);
    SafeSetOptions options;
    options.model = "ball";
    options.resolution = resolution;
    options.radius = 0.5 * resolution;  // thinner than a cell: the balls alone leave gaps
    options.segments = false;
    const SafeSet safe = ComputeSafeSet(w.embeddings, lift, w.trajectories, options, SilentReporter());
    int crossed = 0;
    for (int c : CrossedCells(safe)) {
      ASSERT_GE(c, 0);
      EXPECT_TRUE(safe.Safe(c)) << "cell " << c << " at resolution " << resolution;
      ++crossed;
    }
    EXPECT_GT(crossed, 100);
    EXPECT_EQ(safe.cost["safe_components"].get<int>(), 2) << "the crossing strokes and the thin one";
  }
}

TEST(SafeSet, ParametersUseTheContractNames) {
  std::vector<std::string> names;
  for (const auto& d : SafeSetParams().Decls()) names.push_back(d.name);
  for (const char* name : {"planning.embedding", "safeset.model", "safeset.radius", "safeset.resolution"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), name), names.end()) << name;
  }
  const auto& d = SafeSetParams().Decls()[0];
  EXPECT_EQ(d.name, "planning.embedding");
  EXPECT_EQ(d.default_value, "stisomap");
  EXPECT_EQ(d.choices, (std::vector<std::string>{"svd", "isomap", "stisomap"}));
  SafeSetOptions o;
  std::string error;
  EXPECT_TRUE(o.Check(&error));
  o.model = "cloud";
  EXPECT_FALSE(o.Check(&error));
  EXPECT_NE(error.find("safeset.model"), std::string::npos);
}

// A planar two-link arm turning about z, its links covered by spheres.
constexpr const char* kPlanarArm = R"(<?xml version="1.0"?>
<robot name="planar_rr">
  <link name="base"/>
  <link name="upper">
    <collision><origin xyz="0.1 0 0"/><geometry><sphere radius="0.06"/></geometry></collision>
    <collision><origin xyz="0.25 0 0"/><geometry><sphere radius="0.06"/></geometry></collision>
    <collision><origin xyz="0.4 0 0"/><geometry><sphere radius="0.06"/></geometry></collision>
  </link>
  <link name="fore">
    <collision><origin xyz="0.1 0 0"/><geometry><sphere radius="0.05"/></geometry></collision>
    <collision><origin xyz="0.25 0 0"/><geometry><sphere radius="0.05"/></geometry></collision>
    <collision><origin xyz="0.4 0 0"/><geometry><sphere radius="0.05"/></geometry></collision>
  </link>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="upper"/><origin xyz="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-0.2" upper="1.2" effort="1" velocity="1"/>
  </joint>
  <joint name="j2" type="revolute">
    <parent link="upper"/><child link="fore"/><origin xyz="0.5 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-0.2" upper="0.9" effort="1" velocity="1"/>
  </joint>
</robot>
)";

class RobotSafeSet : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    const auto dir = std::filesystem::temp_directory_path() /
                     ("demoplan_safeset_test_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    urdf_ = (dir / "planar_rr.urdf").string();
    std::ofstream(urdf_) << kPlanarArm;
    // Two sweeps of the shoulder at elbow 0 and 1 (beyond the elbow's
    // 0.9 limit), joined by an elbow sweep at shoulder 0: the triangulation
    // covers the square, the arm swept only its edges.
    world_ = new World(MakeWorld({{{0, 0}, {1, 0}}, {{0, 1}, {1, 1}}, {{0, 0}, {0, 1}}}, 0.02, urdf_));
    // The joint limits as ingest attaches them from the model.
    world_->trajectories.lower = Vector2d(-0.2, -0.2);
    world_->trajectories.upper = Vector2d(1.2, 0.9);
    lift_ = new LiftMap(LiftOf(*world_));
    options_.model = "robot";
    options_.resolution = 0.025;
    options_.octree_resolution_m = 0.02;
    options_.buffer_m = 0.02;
    safe_ = new SafeSet(
        ComputeSafeSet(world_->embeddings, *lift_, world_->trajectories, options_, SilentReporter()));
  }
  static void TearDownTestSuite() {
    delete safe_;
    delete lift_;
    delete world_;
  }

  static std::string urdf_;
  static World* world_;
  static LiftMap* lift_;
  static SafeSet* safe_;
  static SafeSetOptions options_;
};
std::string RobotSafeSet::urdf_;
World* RobotSafeSet::world_ = nullptr;
LiftMap* RobotSafeSet::lift_ = nullptr;
SafeSet* RobotSafeSet::safe_ = nullptr;
SafeSetOptions RobotSafeSet::options_;

TEST_F(RobotSafeSet, ReportsTheRobotModelAndItsCost) {
  EXPECT_EQ(safe_->model, "robot");
  EXPECT_TRUE(safe_->model_note.empty());
  for (const char* key : {"swept_voxels", "collision_queries", "rejected_joint_limits",
                          "rejected_leaves_swept_volume", "rejected_outside_triangulation"}) {
    EXPECT_TRUE(safe_->cost.contains(key)) << key;
  }
  EXPECT_GT(safe_->cost["collision_queries"].get<long long>(), 0);
  EXPECT_EQ(safe_->cost["cells_checked"].get<long long>() +
                safe_->cost["rejected_outside_triangulation"].get<long long>(),
            safe_->grid.cells());
  EXPECT_NO_THROW(ValidateArtifact(safe_->ToArtifact(), "safeset"));
}

TEST_F(RobotSafeSet, DemonstratedConfigurationsWithinLimitsAreSafe) {
  const RobotModel robot = RobotModel::Load(urdf_);
  int checked = 0;
  for (const auto& session : world_->trajectories.sessions) {
    for (Eigen::Index i = 0; i < session.q.rows(); ++i) {
      const Vector2d q = session.q.row(i).transpose();
      const int c = safe_->grid.CellOf(q);
      const Vector2d centre = safe_->grid.Centre(c);
      if (!safe_->liftable[c] || !robot.WithinLimits(lift_->LiftLocally(centre))) continue;
      // The cell centre is a lifted configuration within a cell of a
      // demonstrated one: its bodies move a few mm, inside the buffer.
      EXPECT_TRUE(safe_->Safe(c)) << "cell of demonstrated q = " << q.transpose();
      ++checked;
    }
  }
  EXPECT_GT(checked, 50);
}

TEST_F(RobotSafeSet, EveryCellADemonstrationWithinTheLimitsCrossesIsSafe) {
  // Demonstration 0 sweeps the shoulder at elbow 0, inside the limits.
  SafeSet first = *safe_;
  first.demos.offsets.resize(2);
  int crossed = 0;
  for (int c : CrossedCells(first)) {
    EXPECT_TRUE(safe_->Safe(c)) << "cell " << c;
    ++crossed;
  }
  EXPECT_GT(crossed, 40);
}

TEST_F(RobotSafeSet, LiftedConfigurationsBeyondJointLimitsAreUnsafe) {
  EXPECT_GT(safe_->cost["rejected_joint_limits"].get<long long>(), 0);
  for (int c = 0; c < safe_->grid.cells(); ++c) {
    const Vector2d p = safe_->grid.Centre(c);
    // A cell the demonstration crosses at the limit itself (elbow 0.9, on
    // a cell's edge) holds a demonstrated configuration; beyond it, none.
    if (safe_->liftable[c] && p.y() > 0.9 + safe_->grid.cell) {
      EXPECT_FALSE(safe_->Safe(c)) << "cell " << c << " at " << p.transpose() << " demonstrated "
                                   << int(safe_->demonstrated[c]);
    }
  }
}

TEST_F(RobotSafeSet, CellsAgreeWithABruteForceCoverageOracle) {
  // Independent reference: sphere centres of densely interpolated
  // demonstrations; a body point is covered to the distance from it to the
  // nearest demonstrated sphere.
  const RobotModel robot = RobotModel::Load(urdf_);
  const auto& shapes = robot.collision_shapes();
  std::vector<std::pair<Eigen::Vector3d, double>> swept;
  for (const auto& session : world_->trajectories.sessions) {
    for (Eigen::Index i = 0; i + 1 < session.q.rows(); ++i) {
      for (int k = 0; k < 4; ++k) {
        const Eigen::VectorXd q = session.q.row(i).transpose() +
                                  (session.q.row(i + 1) - session.q.row(i)).transpose() * (k / 4.0);
        const auto poses = robot.CollisionPoses(robot.LinkPoses(q));
        for (std::size_t s = 0; s < shapes.size(); ++s) {
          swept.push_back({poses[s].translation(),
                           static_cast<const fcl::Sphered&>(*shapes[s].geometry).radius});
        }
      }
    }
  }
  const auto uncovered = [&](const Eigen::VectorXd& q) {
    const auto poses = robot.CollisionPoses(robot.LinkPoses(q));
    double worst = 0.0;
    for (std::size_t s = 0; s < shapes.size(); ++s) {
      const double r = static_cast<const fcl::Sphered&>(*shapes[s].geometry).radius;
      for (int a = 0; a < 24; ++a) {
        for (int b = -3; b <= 3; ++b) {
          const double phi = 2 * M_PI * a / 24, theta = M_PI / 2 * b / 3.0;
          const Eigen::Vector3d p = poses[s].translation() +
                                    r * Eigen::Vector3d(std::cos(theta) * std::cos(phi),
                                                        std::cos(theta) * std::sin(phi),
                                                        std::sin(theta));
          double best = 1e9;
          for (const auto& [centre, radius] : swept) best = std::min(best, (p - centre).norm() - radius);
          worst = std::max(worst, best);
        }
      }
    }
    return worst;
  };
  const double voxel = options_.octree_resolution_m, buffer = options_.buffer_m;
  std::mt19937 rng(2);
  std::vector<int> cells;
  for (int c = 0; c < safe_->grid.cells(); ++c) {
    // Cells a demonstration passes are safe by what was demonstrated there,
    // not by the lifted configuration: the oracle judges the others.
    if (safe_->liftable[c] && !safe_->demonstrated[c] && safe_->grid.Centre(c).y() < 0.9) {
      cells.push_back(c);
    }
  }
  std::shuffle(cells.begin(), cells.end(), rng);
  int safe_seen = 0, unsafe_seen = 0;
  for (std::size_t i = 0; i < cells.size() && i < 60; ++i) {
    const int c = cells[i];
    const double worst = uncovered(lift_->LiftLocally(safe_->grid.Centre(c)));
    if (safe_->Safe(c)) {
      EXPECT_LE(worst, buffer + std::sqrt(3.0) * voxel + 0.005) << "cell " << c;
      ++safe_seen;
    } else {
      EXPECT_GE(worst, buffer - 0.02) << "cell " << c;
      ++unsafe_seen;
    }
  }
  EXPECT_GT(safe_seen, 5);
  EXPECT_GT(unsafe_seen, 5);
}

TEST(SweptVolume, MarksTheSweptBodiesAndNotTheSpaceBeyond) {
  const RobotModel robot = RobotModel::FromString(kPlanarArm, ".", "planar_rr");
  Eigen::MatrixXd demo(2, 2);
  demo << 0.0, 0.0, 0.5, 0.0;
  const SweptVolume volume(robot, {demo}, 0.01, 0.0, SilentReporter());
  // The upper arm's last sphere sweeps an arc of radius 0.4 from 0 to 0.5 rad.
  EXPECT_TRUE(volume.Swept(Eigen::Vector3d(0.4 * std::cos(0.25), 0.4 * std::sin(0.25), 0.0)));
  EXPECT_FALSE(volume.Swept(Eigen::Vector3d(0.4 * std::cos(-0.4), 0.4 * std::sin(-0.4), 0.0)));
  EXPECT_TRUE(volume.BodiesInside(Eigen::Vector2d(0.25, 0.0)));
  EXPECT_FALSE(volume.BodiesInside(Eigen::Vector2d(0.25, 0.6)));
  EXPECT_FALSE(volume.BodiesInside(Eigen::Vector2d(-0.5, 0.0)));
}

TEST(SweptVolume, SameVoxelsOnOneThreadAsOnAll) {
  // Demonstrations that cross and revisit poses, so that many bodies share
  // a bucket and the first of each is the one swept.
  const RobotModel robot = RobotModel::FromString(kPlanarArm, ".", "planar_rr");
  for (const unsigned seed : {1u, 2u, 3u}) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> angle(-1.2, 1.2);
    std::vector<Eigen::MatrixXd> demos;
    for (int d = 0; d < 12; ++d) {
      Eigen::MatrixXd demo(30, 2);
      const Eigen::Vector2d from(angle(rng), angle(rng)), to(angle(rng), angle(rng));
      for (int i = 0; i < demo.rows(); ++i) {
        demo.row(i) = (from + (to - from) * (i / 29.0)).transpose();
      }
      demos.push_back(demo);
    }
    const auto build = [&](int threads) {
      tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
      return SweptVolume(robot, demos, 0.01, 0.03, SilentReporter());
    };
    const SweptVolume one = build(1), all = build(4);
    EXPECT_EQ(one.swept_voxels(), all.swept_voxels()) << "seed " << seed;
    EXPECT_EQ(one.configurations_sampled(), all.configurations_sampled());
    EXPECT_GT(one.swept_voxels(), 0);
    int differ = 0;
    for (double x = -1.0; x <= 1.0; x += 0.005) {
      for (double y = -1.0; y <= 1.0; y += 0.005) {
        const Eigen::Vector3d p(x, y, 0.0);
        differ += one.Swept(p) != all.Swept(p);
      }
    }
    EXPECT_EQ(differ, 0) << "seed " << seed;
  }
}

}  // namespace
}  // namespace demoplan
