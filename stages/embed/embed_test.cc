#include "stages/embed/embed.h"

#include <cmath>
#include <algorithm>
#include <limits>
#include <random>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "common/error.h"
#include "testing/graphs.h"

namespace demoplan {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

using testing::FromEdges;
using testing::KnnGraph;
using testing::RandomPoints;

// Every pair joined by its Euclidean length: geodesics are Euclidean.
NeighbourGraph CompleteGraph(const Eigen::MatrixXd& x) {
  std::vector<std::tuple<int, int, double>> edges;
  for (int i = 0; i < x.rows(); ++i) {
    for (int j = i + 1; j < x.rows(); ++j) edges.push_back({i, j, (x.row(i) - x.row(j)).norm()});
  }
  return FromEdges(static_cast<int>(x.rows()), edges);
}


Eigen::MatrixXd FloydWarshall(const NeighbourGraph& g) {
  const int n = g.vertices();
  Eigen::MatrixXd d = Eigen::MatrixXd::Constant(n, n, std::numeric_limits<double>::infinity());
  for (int i = 0; i < n; ++i) {
    d(i, i) = 0;
    for (auto e = g.indptr[i]; e < g.indptr[i + 1]; ++e) {
      d(i, g.indices[e]) = std::min(d(i, g.indices[e]), g.weights[e]);
    }
  }
  for (int k = 0; k < n; ++k) {
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) d(i, j) = std::min(d(i, j), d(i, k) + d(k, j));
    }
  }
  return d;
}

// || A R - B || / || B || for the best rotation R (orthogonal Procrustes),
// both centred.
double ProcrustesResidual(Eigen::MatrixXd a, Eigen::MatrixXd b) {
  a.rowwise() -= a.colwise().mean();
  b.rowwise() -= b.colwise().mean();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(a.transpose() * b, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::MatrixXd r = svd.matrixU() * svd.matrixV().transpose();
  return (a * r - b).norm() / b.norm();
}

TEST(Embed, ShortestPathsEqualFloydWarshall) {
  const Eigen::MatrixXd x = RandomPoints(120, 3, 1);
  const NeighbourGraph g = KnnGraph(x, 4);
  const Eigen::MatrixXd expected = FloydWarshall(g);
  ShortestPaths paths(g);
  std::vector<double> row(g.vertices());
  for (int s = 0; s < g.vertices(); s += 7) {
    paths.From(s, row.data());
    for (int j = 0; j < g.vertices(); ++j) {
      if (std::isinf(expected(s, j))) {
        EXPECT_TRUE(std::isinf(row[j]));
      } else {
        EXPECT_NEAR(row[j], expected(s, j), 1e-12 * (1 + expected(s, j)));
      }
    }
  }
}

TEST(Embed, AllPairsGeodesicsAreSymmetricAndMatchBruteForce) {
  const Eigen::MatrixXd x = RandomPoints(200, 3, 2);
  const NeighbourGraph g = KnnGraph(x, 6);
  const Eigen::MatrixXd expected = FloydWarshall(g);
  const GeodesicMatrix d = AllPairsGeodesics(g, "isomap", SilentReporter());
  ASSERT_EQ(d.size(), 200);
  EXPECT_FALSE(d.single_precision());
  for (int i = 0; i < 200; ++i) {
    for (int j = 0; j < 200; ++j) {
      ASSERT_NEAR(d(i, j), expected(i, j), 1e-12 * (1 + expected(i, j)));
    }
  }
}

// Above kDoublePrecisionGeodesicLimit the rows reused by the all-pairs
// search are float32: every distance must still equal a plain float64
// Dijkstra to float32 accuracy, and the matrix must be exactly symmetric.
TEST(Embed, AllPairsGeodesicsInFloat32EqualPlainDijkstra) {
  const int n = kDoublePrecisionGeodesicLimit + 500;
  const Eigen::MatrixXd x = RandomPoints(n, 2, 5);
  const NeighbourGraph g = KnnGraph(x, 7);
  const GeodesicMatrix d = AllPairsGeodesics(g, "isomap", SilentReporter());
  ASSERT_TRUE(d.single_precision());
  ShortestPaths paths(g);
  std::vector<double> row(n);
  double worst = 0;
  for (int s = 0; s < n; s += 37) {
    paths.From(s, row.data());
    for (int j = 0; j < n; ++j) {
      if (j != s) worst = std::max(worst, std::abs(d(s, j) - row[j]) / row[j]);
    }
  }
  EXPECT_LT(worst, 2e-6);
  for (int i = 0; i < n; i += 13) {
    for (int j = 0; j < n; ++j) ASSERT_EQ(d(i, j), d(j, i)) << i << ", " << j;
  }
}

// The batches of sources are fixed, so one thread and all threads give the
// same bytes.
TEST(Embed, AllPairsGeodesicsDoNotDependOnTheThreadCount) {
  const Eigen::MatrixXd x = RandomPoints(900, 3, 8);
  const NeighbourGraph g = KnnGraph(x, 6);
  const GeodesicMatrix all = AllPairsGeodesics(g, "isomap", SilentReporter());
  GeodesicMatrix one;
  {
    tbb::global_control single(tbb::global_control::max_allowed_parallelism, 1);
    one = AllPairsGeodesics(g, "isomap", SilentReporter());
  }
  for (int i = 0; i < 900; ++i) {
    for (int j = 0; j < 900; ++j) ASSERT_EQ(one(i, j), all(i, j)) << i << ", " << j;
  }
}

// A family of graphs the exact all-pairs search must get right, each
// against Floyd-Warshall: k-NN graphs of many seeds, sizes and dimensions;
// two clusters that are separate components until one edge joins them; an
// integer grid (many shortest paths of exactly equal length); long chains
// with few shortcuts (the shape of an ST-Isomap graph); coincident points
// (zero-length edges).
std::vector<std::pair<std::string, NeighbourGraph>> GeodesicFamily() {
  std::vector<std::pair<std::string, NeighbourGraph>> family;
  for (unsigned seed = 1; seed <= 10; ++seed) {
    const int n = 97 + 31 * static_cast<int>(seed);
    const Eigen::MatrixXd x = RandomPoints(n, 2 + seed % 4, 100 + seed);
    NeighbourGraph g = KnnGraph(x, 4 + seed % 4);
    family.push_back({"knn seed " + std::to_string(seed), std::move(g)});
  }
  for (unsigned seed = 1; seed <= 4; ++seed) {
    Eigen::MatrixXd x = RandomPoints(240, 3, 200 + seed);
    x.bottomRows(120).array() += 50.0;  // a second, far cluster
    const NeighbourGraph apart = KnnGraph(x, 5);
    EXPECT_THROW(RequireConnected(apart, "x"), InputError);
    std::vector<std::tuple<int, int, double>> edges;
    for (int i = 0; i < apart.vertices(); ++i) {
      for (auto e = apart.indptr[i]; e < apart.indptr[i + 1]; ++e) {
        if (i < apart.indices[e]) edges.push_back({i, apart.indices[e], apart.weights[e]});
      }
    }
    const int a = static_cast<int>(seed * 7 % 120), b = 120 + static_cast<int>(seed * 11 % 120);
    edges.push_back({a, b, (x.row(a) - x.row(b)).norm()});
    family.push_back({"joined clusters seed " + std::to_string(seed), FromEdges(240, edges)});
  }
  {
    constexpr int kSide = 17;
    std::vector<std::tuple<int, int, double>> edges;
    for (int r = 0; r < kSide; ++r) {
      for (int c = 0; c < kSide; ++c) {
        if (c + 1 < kSide) edges.push_back({r * kSide + c, r * kSide + c + 1, 1.0});
        if (r + 1 < kSide) edges.push_back({r * kSide + c, (r + 1) * kSide + c, 1.0});
      }
    }
    family.push_back({"unit grid", FromEdges(kSide * kSide, edges)});
  }
  for (unsigned seed = 1; seed <= 3; ++seed) {
    std::mt19937 rng(300 + seed);
    std::uniform_real_distribution<double> length(0.5, 1.5);
    constexpr int kChains = 6, kLength = 60;
    std::vector<std::tuple<int, int, double>> edges;
    for (int c = 0; c < kChains; ++c) {
      for (int i = 0; i + 1 < kLength; ++i) edges.push_back({c * kLength + i, c * kLength + i + 1, length(rng)});
    }
    for (int k = 0; k < 12; ++k) {
      const int a = static_cast<int>(rng() % (kChains * kLength)), b = static_cast<int>(rng() % (kChains * kLength));
      if (a != b) edges.push_back({a, b, 3 * length(rng)});
    }
    for (int c = 0; c + 1 < kChains; ++c) edges.push_back({c * kLength, (c + 1) * kLength, 1.0});
    family.push_back({"chains seed " + std::to_string(seed), FromEdges(kChains * kLength, edges)});
  }
  {
    Eigen::MatrixXd x = RandomPoints(150, 2, 400);
    for (int i = 0; i < 150; i += 3) x.row(i + 1) = x.row(i);  // pairs of coincident points
    family.push_back({"coincident points", KnnGraph(x, 5)});
  }
  return family;
}

TEST(Embed, AllPairsGeodesicsEqualFloydWarshallOnAFamilyOfGraphs) {
  for (const auto& [name, g] : GeodesicFamily()) {
    ASSERT_NO_THROW(RequireConnected(g, name)) << name;
    const Eigen::MatrixXd expected = FloydWarshall(g);
    const GeodesicMatrix d = AllPairsGeodesics(g, name, SilentReporter());
    for (int i = 0; i < g.vertices(); ++i) {
      for (int j = 0; j < g.vertices(); ++j) {
        ASSERT_NEAR(d(i, j), expected(i, j), 1e-12 * (1 + expected(i, j)))
            << name << ": (" << i << ", " << j << ")";
      }
    }
  }
}

// Strokes that cross one another (points along random segments of a thin
// slab, with k-NN edges where they cross), each joined to the next of its
// group end to start, in three groups far apart that only one edge each
// joins: the shape of recorded demonstrations, large enough for many
// batches of the all-pairs search (float64 storage).
NeighbourGraph CrossingStrokesJoined(unsigned seed) {
  constexpr int kGroups = 3, kStrokes = 4, kSamples = 140;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::MatrixXd x(kGroups * kStrokes * kSamples, 3);
  for (int g = 0; g < kGroups; ++g) {
    for (int k = 0; k < kStrokes; ++k) {
      const Eigen::Vector3d a(u(rng), u(rng), 0.02 * u(rng)), b(u(rng), u(rng), 0.02 * u(rng));
      for (int i = 0; i < kSamples; ++i) {
        const Eigen::Vector3d noise(u(rng), u(rng), u(rng));
        const Eigen::Vector3d p = a + (b - a) * (i / (kSamples - 1.0)) + 0.01 * noise;
        x.row((g * kStrokes + k) * kSamples + i) = (p.array() + 40.0 * g).matrix().transpose();
      }
    }
  }
  const NeighbourGraph apart = KnnGraph(x, 5);
  std::vector<std::tuple<int, int, double>> edges;
  for (int i = 0; i < apart.vertices(); ++i) {
    for (auto e = apart.indptr[i]; e < apart.indptr[i + 1]; ++e) {
      if (i < apart.indices[e]) edges.push_back({i, apart.indices[e], apart.weights[e]});
    }
  }
  const int group = kStrokes * kSamples;
  for (int k = 0; k < kGroups * kStrokes; ++k) {
    if (k % kStrokes == kStrokes - 1) continue;
    const int a = (k + 1) * kSamples - 1, b = (k + 1) * kSamples;
    edges.push_back({a, b, (x.row(a) - x.row(b)).norm()});
  }
  for (int g = 0; g + 1 < kGroups; ++g) {
    const int a = g * group + static_cast<int>(rng() % group);
    const int b = (g + 1) * group + static_cast<int>(rng() % group);
    edges.push_back({a, b, (x.row(a) - x.row(b)).norm()});
  }
  return FromEdges(apart.vertices(), edges);
}

// The symmetric search (only the unfinished sources' columns, the early
// stop, finished vertices judged by their own rows) against plain Dijkstra
// from every vertex, and exactly symmetric.
TEST(Embed, AllPairsGeodesicsEqualPlainDijkstraOnCrossingStrokes) {
  for (unsigned seed : {31u, 32u}) {
    const NeighbourGraph g = CrossingStrokesJoined(seed);
    const int n = g.vertices();
    ASSERT_LE(n, kDoublePrecisionGeodesicLimit);
    ASSERT_GT(n, 20 * 64);
    const GeodesicMatrix d = AllPairsGeodesics(g, "stisomap", SilentReporter());
    ASSERT_FALSE(d.single_precision());
    ShortestPaths paths(g);
    std::vector<double> row(n);
    for (int s = 0; s < n; ++s) {
      paths.From(s, row.data());
      for (int j = 0; j < n; ++j) {
        ASSERT_NEAR(d(s, j), row[j], 1e-12 * (1 + row[j])) << "seed " << seed << ": (" << s << ", " << j << ")";
        ASSERT_EQ(d(s, j), d(j, s));
      }
    }
  }
}

// A matrix whose positions are a permutation of the vertices reads and
// embeds as the same matrix stored in vertex order.
TEST(Embed, ReorderedGeodesicMatrixReadsAndEmbedsByVertex) {
  const int n = 800;
  Eigen::MatrixXd x = RandomPoints(n, 3, 41);
  x.col(0) *= 3;
  x.col(1) *= 2;
  std::vector<int> order(n);
  for (int p = 0; p < n; ++p) order[p] = p;
  std::shuffle(order.begin(), order.end(), std::mt19937(42));
  GeodesicMatrix plain(n, false), reordered(order, false);
  std::vector<double> row(n);
  for (int p = 0; p < n; ++p) {
    for (int q = 0; q < n; ++q) row[q] = (x.row(order[p]) - x.row(order[q])).norm();
    reordered.SetRow(p, row.data());
    for (int j = 0; j < n; ++j) row[j] = (x.row(p) - x.row(j)).norm();
    plain.SetRow(p, row.data());
  }
  for (int i = 0; i < n; i += 7) {
    for (int j = 0; j < n; ++j) ASSERT_EQ(reordered(i, j), plain(i, j));
  }
  const MdsResult a = ClassicalMds(plain, 3, SilentReporter());
  const MdsResult b = ClassicalMds(reordered, 3, SilentReporter());
  ASSERT_EQ(b.solver.rfind("block Krylov", 0), 0u);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(a.eigenvalues[k], b.eigenvalues[k], 1e-9 * a.eigenvalues[0]);
  EXPECT_LT((a.coords - b.coords).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_THROW(GeodesicMatrix(std::vector<int>{0, 2, 2}, false), std::logic_error);
}

// A matrix stored whole, in vertex order, with m's distances and precision.
GeodesicMatrix WholeCopy(const GeodesicMatrix& m) {
  const int n = m.size();
  GeodesicMatrix whole(n, m.single_precision());
  std::vector<double> row(n);
  for (int i = 0; i < n; ++i) {
    m.VertexRow(i, row.data());
    whole.SetRow(i, row.data());
  }
  return whole;
}

// The all-pairs matrix keeps only its upper triangle; classical MDS over it
// (a pass over each half, rows then transpose) equals MDS over the whole
// matrix, for block widths 8 to 32 and a size that leaves rows outside the
// groups of four.
TEST(Embed, UpperOnlyGeodesicMatrixEmbedsAsTheWholeMatrix) {
  const int n = 1001;
  const NeighbourGraph g = KnnGraph(RandomPoints(n, 3, 17), 8);
  const GeodesicMatrix upper = AllPairsGeodesics(g, "isomap", SilentReporter());
  ASSERT_TRUE(upper.upper_only());
  EXPECT_EQ(upper.Bytes(), sizeof(double) * n * (n + 1) / 2);
  ShortestPaths paths(g);
  std::vector<double> row(n);
  for (int i = 0; i < n; i += 50) {
    paths.From(i, row.data());
    for (int j = 0; j < n; ++j) ASSERT_NEAR(upper(i, j), row[j], 1e-12 * (1 + row[j]));
  }
  const GeodesicMatrix whole = WholeCopy(upper);
  for (int dims : {2, 10, 20}) {
    const MdsResult a = ClassicalMds(whole, dims, SilentReporter());
    const MdsResult b = ClassicalMds(upper, dims, SilentReporter());
    ASSERT_EQ(b.solver.rfind("block Krylov", 0), 0u);
    for (int k = 0; k < dims; ++k) EXPECT_NEAR(a.eigenvalues[k], b.eigenvalues[k], 1e-9 * a.eigenvalues[0]) << dims;
    const int shown = std::min(dims, 3);
    EXPECT_LT((a.coords.leftCols(shown) - b.coords.leftCols(shown)).cwiseAbs().maxCoeff(), 1e-6) << dims;
  }
  GeodesicMatrix copy = GeodesicMatrix::Symmetric(upper.order(), false);
  EXPECT_THROW(copy.SetRow(0, row.data()), std::logic_error);
  EXPECT_THROW(copy.SetRowFrom(5, 4, row.data()), std::logic_error);
  EXPECT_THROW(GeodesicMatrix::Symmetric(std::vector<int>{0, 2, 2}, false), std::logic_error);
}

// The same in float32 storage, over several column tiles, with a block of
// 40 (the transposed product's four-row groups): and the same bytes on one
// thread as on every thread.
TEST(Embed, UpperOnlyFloatMatrixEmbedsTheSameOnAnyThreadCount) {
  const int n = 4500;
  const NeighbourGraph g = KnnGraph(RandomPoints(n, 3, 23), 8);
  const GeodesicMatrix upper = AllPairsGeodesics(g, "isomap", SilentReporter());
  ASSERT_TRUE(upper.single_precision());
  const GeodesicMatrix whole = WholeCopy(upper);
  const int dims = 30;
  const MdsResult a = ClassicalMds(whole, dims, SilentReporter());
  const MdsResult b = ClassicalMds(upper, dims, SilentReporter());
  for (int k = 0; k < dims; ++k) EXPECT_NEAR(a.eigenvalues[k], b.eigenvalues[k], 1e-9 * a.eigenvalues[0]);
  EXPECT_LT((a.coords.leftCols(3) - b.coords.leftCols(3)).cwiseAbs().maxCoeff(), 1e-6);
  MdsResult one;
  {
    tbb::global_control single(tbb::global_control::max_allowed_parallelism, 1);
    one = ClassicalMds(upper, dims, SilentReporter());
  }
  EXPECT_EQ(one.eigenvalues, b.eigenvalues);
  EXPECT_EQ(one.coords, b.coords);
}

// Rows from a subset of sources, in the order given, are the Floyd-Warshall
// rows of those sources, whatever the thread count.
TEST(Embed, GeodesicRowsFromEqualFloydWarshallRows) {
  for (unsigned seed : {11u, 12u, 13u}) {
    const Eigen::MatrixXd x = RandomPoints(260, 3, seed);
    const NeighbourGraph g = KnnGraph(x, 5 + seed % 3);
    const Eigen::MatrixXd expected = FloydWarshall(g);
    std::mt19937 rng(seed);
    std::vector<int> sources;
    for (int k = 0; k < 90; ++k) sources.push_back(static_cast<int>(rng() % 260));  // repeats too
    int batches = 0;
    const GeodesicMatrix rows = GeodesicRowsFrom(g, sources, "isomap", SilentReporter(),
                                                 [&](const GeodesicMatrix&, int, int) { ++batches; });
    ASSERT_EQ(rows.rows(), 90);
    ASSERT_EQ(rows.size(), 260);
    EXPECT_GT(batches, 0);
    for (int k = 0; k < 90; ++k) {
      for (int j = 0; j < 260; ++j) {
        ASSERT_NEAR(rows(k, j), expected(sources[k], j), 1e-12 * (1 + expected(sources[k], j)))
            << "seed " << seed << ", row " << k << ", column " << j;
      }
    }
    GeodesicMatrix one;
    {
      tbb::global_control single(tbb::global_control::max_allowed_parallelism, 1);
      one = GeodesicRowsFrom(g, sources, "isomap", SilentReporter());
    }
    for (int k = 0; k < 90; ++k) {
      for (int j = 0; j < 260; ++j) ASSERT_EQ(one(k, j), rows(k, j));
    }
  }
}

// Random landmarks are distinct, seeded, and carry plain Dijkstra rows; in
// landmark mode the embedding keeps their distances to a seeded sample of
// points, which must be the same geodesics.
TEST(Embed, RandomLandmarksAndTheirKeptPartnersAreGeodesicRows) {
  const Eigen::MatrixXd x = RandomPoints(700, 3, 21);
  const NeighbourGraph g = KnnGraph(x, 6);
  const Landmarks a = RandomLandmarks(g, 50, 3, SilentReporter());
  const Landmarks b = RandomLandmarks(g, 50, 3, SilentReporter());
  const Landmarks c = RandomLandmarks(g, 50, 4, SilentReporter());
  EXPECT_EQ(a.vertices, b.vertices);
  EXPECT_NE(a.vertices, c.vertices);
  EXPECT_EQ(std::set<int>(a.vertices.begin(), a.vertices.end()).size(), 50u);
  ShortestPaths paths(g);
  std::vector<double> row(700);
  for (int k = 0; k < 50; ++k) {
    paths.From(a.vertices[k], row.data());
    for (int j = 0; j < 700; ++j) {
      ASSERT_NEAR(a.Distance(k, j), row[j], 1e-6 * (1 + row[j]));
    }
  }
  EmbedOptions o;
  o.dims = 3;
  o.landmarks = 40;
  o.landmark_partners = 120;
  o.seed = 5;
  const MethodEmbedding e = EmbedGraph(g, o, SilentReporter());
  ASSERT_EQ(e.landmarks.size(), 40u);
  EXPECT_EQ(e.kept_sources, e.landmarks);
  ASSERT_EQ(e.kept_partners.size(), 120u);
  ASSERT_EQ(e.kept_distances.rows(), 40);
  ASSERT_EQ(e.kept_distances.cols(), 120);
  EXPECT_TRUE(std::is_sorted(e.kept_partners.begin(), e.kept_partners.end()));
  EXPECT_EQ(std::set<std::int64_t>(e.kept_partners.begin(), e.kept_partners.end()).size(), 120u);
  for (int k = 0; k < 40; ++k) {
    paths.From(static_cast<int>(e.kept_sources[k]), row.data());
    for (int p = 0; p < 120; ++p) {
      ASSERT_NEAR(e.kept_distances(k, p), row[e.kept_partners[p]], 1e-6 * (1 + row[e.kept_partners[p]]));
    }
  }
  // Farthest-point landmarks are no random sample of sources: none kept.
  o.landmark_rule = "farthest";
  EXPECT_TRUE(EmbedGraph(g, o, SilentReporter()).kept_sources.empty());
  o.landmark_rule = "random";
  o.landmark_partners = 0;
  const MethodEmbedding none = EmbedGraph(g, o, SilentReporter());
  EXPECT_TRUE(none.kept_sources.empty());
  EXPECT_TRUE(none.kept_partners.empty());
  EXPECT_EQ(none.kept_distances.size(), 0);
}

// Exact mode keeps the Dijkstra rows of a seeded sample of sources, against
// every point, for the residual stage.
TEST(Embed, ExactModeKeepsTheRowsOfASeededSampleOfSources) {
  const NeighbourGraph g = KnnGraph(RandomPoints(700, 3, 12), 8);
  EmbedOptions o;
  o.dims = 3;
  o.landmarks = 0;
  o.residual_sources = 50;
  o.seed = 5;
  const MethodEmbedding e = EmbedGraph(g, o, SilentReporter());
  EXPECT_EQ(e.info.at("mode"), "exact");
  ASSERT_EQ(e.kept_sources.size(), 50u);
  EXPECT_EQ(std::set<std::int64_t>(e.kept_sources.begin(), e.kept_sources.end()).size(), 50u);
  ASSERT_EQ(e.kept_partners.size(), 700u);
  for (int j = 0; j < 700; ++j) ASSERT_EQ(e.kept_partners[j], j);
  ASSERT_EQ(e.kept_distances.rows(), 50);
  ASSERT_EQ(e.kept_distances.cols(), 700);
  ShortestPaths paths(g);
  std::vector<double> row(700);
  for (int k = 0; k < 50; ++k) {
    paths.From(static_cast<int>(e.kept_sources[k]), row.data());
    for (int j = 0; j < 700; ++j) ASSERT_NEAR(e.kept_distances(k, j), row[j], 1e-6 * (1 + row[j]));
  }
  EXPECT_EQ(EmbedGraph(g, o, SilentReporter()).kept_sources, e.kept_sources);
  o.seed = 6;
  EXPECT_NE(EmbedGraph(g, o, SilentReporter()).kept_sources, e.kept_sources);
  o.residual_sources = 5000;
  EXPECT_EQ(EmbedGraph(g, o, SilentReporter()).kept_sources.size(), 700u);
  o.residual_sources = 0;
  EXPECT_TRUE(EmbedGraph(g, o, SilentReporter()).kept_sources.empty());
}

// The exact solver's start block is landmark MDS of the kept rows: it
// changes the passes taken, not the embedding (up to the solver's
// tolerance), against the solver's own pseudo-random start.
TEST(Embed, ExactModeStartsFromTheKeptRowsWithTheSameResult) {
  Eigen::MatrixXd x = RandomPoints(1500, 3, 21);
  x.col(0) *= 3;
  x.col(1) *= 2;  // distinct variances: separated eigenvalues
  const NeighbourGraph g = KnnGraph(x, 8);
  EmbedOptions o;
  o.dims = 4;
  o.landmarks = 0;
  const MethodEmbedding started = EmbedGraph(g, o, SilentReporter());
  o.residual_sources = 2 * MdsBlockWidth(o.dims) - 1;  // too few rows for a start
  const MethodEmbedding own = EmbedGraph(g, o, SilentReporter());
  EXPECT_EQ(started.info.at("mds_start"), "landmark MDS of 400 kept rows, 4 of 16 vectors");
  EXPECT_EQ(own.info.at("mds_start"), "a fixed pseudo-random block");
  const auto passes = [](const MethodEmbedding& e) {
    const std::string solver = e.info.at("solver");
    return std::stoi(solver.substr(solver.find(", ") + 2));
  };
  EXPECT_LT(passes(started), passes(own)) << started.info.at("solver") << " / " << own.info.at("solver");
  // More kept rows than the start reads: it takes the first 400.
  o.residual_sources = 1000;
  const MethodEmbedding many = EmbedGraph(g, o, SilentReporter());
  EXPECT_EQ(many.kept_sources.size(), 1000u);
  EXPECT_EQ(many.info.at("mds_start"), "landmark MDS of 400 kept rows, 4 of 16 vectors");
  const double top = own.eigenvalues[0];
  for (int i = 0; i < o.dims; ++i) {
    EXPECT_NEAR(started.eigenvalues[i], own.eigenvalues[i], 1e-9 * top) << "eigenvalue " << i;
  }
  for (int i = 0; i < 3; ++i) {
    const double scale = own.coords.col(i).cwiseAbs().maxCoeff();
    EXPECT_LT((started.coords.col(i) - own.coords.col(i)).cwiseAbs().maxCoeff(), 1e-6 * scale) << "axis " << i;
  }
}

TEST(Embed, DisconnectedGraphIsAnInputErrorNamingTheVertex) {
  // Two triangles, not joined.
  const NeighbourGraph g = FromEdges(6, {{0, 1, 1}, {1, 2, 1}, {0, 2, 1}, {3, 4, 1}, {4, 5, 1}, {3, 5, 1}});
  EXPECT_THAT([&] { EmbedGraph(g, EmbedOptions{}, SilentReporter(), "isomap"); },
              ThrowsMessage<InputError>(AllOf(HasSubstr("disconnected"), HasSubstr("vertex 3"),
                                              HasSubstr("neighbours.connect"))));
  EXPECT_THROW(AllPairsGeodesics(g, "isomap", SilentReporter()), InputError);
  EmbedOptions landmark;
  landmark.dims = 2;
  landmark.landmarks = 3;
  EXPECT_THROW(EmbedGraph(g, landmark, SilentReporter(), "stisomap"), InputError);
}

TEST(Embed, ClassicalMdsRecoversAPlanarConfiguration) {
  for (int n : {80, 900}) {  // dense and block Krylov paths
    Eigen::MatrixXd x = RandomPoints(n, 2, 3);
    x.col(0) *= 3;  // distinct variances: distinct eigenvalues
    const NeighbourGraph g = n <= 100 ? CompleteGraph(x) : KnnGraph(x, 8);
    GeodesicMatrix d(n, false);
    std::vector<double> row(n);
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) row[j] = (x.row(i) - x.row(j)).norm();
      d.SetRow(i, row.data());
    }
    const MdsResult mds = ClassicalMds(d, 3, SilentReporter());
    EXPECT_EQ(mds.solver.rfind(n <= kDenseMdsLimit ? "dense" : "block Krylov", 0), 0u) << mds.solver;
    EXPECT_LT(ProcrustesResidual(mds.coords.leftCols(2), x), 1e-9) << "n = " << n;
    // The third eigenvalue of a planar configuration is zero.
    EXPECT_NEAR(mds.eigenvalues[2], 0, 1e-8 * mds.eigenvalues[0]);
    EXPECT_GT(mds.eigenvalues[0], mds.eigenvalues[1]);
    // Column sums of squares are the eigenvalues.
    EXPECT_NEAR(mds.coords.col(0).squaredNorm(), mds.eigenvalues[0], 1e-9 * mds.eigenvalues[0]);
  }
}

TEST(Embed, BlockKrylovAndDenseMdsAgree) {
  const int n = 700;
  const Eigen::MatrixXd x = RandomPoints(n, 3, 4);
  const NeighbourGraph g = KnnGraph(x, 7);
  const GeodesicMatrix d = AllPairsGeodesics(g, "isomap", SilentReporter());
  const MdsResult lanczos = ClassicalMds(d, 4, SilentReporter());
  ASSERT_EQ(lanczos.solver.rfind("block Krylov", 0), 0u);
  EXPECT_GT(lanczos.residual, 0);
  EXPECT_LE(lanczos.residual, kMdsTolerance);
  // Reference: the full eigendecomposition of the explicitly centred matrix.
  Eigen::MatrixXd b(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) b(i, j) = d(i, j) * d(i, j);
  }
  const Eigen::MatrixXd jm = Eigen::MatrixXd::Identity(n, n) - Eigen::MatrixXd::Constant(n, n, 1.0 / n);
  b = -0.5 * jm * b * jm;
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(b);
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(lanczos.eigenvalues[i], eig.eigenvalues()[n - 1 - i], 1e-8 * eig.eigenvalues()[n - 1]);
    const Eigen::VectorXd v = eig.eigenvectors().col(n - 1 - i);
    const double cosine = std::abs(lanczos.coords.col(i).normalized().dot(v));
    EXPECT_NEAR(cosine, 1.0, 1e-8) << "axis " << i;
  }
}

TEST(Embed, SignConventionMakesTheLargestEntryPositive) {
  Eigen::MatrixXd m(3, 2);
  m << 1, -0.5, -3, 0.2, 2, 0.5;  // column 1: tie between -0.5 and 0.5, first wins
  FixSigns(&m);
  EXPECT_EQ(m(1, 0), 3);
  EXPECT_EQ(m(0, 1), 0.5);
  // Flipping the input gives the same output.
  Eigen::MatrixXd flipped = -m;
  FixSigns(&flipped);
  EXPECT_EQ(flipped, m);
}

TEST(Embed, EmbeddingIsDeterministic) {
  const Eigen::MatrixXd x = RandomPoints(700, 3, 5);
  const NeighbourGraph g = KnnGraph(x, 7);
  EmbedOptions o;
  o.dims = 3;
  const MethodEmbedding a = EmbedGraph(g, o, SilentReporter());
  const MethodEmbedding b = EmbedGraph(g, o, SilentReporter());
  EXPECT_EQ(a.coords, b.coords);
  EXPECT_EQ(a.eigenvalues, b.eigenvalues);
  EXPECT_EQ(a.info["mode"], "exact");
}

TEST(Embed, FarthestPointLandmarksOnAPathTakeTheEndsThenTheMiddle) {
  std::vector<std::tuple<int, int, double>> edges;
  for (int i = 0; i + 1 < 11; ++i) edges.push_back({i, i + 1, 1.0});
  const NeighbourGraph g = FromEdges(11, edges);
  const Landmarks l = FarthestPointLandmarks(g, 3, SilentReporter());
  EXPECT_EQ(l.vertices, (std::vector<int>{10, 0, 5}));
  EXPECT_FLOAT_EQ(l.Distance(0, 0), 10);
  EXPECT_FLOAT_EQ(l.Distance(2, 7), 2);
}

TEST(Embed, LandmarkMdsIsExactForEuclideanDistances) {
  Eigen::MatrixXd x = RandomPoints(300, 2, 6);
  x.col(1) *= 0.5;
  const NeighbourGraph g = CompleteGraph(x);
  EmbedOptions o;
  o.dims = 2;
  o.landmarks = 12;
  const MethodEmbedding e = EmbedGraph(g, o, SilentReporter());
  EXPECT_EQ(e.info["mode"], "landmark");
  EXPECT_EQ(e.landmarks.size(), 12u);
  // Exact up to the float32 storage of the landmark rows.
  EXPECT_LT(ProcrustesResidual(e.coords, x), 1e-6);
  EXPECT_NEAR(e.coords.col(0).mean(), 0, 1e-9);
  EXPECT_GT(e.eigenvalues[0], e.eigenvalues[1]);
}

TEST(Embed, LandmarkModeIsChosenAboveTheExactLimit) {
  const Eigen::MatrixXd x = RandomPoints(400, 3, 7);
  const NeighbourGraph g = KnnGraph(x, 6);
  EmbedOptions o;
  o.dims = 2;
  o.exact_limit = 300;
  o.auto_landmarks = 40;
  const MethodEmbedding e = EmbedGraph(g, o, SilentReporter());
  EXPECT_EQ(e.info["mode"], "landmark");
  EXPECT_EQ(e.info["landmarks"], 40);
  o.exact_limit = 400;
  EXPECT_EQ(EmbedGraph(g, o, SilentReporter()).info["mode"], "exact");
}

TEST(Embed, SvdKeepsTheProjectionForNewPoints) {
  Eigen::MatrixXd x = RandomPoints(500, 4, 8);
  x.col(0) *= 5;
  x.col(2) *= 2;
  x.rowwise() += Eigen::RowVector4d(1, 2, 3, 4);
  const MethodEmbedding e = EmbedSvd(x, 6);
  ASSERT_EQ(e.coords.cols(), 6);
  ASSERT_EQ(e.components.rows(), 6);
  EXPECT_LT((e.mean - x.colwise().mean().transpose()).norm(), 1e-12);
  // coords = (x - mean) components'
  const Eigen::MatrixXd projected = (x.rowwise() - e.mean.transpose()) * e.components.transpose();
  EXPECT_LT((projected - e.coords).norm(), 1e-9 * e.coords.norm());
  // Eigenvalues are the coordinate variances, descending; axes beyond 4 are zero.
  for (int d = 0; d < 4; ++d) {
    EXPECT_NEAR(e.eigenvalues[d], e.coords.col(d).squaredNorm() / 499, 1e-9 * e.eigenvalues[0]);
    if (d > 0) {
      EXPECT_GE(e.eigenvalues[d - 1], e.eigenvalues[d]);
    }
  }
  EXPECT_EQ(e.eigenvalues[4], 0);
  EXPECT_EQ(e.coords.col(5).norm(), 0);
  // Four axes reconstruct the data exactly.
  const Eigen::MatrixXd back = (e.coords * e.components).rowwise() + e.mean.transpose();
  EXPECT_LT((back - x).norm(), 1e-9 * x.norm());
}

Trajectories TwoSessions(const Eigen::MatrixXd& x) {
  Trajectories t;
  t.dataset_name = "test";
  for (int c = 0; c < x.cols(); ++c) {
    t.channel_names.push_back("c" + std::to_string(c));
    t.channel_units.push_back("m");
  }
  const int half = static_cast<int>(x.rows()) / 2;
  for (int s = 0; s < 2; ++s) {
    Session session;
    session.id = "s" + std::to_string(s);
    const int rows = s == 0 ? half : static_cast<int>(x.rows()) - half;
    session.q = x.middleRows(s * half, rows);
    session.time_s = Eigen::VectorXd::LinSpaced(rows, 0, rows - 1);
    t.sessions.push_back(session);
  }
  return t;
}

TEST(Embed, RunEmbedWritesEveryMethodAndReadsBack) {
  const Eigen::MatrixXd x = RandomPoints(150, 3, 9);
  Graphs graphs;
  graphs.methods["isomap"] = KnnGraph(x, 6);
  graphs.methods["stisomap"] = KnnGraph(x, 8);
  EmbedOptions o;
  o.dims = 3;
  const Embeddings e = RunEmbed(TwoSessions(x), graphs, o, SilentReporter());
  EXPECT_EQ(e.methods.size(), 3u);
  EXPECT_NE(e.summary.find("isomap (exact, 150 points)"), std::string::npos) << e.summary;
  // One artifact per method (the embed.<method> stages), read back together.
  std::vector<Artifact> artifacts;
  for (const char* method : {"svd", "isomap", "stisomap"}) {
    const Embeddings one = RunEmbedMethod(method, TwoSessions(x),
                                          graphs.methods.count(method) ? &graphs.methods.at(method) : nullptr,
                                          o, SilentReporter());
    ASSERT_EQ(one.methods.size(), 1u);
    EXPECT_EQ(one.Method(method).coords, e.Method(method).coords) << method;
    artifacts.push_back(one.ToArtifact());
  }
  EXPECT_THROW(e.ToArtifact(), std::logic_error) << "an artifact holds one method";
  const Embeddings back = Embeddings::FromArtifacts({&artifacts[0], &artifacts[1], &artifacts[2]});
  EXPECT_EQ(back.Method("isomap").coords, e.Method("isomap").coords);
  EXPECT_EQ(back.Method("svd").components, e.Method("svd").components);
  EXPECT_EQ(back.dmax, 3);
  EXPECT_THROW(Embeddings::FromArtifacts({&artifacts[1], &artifacts[1]}), InputError);

  graphs.methods["isomap"].point_index[4] = 150;
  EXPECT_THROW(RunEmbed(TwoSessions(x), graphs, o, SilentReporter()), InputError);
}

TEST(Embed, OptionsNameTheBadParameter) {
  EmbedOptions o;
  std::string error;
  EXPECT_TRUE(o.Check(&error));
  o.landmarks = 5;
  o.dims = 10;
  EXPECT_FALSE(o.Check(&error));
  EXPECT_NE(error.find("embed.landmarks = 5"), std::string::npos) << error;
  o = EmbedOptions{};
  o.dims = 0;
  EXPECT_FALSE(o.Check(&error));
  EXPECT_NE(error.find("embed.dims"), std::string::npos);
  const auto values = EmbedParams().ToJson(EmbedOptions{});
  EXPECT_EQ(values["embed.landmarks"], "auto");
  EXPECT_EQ(EmbedParams().Parse({{"embed.landmarks", "auto"}}).landmarks, kAutoLandmarks);
  EXPECT_EQ(EmbedParams().Parse({{"embed.landmarks", 50}}).landmarks, 50);
}

}  // namespace
}  // namespace demoplan
