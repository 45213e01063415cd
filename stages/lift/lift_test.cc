#include "stages/lift/lift.h"

#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include <Eigen/LU>
#include <gtest/gtest.h>

#include "common/error.h"

namespace demoplan {
namespace {

constexpr int kChannels = 7;

// A smooth, curved 2-D sheet in 7-D: the configuration of planning point (x, y).
Eigen::VectorXd Sheet(double x, double y) {
  Eigen::VectorXd q(kChannels);
  q << x, y, 0.3 * x * x, 0.2 * std::sin(2.0 * y), 0.5 * x - 0.1 * y, 0.1 * x * y,
      0.05 * std::cos(x);
  return q;
}

// An affine map of the planning point, which barycentric interpolation
// reproduces exactly.
Eigen::VectorXd Affine(double x, double y) {
  Eigen::VectorXd q(kChannels);
  for (int c = 0; c < kChannels; ++c) q(c) = 0.1 * c + (c + 1) * 0.3 * x - (c - 3) * 0.2 * y;
  return q;
}

// Embeddings and trajectories with one session whose samples are `coords`
// in the planning space and `configs` in configuration space.
struct World {
  Embeddings embeddings;
  Trajectories trajectories;
};

World MakeWorld(const Eigen::MatrixXd& coords, const Eigen::MatrixXd& configs,
                const std::string& method = "stisomap") {
  World w;
  MethodEmbedding m;
  m.coords = coords;
  m.eigenvalues = Eigen::VectorXd::Ones(coords.cols());
  for (Eigen::Index i = 0; i < coords.rows(); ++i) m.point_index.push_back(i);
  w.embeddings.dmax = static_cast<int>(coords.cols());
  w.embeddings.methods[method] = m;
  w.trajectories.dataset_name = "synthetic";
  for (Eigen::Index c = 0; c < configs.cols(); ++c) {
    w.trajectories.channel_names.push_back("j" + std::to_string(c + 1));
    w.trajectories.channel_units.push_back("rad");
  }
  Session s;
  s.id = "s1";
  s.time_s = Eigen::VectorXd::LinSpaced(configs.rows(), 0.0, 0.01 * (configs.rows() - 1));
  s.q = configs;
  w.trajectories.sessions.push_back(s);
  return w;
}

// Random planning points in [-1, 1]^2 on a sheet (or an affine map).
World RandomWorld(int n, bool affine, unsigned seed = 7) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::MatrixXd coords(n, 2), configs(n, kChannels);
  for (int i = 0; i < n; ++i) {
    coords(i, 0) = u(rng);
    coords(i, 1) = u(rng);
    configs.row(i) = (affine ? Affine(coords(i, 0), coords(i, 1))
                             : Sheet(coords(i, 0), coords(i, 1)))
                         .transpose();
  }
  return MakeWorld(coords, configs);
}

LiftMap Build(const World& w, const LiftOptions& options = {}) {
  return LiftMap(BuildLiftMap(w.embeddings, w.trajectories, nullptr, options, SilentReporter()));
}

// Brute force: the triangle containing p, with its barycentric weights.
bool BruteForceLocate(const LiftMapData& d, const Eigen::Vector2d& p, std::array<int, 3>* tri,
                      std::array<double, 3>* w) {
  for (const auto& t : d.triangles) {
    Eigen::Vector2d a = d.vertex_coords.row(t[0]), b = d.vertex_coords.row(t[1]),
                    c = d.vertex_coords.row(t[2]);
    Eigen::Matrix2d m;
    m << b - a, c - a;
    Eigen::Vector2d bc = m.inverse() * (p - a);
    const double w0 = 1.0 - bc(0) - bc(1);
    if (w0 >= -1e-12 && bc(0) >= -1e-12 && bc(1) >= -1e-12) {
      *tri = {t[0], t[1], t[2]};
      *w = {w0, bc(0), bc(1)};
      return true;
    }
  }
  return false;
}

TEST(Lift, VertexLiftsToItsOwnConfiguration) {
  const World w = RandomWorld(300, false);
  const LiftMap map = Build(w);
  ASSERT_EQ(map.data().vertices(), 300);
  const Eigen::MatrixXd configs = w.trajectories.Stacked();
  for (int i = 0; i < 300; ++i) {
    const Eigen::Vector2d p = w.embeddings.methods.at("stisomap").coords.row(i);
    const auto q = map.Lift(p);
    ASSERT_TRUE(q.has_value()) << "vertex " << i;
    EXPECT_LT((*q - configs.row(i).transpose()).cwiseAbs().maxCoeff(), 1e-15) << "vertex " << i;
  }
}

TEST(Lift, BarycentricWeightsAreNonNegativeAndSumToOneInside) {
  const World w = RandomWorld(300, false);
  const LiftMap map = Build(w);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  int inside = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    const Eigen::Vector2d p(u(rng), u(rng));
    std::array<int, 3> tri;
    std::array<double, 3> expected;
    const bool brute = BruteForceLocate(map.data(), p, &tri, &expected);
    const auto loc = map.Locate(p);
    ASSERT_EQ(loc.has_value(), brute) << p.transpose();
    if (!loc) continue;
    ++inside;
    double sum = 0.0;
    Eigen::Vector2d reconstructed = Eigen::Vector2d::Zero();
    for (int i = 0; i < 3; ++i) {
      EXPECT_GE(loc->weights[i], 0.0);
      sum += loc->weights[i];
      if (loc->vertices[i] >= 0) {
        reconstructed += loc->weights[i] * map.data().vertex_coords.row(loc->vertices[i]).transpose();
      }
    }
    EXPECT_NEAR(sum, 1.0, 1e-14);
    EXPECT_LT((reconstructed - p).norm(), 1e-12);
    // The same interpolation as the brute-force triangle.
    Eigen::VectorXd q_brute = Eigen::VectorXd::Zero(kChannels);
    for (int i = 0; i < 3; ++i) {
      q_brute += expected[i] * map.data().vertex_configurations.row(tri[i]).transpose();
    }
    EXPECT_LT((*map.Lift(p) - q_brute).norm(), 1e-10);
  }
  EXPECT_GT(inside, 1500);
}

TEST(Lift, AffineConfigurationsAreReproducedExactlyInside) {
  const World w = RandomWorld(100, true);
  const LiftMap map = Build(w);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-0.8, 0.8);
  int lifted = 0;
  for (int trial = 0; trial < 500; ++trial) {
    const double x = u(rng), y = u(rng);
    const auto q = map.Lift(Eigen::Vector2d(x, y));
    if (!q) continue;
    ++lifted;
    EXPECT_LT((*q - Affine(x, y)).norm(), 1e-12);
  }
  EXPECT_GT(lifted, 400);
}

TEST(Lift, OutsideTheTriangulationIsNotLiftable) {
  // A triangle of demonstrations: (0,0), (1,0), (0,1) and points inside.
  Eigen::MatrixXd coords(5, 2);
  coords << 0, 0, 1, 0, 0, 1, 0.2, 0.2, 0.1, 0.3;
  Eigen::MatrixXd configs(5, kChannels);
  for (int i = 0; i < 5; ++i) configs.row(i) = Sheet(coords(i, 0), coords(i, 1)).transpose();
  const LiftMap map = Build(MakeWorld(coords, configs));
  // Inside the bounding box but outside the hull; far away; not finite.
  for (const Eigen::Vector2d& p :
       {Eigen::Vector2d(0.8, 0.8), Eigen::Vector2d(0.5 + 1e-12, 0.5), Eigen::Vector2d(-1e-9, 0.5),
        Eigen::Vector2d(50.0, -3.0), Eigen::Vector2d(std::nan(""), 0.0)}) {
    EXPECT_FALSE(map.Locate(p).has_value()) << p.transpose();
    EXPECT_FALSE(map.Lift(p).has_value()) << p.transpose();
  }
  EXPECT_THROW(map.LiftOrThrow(Eigen::Vector2d(0.8, 0.8), "query"), InputError);
  // On the hull edge is inside (exact predicates).
  EXPECT_TRUE(map.Lift(Eigen::Vector2d(0.5, 0.5)).has_value());
  EXPECT_TRUE(map.Lift(Eigen::Vector2d(0.0, 0.5)).has_value());
}

TEST(Lift, DuplicatePointsAreMergedAndTheirConfigurationsAveraged) {
  Eigen::MatrixXd coords(6, 2);
  coords << 0, 0, 1, 0, 0, 1, 1, 1, 0.5, 0.5, 0.5, 0.5;
  Eigen::MatrixXd configs = Eigen::MatrixXd::Zero(6, kChannels);
  for (int i = 0; i < 6; ++i) configs.row(i).setConstant(i);
  const World w = MakeWorld(coords, configs);
  const LiftMapData d = BuildLiftMap(w.embeddings, w.trajectories, nullptr, {}, SilentReporter());
  EXPECT_EQ(d.points(), 6);
  EXPECT_EQ(d.vertices(), 5);
  EXPECT_EQ(d.vertex_of_point[4], d.vertex_of_point[5]);
  EXPECT_EQ(d.vertex_members[d.vertex_of_point[4]], 2);
  EXPECT_NE(d.summary.find("1 duplicate merged"), std::string::npos) << d.summary;
  const LiftMap map(d);
  const auto q = map.Lift(Eigen::Vector2d(0.5, 0.5));
  ASSERT_TRUE(q.has_value());
  EXPECT_NEAR((*q)(0), 4.5, 1e-15);
}

TEST(Lift, NearDuplicatesWithinTheToleranceAreMerged) {
  Eigen::MatrixXd coords(5, 2);
  coords << 0, 0, 1, 0, 0, 1, 0.5, 0.5, 0.5 + 1e-7, 0.5;
  Eigen::MatrixXd configs = Eigen::MatrixXd::Zero(5, kChannels);
  for (int i = 0; i < 5; ++i) configs.row(i).setConstant(i);
  const World w = MakeWorld(coords, configs);
  LiftOptions tight;
  tight.merge_tolerance = 1e-9;
  EXPECT_EQ(BuildLiftMap(w.embeddings, w.trajectories, nullptr, tight, SilentReporter()).vertices(), 5);
  LiftOptions loose;
  loose.merge_tolerance = 1e-6;
  const LiftMapData d = BuildLiftMap(w.embeddings, w.trajectories, nullptr, loose, SilentReporter());
  EXPECT_EQ(d.vertices(), 4);
  EXPECT_NEAR(d.vertex_configurations(d.vertex_of_point[3], 0), 3.5, 1e-15);
}

TEST(Lift, CollinearPointsLiftOnlyOnTheirLine) {
  Eigen::MatrixXd coords(4, 2);
  coords << 0, 0, 1, 1, 2, 2, 3, 3;
  Eigen::MatrixXd configs = Eigen::MatrixXd::Zero(4, kChannels);
  for (int i = 0; i < 4; ++i) configs.row(i).setConstant(10.0 * i);
  const World w = MakeWorld(coords, configs);
  const LiftMapData d = BuildLiftMap(w.embeddings, w.trajectories, nullptr, {}, SilentReporter());
  EXPECT_EQ(d.dimension, 1);
  EXPECT_TRUE(d.triangles.empty());
  EXPECT_NE(d.summary.find("collinear"), std::string::npos);
  const LiftMap map(d);
  const auto q = map.Lift(Eigen::Vector2d(1.25, 1.25));
  ASSERT_TRUE(q.has_value());
  EXPECT_NEAR((*q)(3), 12.5, 1e-12);
  const auto loc = map.Locate(Eigen::Vector2d(1.25, 1.25));
  EXPECT_NEAR(loc->weights[0] + loc->weights[1], 1.0, 1e-15);
  EXPECT_GE(loc->weights[0], 0.0);
  EXPECT_GE(loc->weights[1], 0.0);
  EXPECT_TRUE(map.Lift(Eigen::Vector2d(3, 3)).has_value());
  EXPECT_FALSE(map.Lift(Eigen::Vector2d(1.25, 1.26)).has_value());
  EXPECT_FALSE(map.Lift(Eigen::Vector2d(3.5, 3.5)).has_value());
}

TEST(Lift, SinglePointLiftsOnlyItself) {
  Eigen::MatrixXd coords(3, 2);
  coords << 0.5, 0.5, 0.5, 0.5, 0.5, 0.5;
  Eigen::MatrixXd configs = Eigen::MatrixXd::Zero(3, kChannels);
  for (int i = 0; i < 3; ++i) configs.row(i).setConstant(i);
  const World w = MakeWorld(coords, configs);
  const LiftMap map = Build(w);
  EXPECT_EQ(map.data().dimension, 0);
  EXPECT_EQ(map.data().vertices(), 1);
  EXPECT_NEAR((*map.Lift(Eigen::Vector2d(0.5, 0.5)))(0), 1.0, 1e-15);
  EXPECT_FALSE(map.Lift(Eigen::Vector2d(0.5, 0.6)).has_value());
}

// Demonstration-like data: sessions sweeping the sheet, densely sampled.
World SweepWorld() {
  const int sessions = 12, samples = 80;
  Eigen::MatrixXd coords(sessions * samples, 2), configs(sessions * samples, kChannels);
  for (int s = 0; s < sessions; ++s) {
    for (int i = 0; i < samples; ++i) {
      const double x = -1.0 + 2.0 * i / (samples - 1);
      const double y = -0.6 + 1.2 * s / (sessions - 1) + 0.05 * std::sin(3.0 * x + s);
      coords.row(s * samples + i) << x, y;
      configs.row(s * samples + i) = Sheet(x, y).transpose();
    }
  }
  return MakeWorld(coords, configs);
}

TEST(Lift, ProjectThenLiftReturnsDemonstrationPoints) {
  const World w = SweepWorld();
  const LiftMap map = Build(w);
  const Eigen::MatrixXd configs = w.trajectories.Stacked();
  for (Eigen::Index i = 0; i < configs.rows(); ++i) {
    const Projection p = map.Project(configs.row(i).transpose());
    EXPECT_EQ(p.residual, 0.0);
    const auto q = map.Lift(p.point);
    ASSERT_TRUE(q.has_value());
    EXPECT_LT((*q - configs.row(i).transpose()).norm(), 1e-12);
  }
}

TEST(Lift, ProjectThenLiftReturnsConfigurationsBetweenDemonstrations) {
  const World w = SweepWorld();
  const LiftMap map = Build(w);
  const Eigen::MatrixXd configs = w.trajectories.Stacked();
  const Eigen::MatrixXd& coords = w.embeddings.methods.at("stisomap").coords;
  double worst = 0.0, worst_planning = 0.0;
  for (Eigen::Index i = 0; i + 1 < configs.rows(); ++i) {
    if ((i + 1) % 80 == 0) continue;  // session boundary
    const double x = 0.5 * (coords(i, 0) + coords(i + 1, 0));
    const double y = 0.5 * (coords(i, 1) + coords(i + 1, 1));
    const Eigen::VectorXd q = Sheet(x, y);
    const Projection p = map.Project(q);
    worst_planning = std::max(worst_planning, (p.point - Eigen::Vector2d(x, y)).norm());
    const auto lifted = map.Lift(p.point);
    ASSERT_TRUE(lifted.has_value());
    worst = std::max(worst, (*lifted - q).norm());
  }
  // Samples are 0.025 apart: the round trip is off by a small part of that.
  EXPECT_LT(worst_planning, 5e-3);
  EXPECT_LT(worst, 5e-3);
}

TEST(Lift, ProjectionResidualFlagsConfigurationsOffTheDemonstrations) {
  const World w = SweepWorld();
  const LiftMap map = Build(w);
  const Eigen::MatrixXd configs = w.trajectories.Stacked();
  const Eigen::VectorXd on = 0.5 * (configs.row(100) + configs.row(101)).transpose();
  Eigen::VectorXd off = on;
  off(6) += 0.3;  // leaves the demonstrated sheet
  const Projection near = map.Project(on);
  const Projection far = map.Project(off);
  EXPECT_LT(near.residual, 1e-3);
  EXPECT_GT(far.residual, 0.1);
  EXPECT_GT(far.nearest_distance, 0.29);
  EXPECT_THROW(map.Project(Eigen::VectorXd::Zero(3)), InputError);
}

TEST(Lift, ArtifactRoundTripRebuildsTheSameMap) {
  const World w = RandomWorld(200, false);
  const LiftMapData d = BuildLiftMap(w.embeddings, w.trajectories, nullptr, {}, SilentReporter());
  Artifact a = d.ToArtifact();
  const std::string path = ::testing::TempDir() + "/lift_roundtrip.h5";
  WriteArtifactFile(a, path);
  const Artifact read = ReadArtifactFile(path, {true, "liftmap"});
  std::remove(path.c_str());
  const LiftMap original(d);
  const LiftMap loaded = LiftMap::FromArtifact(read);
  EXPECT_EQ(loaded.data().triangles, d.triangles);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector2d p(u(rng), u(rng));
    const auto q1 = original.Lift(p), q2 = loaded.Lift(p);
    ASSERT_EQ(q1.has_value(), q2.has_value());
    if (q1) {
      EXPECT_EQ(*q1, *q2);
    }
  }
}

TEST(Lift, TamperedTrianglesAreRefusedOnLoad) {
  const World w = RandomWorld(50, false);
  LiftMapData d = BuildLiftMap(w.embeddings, w.trajectories, nullptr, {}, SilentReporter());
  std::swap(d.triangles[0], d.triangles[1]);
  EXPECT_THROW(LiftMap map(d), InputError);
}

TEST(Lift, MissingOrFlatEmbeddingIsAnInputError) {
  World w = RandomWorld(20, false);
  LiftOptions options;
  options.planning_embedding = "isomap";
  EXPECT_THROW(BuildLiftMap(w.embeddings, w.trajectories, nullptr, options, SilentReporter()), InputError);
  w.embeddings.methods["stisomap"].coords.conservativeResize(20, 1);
  EXPECT_THROW(BuildLiftMap(w.embeddings, w.trajectories, nullptr, {}, SilentReporter()), InputError);
}

TEST(Lift, OptionsCheckNamesTheParameter) {
  LiftOptions options;
  std::string error;
  EXPECT_TRUE(options.Check(&error));
  options.project_k = 0;
  EXPECT_FALSE(options.Check(&error));
  EXPECT_NE(error.find("lift.project_k"), std::string::npos);
  const auto& decls = LiftParams().Decls();
  ASSERT_FALSE(decls.empty());
  EXPECT_EQ(decls[0].name, "planning.embedding");
  EXPECT_EQ(decls[0].default_value, "stisomap");
}

}  // namespace
}  // namespace demoplan
