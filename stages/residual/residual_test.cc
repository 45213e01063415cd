#include "stages/residual/residual.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <set>
#include <tuple>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/error.h"
#include "testing/graphs.h"

namespace demoplan {
namespace {

using testing::KnnGraph;
using testing::RandomPoints;

// 1 - rho^2 over the pairs i < j of `members`, straight from the formula.
double DirectResidual(const GeodesicMatrix& reference, const Eigen::MatrixXd& y, int d,
                      const std::vector<int>& members) {
  std::vector<double> a, b;
  for (std::size_t p = 0; p < members.size(); ++p) {
    for (std::size_t q = p + 1; q < members.size(); ++q) {
      const int i = members[p], j = members[q];
      a.push_back(reference(i, j));
      b.push_back((y.row(i).head(d) - y.row(j).head(d)).norm());
    }
  }
  const double n = static_cast<double>(a.size());
  double ma = 0, mb = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    ma += a[k] / n;
    mb += b[k] / n;
  }
  double sab = 0, saa = 0, sbb = 0;
  for (std::size_t k = 0; k < a.size(); ++k) {
    sab += (a[k] - ma) * (b[k] - mb);
    saa += (a[k] - ma) * (a[k] - ma);
    sbb += (b[k] - mb) * (b[k] - mb);
  }
  const double rho = sab / std::sqrt(saa * sbb);
  return 1 - rho * rho;
}

std::vector<int> Range(int n) {
  std::vector<int> v(n);
  for (int i = 0; i < n; ++i) v[i] = i;
  return v;
}

struct World {
  Eigen::MatrixXd x;
  NeighbourGraph graph;
  MethodEmbedding embedding;
  GeodesicMatrix geodesics;
};

World MakeWorld(int n, unsigned seed) {
  World w;
  w.x = RandomPoints(n, 3, seed);
  w.x.col(2) *= 0.2;
  w.graph = KnnGraph(w.x, 8);
  EmbedOptions o;
  o.dims = 4;
  o.landmarks = 0;
  w.embedding = EmbedGraph(w.graph, o, SilentReporter());
  w.geodesics = AllPairsGeodesics(w.graph, "isomap", SilentReporter());
  return w;
}

TEST(Residual, AllPairsEqualThePearsonFormula) {
  const World w = MakeWorld(300, 1);
  const ResidualCurve c =
      GraphResidualVariance(w.graph, w.embedding, ResidualOptions{}, SilentReporter());
  ASSERT_EQ(c.r.size(), 4u);
  EXPECT_FALSE(c.sampled);
  EXPECT_EQ(c.pairs, 300 * 299 / 2);
  for (int d = 1; d <= 4; ++d) {
    EXPECT_NEAR(c.r[d - 1], DirectResidual(w.geodesics, w.embedding.coords, d, Range(300)), 1e-12);
    EXPECT_EQ(c.standard_error[d - 1], 0);
  }
  EXPECT_GT(c.r[0], c.r[1]);
  // The same from the matrix of geodesics.
  const ResidualCurve m =
      ResidualVariance(MatrixDistances(w.geodesics), w.embedding.coords, {}, SilentReporter());
  for (int d = 0; d < 4; ++d) EXPECT_NEAR(m.r[d], c.r[d], 1e-13);
}

TEST(Residual, SampledPairsAreSeededAndWithinTheirStandardError) {
  const World w = MakeWorld(900, 2);
  const ResidualCurve exact =
      GraphResidualVariance(w.graph, w.embedding, ResidualOptions{}, SilentReporter());
  ResidualOptions o;
  o.pair_limit = 1000;
  o.sources = 100;
  o.seed = 7;
  const ResidualCurve a = GraphResidualVariance(w.graph, w.embedding, o, SilentReporter());
  const ResidualCurve b = GraphResidualVariance(w.graph, w.embedding, o, SilentReporter());
  EXPECT_TRUE(a.sampled);
  EXPECT_EQ(a.pairs, 100 * 899);
  EXPECT_EQ(a.r, b.r);  // same seed, same estimate
  o.seed = 8;
  const ResidualCurve c = GraphResidualVariance(w.graph, w.embedding, o, SilentReporter());
  EXPECT_NE(a.r, c.r);
  for (int d = 0; d < 4; ++d) {
    EXPECT_GT(a.standard_error[d], 0);
    EXPECT_LT(std::abs(a.r[d] - exact.r[d]), 5 * a.standard_error[d] + 1e-4) << "d = " << d + 1;
  }
}

// 1 - rho^2 over a list of pairs, straight from the formula.
double PairsResidual(const GeodesicMatrix& reference, const Eigen::MatrixXd& y, int d,
                     const std::vector<std::pair<int, int>>& pairs) {
  const double n = static_cast<double>(pairs.size());
  double ma = 0, mb = 0;
  for (const auto& [i, j] : pairs) {
    ma += reference(i, j) / n;
    mb += (y.row(i).head(d) - y.row(j).head(d)).norm() / n;
  }
  double sab = 0, saa = 0, sbb = 0;
  for (const auto& [i, j] : pairs) {
    const double a = reference(i, j) - ma, b = (y.row(i).head(d) - y.row(j).head(d)).norm() - mb;
    sab += a * b;
    saa += a * a;
    sbb += b * b;
  }
  return 1 - sab * sab / (saa * sbb);
}

// Sampled with every partner: the curve is the formula over exactly the
// pairs (source, other point) of the sources it reports, for every set.
TEST(Residual, SampledCurvesAreTheFormulaOverTheReportedSources) {
  for (unsigned seed : {3u, 4u}) {
    const World w = MakeWorld(700, seed);
    std::vector<int> odd, low;
    for (int i = 0; i < 700; ++i) {
      if (i % 2) odd.push_back(i);
      if (w.x(i, 0) < 0.3) low.push_back(i);
    }
    const std::vector<std::vector<int>> sets{Range(700), odd, low};
    ResidualOptions o;
    o.pair_limit = 1000;
    o.sources = 80;
    o.partners = 0;
    o.seed = static_cast<int>(seed);
    std::vector<std::vector<int>> sources;
    const auto curves = ResidualVarianceCurves(GraphGeodesics(w.graph), w.embedding.coords, sets, o,
                                               SilentReporter(), &sources);
    ASSERT_EQ(curves.size(), 3u);
    ASSERT_EQ(sources.size(), 3u);
    EXPECT_EQ(sources[0].size(), 80u);
    for (std::size_t s = 0; s < sets.size(); ++s) {
      ASSERT_TRUE(curves[s].sampled);
      ASSERT_GE(sources[s].size(), 40u);
      const std::set<int> members(sets[s].begin(), sets[s].end());
      std::vector<std::pair<int, int>> pairs;
      for (int i : sources[s]) {
        ASSERT_TRUE(members.count(i)) << "source " << i << " is not in set " << s;
        for (int j : sets[s]) {
          if (j != i) pairs.push_back({i, j});
        }
      }
      EXPECT_EQ(curves[s].pairs, static_cast<std::int64_t>(pairs.size()));
      for (int d = 1; d <= 4; ++d) {
        EXPECT_NEAR(curves[s].r[d - 1], PairsResidual(w.geodesics, w.embedding.coords, d, pairs), 1e-10)
            << "seed " << seed << ", set " << s << ", d = " << d;
      }
    }
    // Every set takes its first members in one order of all points, so the
    // odd sources of the whole set and the odd set's sources are prefixes of
    // the same sequence: one holds the other (the rows are shared).
    std::set<int> a, b(sources[1].begin(), sources[1].end());
    for (int i : sources[0]) {
      if (i % 2) a.insert(i);
    }
    EXPECT_TRUE(std::includes(a.begin(), a.end(), b.begin(), b.end()) ||
                std::includes(b.begin(), b.end(), a.begin(), a.end()));
    EXPECT_FALSE(a.empty());
  }
}

// Fixed pairs (landmarks x kept points) give the formula over exactly those
// pairs, and need no row of the reference.
TEST(Residual, FixedPairsAreTheFormulaOverThosePairs) {
  const World w = MakeWorld(800, 9);
  std::mt19937 rng(9);
  std::vector<int> all = Range(800);
  std::shuffle(all.begin(), all.end(), rng);
  FixedPairs fixed;
  fixed.sources.assign(all.begin(), all.begin() + 60);
  fixed.partners.assign(all.begin() + 30, all.begin() + 330);  // 30 sources are partners too
  std::sort(fixed.partners.begin(), fixed.partners.end());
  fixed.distances.resize(60, 300);
  for (int k = 0; k < 60; ++k) {
    for (int p = 0; p < 300; ++p) fixed.distances(k, p) = static_cast<float>(w.geodesics(fixed.sources[k], fixed.partners[p]));
  }
  // A reference whose rows must not be read.
  struct NoRows : ReferenceDistances {
    int size() const override { return 800; }
    void Row(int, double*) const override { ADD_FAILURE() << "a row was computed"; }
  } no_rows;
  ResidualOptions o;
  o.pair_limit = 1000;
  std::vector<std::vector<int>> sources;
  const auto curves = ResidualVarianceCurves(no_rows, w.embedding.coords, {Range(800)}, o,
                                             SilentReporter(), &sources, &fixed);
  ASSERT_EQ(curves.size(), 1u);
  EXPECT_TRUE(curves[0].sampled);
  EXPECT_EQ(std::set<int>(sources[0].begin(), sources[0].end()),
            std::set<int>(fixed.sources.begin(), fixed.sources.end()));
  std::vector<std::pair<int, int>> pairs;
  for (int i : fixed.sources) {
    for (int j : fixed.partners) {
      if (j != i) pairs.push_back({i, j});
    }
  }
  EXPECT_EQ(curves[0].pairs, static_cast<std::int64_t>(pairs.size()));
  for (int d = 1; d <= 4; ++d) {
    // The kept distances are float32.
    EXPECT_NEAR(curves[0].r[d - 1], PairsResidual(w.geodesics, w.embedding.coords, d, pairs), 1e-6);
    EXPECT_GT(curves[0].standard_error[d - 1], 0);
  }
}

// Fixed partners beyond residual.partners are drawn down to that many
// (seeded), as sampled partners are.
TEST(Residual, FixedPartnersAreDrawnDownToResidualPartners) {
  const World w = MakeWorld(800, 9);
  FixedPairs fixed;
  fixed.sources = Range(60);
  fixed.partners = Range(800);
  fixed.distances.resize(60, 800);
  for (int k = 0; k < 60; ++k) {
    for (int p = 0; p < 800; ++p) fixed.distances(k, p) = static_cast<float>(w.geodesics(k, p));
  }
  ResidualOptions o;
  o.pair_limit = 1000;
  o.partners = 0;
  const auto all = ResidualVarianceCurves(MatrixDistances(w.geodesics), w.embedding.coords, {Range(800)}, o,
                                          SilentReporter(), nullptr, &fixed);
  EXPECT_EQ(all[0].pairs, 60 * 799);
  o.partners = 200;
  const auto drawn = ResidualVarianceCurves(MatrixDistances(w.geodesics), w.embedding.coords, {Range(800)},
                                            o, SilentReporter(), nullptr, &fixed);
  // 200 partners each, less the sources that are among them.
  EXPECT_GT(drawn[0].pairs, 60 * 199);
  EXPECT_LT(drawn[0].pairs, 60 * 200);
  EXPECT_EQ(ResidualVarianceCurves(MatrixDistances(w.geodesics), w.embedding.coords, {Range(800)}, o,
                                   SilentReporter(), nullptr, &fixed)[0].r,
            drawn[0].r);
  o.seed = 2;
  EXPECT_NE(ResidualVarianceCurves(MatrixDistances(w.geodesics), w.embedding.coords, {Range(800)}, o,
                                   SilentReporter(), nullptr, &fixed)[0].r,
            drawn[0].r);
  for (int d = 1; d <= 4; ++d) {
    EXPECT_NEAR(drawn[0].r[d - 1], all[0].r[d - 1], 4 * all[0].standard_error[d - 1] + 1e-3);
  }
}

// Reference distances that are the embedding's own give R = 0, never a
// rounding below it.
TEST(Residual, AnExactFitIsZeroNotBelow) {
  Eigen::MatrixXd y = RandomPoints(3000, 2, 31);
  y.col(1) *= 1e-3;
  GeodesicMatrix reference(3000, false);
  std::vector<double> row(3000);
  for (int i = 0; i < 3000; ++i) {
    for (int j = 0; j < 3000; ++j) row[j] = (y.row(i) - y.row(j)).norm();
    reference.SetRow(i, row.data());
  }
  ResidualOptions o;
  o.pair_limit = 100'000;
  for (unsigned seed = 1; seed <= 5; ++seed) {
    o.seed = static_cast<int>(seed);
    const ResidualCurve c = ResidualVariance(MatrixDistances(reference), y, o, SilentReporter());
    EXPECT_GE(c.r[1], 0.0);
    EXPECT_LT(c.r[1], 1e-12);
  }
}

TEST(Residual, SvdResidualIsTheReprojectionResidual) {
  Eigen::MatrixXd x = RandomPoints(250, 5, 3);
  x.col(0) *= 4;
  x.col(1) *= 2;
  const MethodEmbedding e = EmbedSvd(x, 5);
  const ResidualCurve c = SvdResidualVariance(x, e, ResidualOptions{}, SilentReporter());
  // The paper's recipe, literally: reproject, then compare Euclidean
  // distances in the original space.
  GeodesicMatrix original(250, false);
  std::vector<double> row(250);
  for (int i = 0; i < 250; ++i) {
    for (int j = 0; j < 250; ++j) row[j] = (x.row(i) - x.row(j)).norm();
    original.SetRow(i, row.data());
  }
  for (int d = 1; d <= 5; ++d) {
    const Eigen::MatrixXd reprojected =
        (e.coords.leftCols(d) * e.components.topRows(d)).rowwise() + e.mean.transpose();
    EXPECT_NEAR(c.r[d - 1], DirectResidual(original, reprojected, 5, Range(250)), 1e-10);
  }
  EXPECT_NEAR(c.r[4], 0, 1e-12);  // five axes reproduce five channels
}

TEST(Residual, ElbowIsWhereTheCurveFlattens) {
  EXPECT_EQ(ElbowDimension({0.5, 0.1, 0.08, 0.07}, 0.05), 2);
  EXPECT_EQ(ElbowDimension({0.5, 0.3, 0.1, 0.0}, 0.05), 4);
  EXPECT_EQ(ElbowDimension({0.01, 0.005, 0.0}, 0.05), 1);
  EXPECT_EQ(ElbowDimension({0.4}, 0.05), 1);
}

TEST(Residual, DisconnectedGraphIsAnInputError) {
  World w = MakeWorld(200, 4);
  // Cut vertex 0 loose.
  NeighbourGraph cut = w.graph;
  std::vector<std::int32_t> indices;
  std::vector<double> weights;
  std::vector<std::int64_t> indptr{0};
  for (int i = 0; i < cut.vertices(); ++i) {
    for (auto e = cut.indptr[i]; e < cut.indptr[i + 1]; ++e) {
      if (i == 0 || cut.indices[e] == 0) continue;
      indices.push_back(cut.indices[e]);
      weights.push_back(cut.weights[e]);
    }
    indptr.push_back(static_cast<std::int64_t>(indices.size()));
  }
  cut.indices = indices;
  cut.weights = weights;
  cut.indptr = indptr;
  EXPECT_THROW(GraphResidualVariance(cut, w.embedding, ResidualOptions{}, SilentReporter()),
               InputError);
}

Trajectories Sessions(const Eigen::MatrixXd& x, const std::vector<std::string>& skills) {
  Trajectories t;
  t.dataset_name = "test";
  for (int c = 0; c < x.cols(); ++c) {
    t.channel_names.push_back("c" + std::to_string(c));
    t.channel_units.push_back("rad");
  }
  const int per = static_cast<int>(x.rows() / skills.size());
  for (std::size_t s = 0; s < skills.size(); ++s) {
    Session session;
    session.id = "s" + std::to_string(s);
    session.skill = skills[s];
    const int rows = s + 1 == skills.size() ? static_cast<int>(x.rows()) - per * static_cast<int>(s) : per;
    session.q = x.middleRows(per * s, rows);
    session.time_s = Eigen::VectorXd::LinSpaced(rows, 0, rows - 1);
    t.sessions.push_back(session);
  }
  return t;
}

TEST(Residual, StageReportsEveryMethodPerGroupAndReadsBack) {
  const World w = MakeWorld(240, 5);
  const Trajectories t = Sessions(w.x, {"expert", "novice", "expert", ""});
  Graphs graphs;
  graphs.methods["isomap"] = w.graph;
  EmbedOptions eo;
  eo.dims = 4;
  const Embeddings e = RunEmbed(t, graphs, eo, SilentReporter());
  const Residuals r = RunResidual(t, graphs, e, ResidualOptions{}, SilentReporter());
  EXPECT_EQ(r.groups, (std::vector<std::string>{"expert", "novice"}));
  ASSERT_EQ(r.methods.size(), 2u);
  // The expert group: sessions 0 and 2, rows 0-59 and 120-179.
  std::vector<int> expert;
  for (int i = 0; i < 60; ++i) expert.push_back(i);
  for (int i = 120; i < 180; ++i) expert.push_back(i);
  const ResidualCurve& g = r.methods.at("isomap").by_group.at("expert");
  EXPECT_EQ(g.points, 120);
  for (int d = 1; d <= 4; ++d) {
    EXPECT_NEAR(g.r[d - 1], DirectResidual(w.geodesics, e.Method("isomap").coords, d, expert), 1e-12);
  }
  EXPECT_EQ(r.methods.at("isomap").overall.points, 240);
  EXPECT_NE(r.summary.find("residual variance at d = 2"), std::string::npos) << r.summary;

  const Artifact a = r.ToArtifact();
  EXPECT_EQ(a.meta()["residual_variance"]["isomap"].size(), 4u);
  EXPECT_EQ(a.meta()["residual_variance_by_group"]["novice"]["svd"].size(), 4u);
  const Residuals back = Residuals::FromArtifact(a);
  EXPECT_EQ(back.groups, r.groups);
  EXPECT_EQ(back.methods.at("svd").by_group.at("novice").r, r.methods.at("svd").by_group.at("novice").r);
  EXPECT_EQ(back.methods.at("isomap").overall.elbow, r.methods.at("isomap").overall.elbow);
}

// An exact embedding keeps the rows of its random sources; the residual
// stage's sampled curves are then the formula over those sources against
// every other point, and its samples say where they came from.
TEST(Residual, ExactEmbeddingsSampledPairsAreTheKeptRows) {
  const World w = MakeWorld(800, 4);
  const Trajectories t = Sessions(w.x, {"expert", "novice"});
  Graphs graphs;
  graphs.methods["isomap"] = w.graph;
  EmbedOptions eo;
  eo.dims = 4;
  eo.landmarks = 0;
  eo.residual_sources = 60;
  const Embeddings e = RunEmbed(t, graphs, eo, SilentReporter());
  const MethodEmbedding& iso = e.Method("isomap");
  ASSERT_EQ(iso.kept_sources.size(), 60u);
  ResidualOptions o;
  o.pair_limit = 5000;
  const Residuals r = RunResidual(t, graphs, e, o, SilentReporter());
  const ResidualCurve& overall = r.methods.at("isomap").overall;
  ASSERT_TRUE(overall.sampled);
  std::vector<std::pair<int, int>> pairs;
  for (std::int64_t i : iso.kept_sources) {
    for (int j = 0; j < 800; ++j) {
      if (j != i) pairs.push_back({static_cast<int>(i), j});
    }
  }
  EXPECT_EQ(overall.pairs, static_cast<std::int64_t>(pairs.size()));
  for (int d = 1; d <= 4; ++d) {
    // The kept distances are float32.
    EXPECT_NEAR(overall.r[d - 1], PairsResidual(w.geodesics, iso.coords, d, pairs), 1e-6);
  }
  const nlohmann::json& sample = r.info.at("samples").at("isomap").at("overall");
  EXPECT_EQ(sample.at("sources"), 60);
  EXPECT_THAT(sample.at("from").get<std::string>(), ::testing::HasSubstr("geodesic rows of 60 random points"));
}

TEST(Residual, OptionsNameTheBadParameter) {
  ResidualOptions o;
  std::string error;
  EXPECT_TRUE(o.Check(&error));
  o.sources = 3;
  EXPECT_FALSE(o.Check(&error));
  EXPECT_NE(error.find("residual.sources = 3"), std::string::npos) << error;
}

}  // namespace
}  // namespace demoplan
