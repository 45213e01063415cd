#include "stages/neighbours/neighbours.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/error.h"
#include "testing/graphs.h"
#include "testing/st_brute_force.h"

namespace demoplan {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::Property;
using ::testing::Throws;
using testing::RandomPoints;

const char* const kJointNames[] = {"j1", "j2", "j3", "j4", "j5", "j6", "j7"};

// Edge (a < b) -> length, from the CSR, checking symmetry on the way.
std::map<std::pair<int, int>, double> EdgeMap(const NeighbourGraph& g) {
  std::map<std::pair<int, int>, double> half, other;
  for (int i = 0; i < g.vertices(); ++i) {
    for (auto e = g.indptr[i]; e < g.indptr[i + 1]; ++e) {
      const int j = g.indices[e];
      (i < j ? half : other)[{std::min(i, j), std::max(i, j)}] = g.weights[e];
    }
  }
  EXPECT_EQ(half, other) << "the CSR is not symmetric";
  return half;
}

// Smooth 7-D demonstrations of one task with per-session variation: the
// situation ST-Isomap is made for.
Trajectories Demonstrations(int sessions, int samples, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0, 0.003);
  std::uniform_real_distribution<double> vary(-0.15, 0.15);
  Trajectories t;
  for (int c = 0; c < 7; ++c) {
    t.channel_names.push_back(kJointNames[c]);
    t.channel_units.push_back("rad");
  }
  for (int s = 0; s < sessions; ++s) {
    Session session;
    session.id = "s" + std::to_string(s);
    const int n = samples + s * 7;  // sessions of different lengths
    session.time_s.resize(n);
    session.q.resize(n, 7);
    const double offset = vary(rng), speed = 1 + vary(rng);
    for (int i = 0; i < n; ++i) {
      const double u = static_cast<double>(i) / (n - 1);
      session.time_s(i) = i / 30.0;
      for (int c = 0; c < 7; ++c) {
        session.q(i, c) = std::sin(3.0 * u * speed + 0.7 * c) * (1 + 0.1 * c) + offset * c / 7.0 +
                          0.3 * std::cos(7.0 * u + c) + noise(rng);
      }
    }
    t.sessions.push_back(std::move(session));
  }
  return t;
}

using BruteForceSt = testing::StBruteForceGraph;

// ST-Isomap from its definition with the full N x N windowed distance matrix.
BruteForceSt StByBruteForce(const Eigen::MatrixXd& x, const std::vector<int>& offsets,
                            const NeighboursOptions& o) {
  const int n = static_cast<int>(x.rows());
  const testing::SessionPositions where(offsets);
  const std::vector<int>& session = where.session;
  const std::vector<int>& pos = where.pos;
  Eigen::MatrixXd d(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const int m = std::min({o.st_window, pos[i] + 1, pos[j] + 1});
      double sum = 0;
      for (int l = 0; l < m; ++l) sum += (x.row(i - l) - x.row(j - l)).norm();
      d(i, j) = sum / m;
    }
  }
  BruteForceSt out;
  auto add = [&out](int a, int b, double len) { out.Add(a, b, len); };
  for (int i = 0; i + 1 < n; ++i) {
    if (session[i] == session[i + 1]) add(i, i + 1, d(i, i + 1) / o.st_c_atn);
  }
  for (int i = 0; i < n; ++i) {
    std::vector<bool> masked(n, false);
    auto mask = [&](int j) {
      for (int r = 0; r < n; ++r) {
        if (session[r] == session[j] && std::abs(pos[r] - pos[j]) <= o.st_trivial_window) masked[r] = true;
      }
    };
    mask(i);
    for (int pick = 0; pick < o.st_K - 1; ++pick) {
      int best = -1;
      for (int j = 0; j < n; ++j) {
        if (!masked[j] && (best < 0 || d(i, j) < d(i, best))) best = j;
      }
      if (best < 0) break;
      out.correspondences.push_back({i, best});
      add(i, best, d(i, best) / o.st_c_ctn);
      mask(best);
    }
    if (o.st_spatial_edges) {
      std::vector<std::pair<double, int>> all;
      for (int j = 0; j < n; ++j) {
        if (j != i) all.push_back({d(i, j), j});
      }
      std::sort(all.begin(), all.end());
      for (int t = 0; t < o.k && t < static_cast<int>(all.size()); ++t) add(i, all[t].second, all[t].first);
    }
  }
  return out;
}

void ExpectSameEdges(const std::map<std::pair<int, int>, double>& got,
                     const std::map<std::pair<int, int>, double>& want) {
  ASSERT_EQ(got.size(), want.size());
  for (const auto& [key, len] : want) {
    auto it = got.find(key);
    ASSERT_NE(it, got.end()) << "missing edge " << key.first << "-" << key.second;
    EXPECT_NEAR(it->second, len, 1e-12 * std::max(1.0, len));
  }
}

class RecordingReporter : public Reporter {
 public:
  void Warn(std::string_view message) override { warnings.emplace_back(message); }
  std::vector<std::string> warnings;
};

TEST(Neighbours, SpatialGraphEqualsBruteForceKnn) {
  const Eigen::MatrixXd x = RandomPoints(400, 7, 1);
  NeighboursOptions o;
  o.k = 6;
  const NeighbourGraph g = BuildSpatialGraph(x, o, SilentReporter());
  std::map<std::pair<int, int>, double> want;
  for (int i = 0; i < x.rows(); ++i) {
    std::vector<std::pair<double, int>> all;
    for (int j = 0; j < x.rows(); ++j) {
      if (j != i) all.push_back({(x.row(i) - x.row(j)).norm(), j});
    }
    std::sort(all.begin(), all.end());
    for (int t = 0; t < o.k; ++t) want[{std::min(i, all[t].second), std::max(i, all[t].second)}] = all[t].first;
  }
  ExpectSameEdges(EdgeMap(g), want);
  EXPECT_EQ(g.vertices(), 400);
  EXPECT_TRUE(g.correspondences.empty());
}

TEST(Neighbours, EpsilonGraphEqualsBruteForceBall) {
  const Eigen::MatrixXd x = RandomPoints(300, 3, 2);
  NeighboursOptions o;
  o.epsilon = 0.35;
  const NeighbourGraph g = BuildSpatialGraph(x, o, SilentReporter());
  std::map<std::pair<int, int>, double> want;
  for (int i = 0; i < x.rows(); ++i) {
    for (int j = i + 1; j < x.rows(); ++j) {
      const double d = (x.row(i) - x.row(j)).norm();
      if (d * d <= o.epsilon * o.epsilon) want[{i, j}] = d;
    }
  }
  // The ball graph may be disconnected; the repair adds edges on top.
  auto got = EdgeMap(g);
  for (const auto& added : g.connectivity["added"]) {
    got.erase({std::min(added[0].get<int>(), added[1].get<int>()),
               std::max(added[0].get<int>(), added[1].get<int>())});
  }
  ExpectSameEdges(got, want);
}

TEST(Neighbours, StandardisationGivesEveryChannelUnitDeviation) {
  Trajectories t = Demonstrations(2, 50, 3);
  t.sessions[0].q.col(2) *= 1000.0;
  NeighboursOptions o;
  o.standardise = true;
  const Eigen::MatrixXd x = NeighbourSpace(t, o);
  for (int c = 0; c < x.cols(); ++c) {
    EXPECT_NEAR(x.col(c).mean(), 0.0, 1e-12);
    EXPECT_NEAR(std::sqrt(x.col(c).squaredNorm() / (x.rows() - 1)), 1.0, 1e-12);
  }
}

TEST(Neighbours, WindowedDistanceIsTheMeanOverAlignedPrecedingSamples) {
  Eigen::MatrixXd x(6, 1);
  x << 0, 1, 3, 10, 12, 15;  // sessions {0,1,2} and {3,4,5}
  const std::vector<int> offsets{0, 3, 6};
  // m = min(w, 3, 3) = 3: (|3-15| + |1-12| + |0-10|) / 3
  EXPECT_DOUBLE_EQ(WindowedDistance(x, offsets, 2, 5, 5), (12.0 + 11.0 + 10.0) / 3);
  // the window never crosses a session start: m = min(5, 2, 3) = 2
  EXPECT_DOUBLE_EQ(WindowedDistance(x, offsets, 1, 5, 5), (14.0 + 12.0) / 2);
  EXPECT_DOUBLE_EQ(WindowedDistance(x, offsets, 2, 5, 1), 12.0);
  EXPECT_DOUBLE_EQ(WindowedDistance(x, offsets, 3, 2, 4), 7.0);
}

class StAgainstBruteForce : public ::testing::TestWithParam<std::tuple<bool, bool>> {};

TEST_P(StAgainstBruteForce, CorrespondencesAndEdgesEqualTheDefinition) {
  const auto [spatial, exact] = GetParam();
  const Trajectories t = Demonstrations(4, 70, 4);
  NeighboursOptions o;
  o.st_K = 4;
  o.st_window = 5;
  o.st_trivial_window = 8;
  o.st_c_ctn = 10;
  o.st_c_atn = 2;
  o.st_spatial_edges = spatial;
  o.st_exact = exact;
  o.k = 5;
  const Eigen::MatrixXd x = NeighbourSpace(t, o);
  const auto offsets = t.SessionOffsets();
  const NeighbourGraph g = BuildStGraph(x, offsets, o, SilentReporter());
  const BruteForceSt want = StByBruteForce(x, offsets, o);
  EXPECT_EQ(g.connectivity["components"], 1);
  EXPECT_EQ(g.correspondences, want.correspondences);
  ExpectSameEdges(EdgeMap(g), want.edges);
  if (exact) {
    EXPECT_EQ(g.connectivity["st_certified"].get<double>(), 1.0);
  }
}

INSTANTIATE_TEST_SUITE_P(Neighbours, StAgainstBruteForce,
                         ::testing::Combine(::testing::Bool(), ::testing::Bool()));

TEST(Neighbours, ApproximateStSearchKeepsItsCertifiedChoicesExact) {
  // A budget far too small for the masking: the choices it could prove are
  // still the definition's, the others are counted.
  const Trajectories t = Demonstrations(5, 60, 5);
  NeighboursOptions o;
  o.st_K = 5;
  o.st_trivial_window = 12;
  o.st_candidates = 3;
  o.st_exact = false;
  const Eigen::MatrixXd x = NeighbourSpace(t, o);
  const auto offsets = t.SessionOffsets();
  const NeighbourGraph g = BuildStGraph(x, offsets, o, SilentReporter());
  EXPECT_GT(g.connectivity["st_uncertified"].get<int>(), 0);
  EXPECT_LT(g.connectivity["st_certified"].get<double>(), 1.0);
  o.st_exact = true;
  const NeighbourGraph exact = BuildStGraph(x, offsets, o, SilentReporter());
  EXPECT_EQ(exact.correspondences, StByBruteForce(x, offsets, o).correspondences);
  EXPECT_EQ(exact.connectivity["st_uncertified"], 0);
}

TEST(Neighbours, NoTwoCorrespondencesOfOnePointLieWithinTheTrivialWindow) {
  const Trajectories t = Demonstrations(3, 120, 6);
  NeighboursOptions o;
  o.st_K = 5;
  o.st_trivial_window = 10;
  const Eigen::MatrixXd x = NeighbourSpace(t, o);
  const NeighbourGraph g = BuildStGraph(x, t.SessionOffsets(), o, SilentReporter());
  const auto session = t.SessionOfSample();
  std::map<std::int64_t, std::vector<std::int64_t>> picks;
  for (const auto& [i, j] : g.correspondences) picks[i].push_back(j);
  ASSERT_EQ(picks.size(), static_cast<std::size_t>(x.rows()));
  for (const auto& [i, js] : picks) {
    EXPECT_EQ(js.size(), 4u);
    for (std::size_t a = 0; a < js.size(); ++a) {
      EXPECT_FALSE(session[js[a]] == session[i] && std::abs(js[a] - i) <= o.st_trivial_window)
          << "point " << i << " corresponds with its own trivial neighbour " << js[a];
      for (std::size_t b = a + 1; b < js.size(); ++b) {
        EXPECT_FALSE(session[js[a]] == session[js[b]] && std::abs(js[a] - js[b]) <= o.st_trivial_window)
            << "point " << i << ": " << js[a] << " and " << js[b] << " are within tvwin";
      }
    }
  }
}

TEST(Neighbours, TemporalNeighboursAreLinkedWithScaledWindowedDistance) {
  const Trajectories t = Demonstrations(2, 40, 7);
  NeighboursOptions o;
  o.st_c_atn = 4;
  const Eigen::MatrixXd x = NeighbourSpace(t, o);
  const auto offsets = t.SessionOffsets();
  const auto edges = EdgeMap(BuildStGraph(x, offsets, o, SilentReporter()));
  for (int i = 0; i + 1 < offsets[1]; ++i) {
    ASSERT_TRUE(edges.count({i, i + 1}));
    EXPECT_NEAR(edges.at({i, i + 1}), WindowedDistance(x, offsets, i, i + 1, o.st_window) / 4, 1e-15);
  }
}

// Two far-apart clouds: every k-NN graph with small k is disconnected.
Eigen::MatrixXd TwoClusters() {
  Eigen::MatrixXd x = RandomPoints(130, 3, 8);
  x.bottomRows(30).array() += 50.0;
  return x;
}

TEST(Neighbours, DisconnectedGraphIsJoinedAndTheSizesAreNamed) {
  NeighboursOptions o;
  o.k = 4;
  RecordingReporter reporter;
  const NeighbourGraph g = BuildSpatialGraph(TwoClusters(), o, reporter);
  EXPECT_EQ(FindComponents(g).count(), 1);
  EXPECT_EQ(g.connectivity["components"], 2);
  EXPECT_EQ(g.connectivity["sizes"], nlohmann::json({100, 30}));
  EXPECT_EQ(g.connectivity["edges_added"], 1);
  ASSERT_EQ(reporter.warnings.size(), 1u);
  EXPECT_NE(reporter.warnings[0].find("sizes 100, 30"), std::string::npos) << reporter.warnings[0];
  // The added edge is the closest pair between the clusters.
  const Eigen::MatrixXd x = TwoClusters();
  double best = 1e300;
  for (int i = 0; i < 100; ++i) {
    for (int j = 100; j < 130; ++j) best = std::min(best, (x.row(i) - x.row(j)).norm());
  }
  EXPECT_NEAR(g.connectivity["added"][0][2].get<double>(), best, 1e-12);
}

TEST(Neighbours, LargestPolicyKeepsTheLargestComponentAndRecordsTheDropped) {
  NeighboursOptions o;
  o.k = 4;
  o.connect = "largest";
  const NeighbourGraph g = BuildSpatialGraph(TwoClusters(), o, SilentReporter());
  ASSERT_EQ(g.vertices(), 100);
  for (int v = 0; v < 100; ++v) EXPECT_EQ(g.point_index[v], v);
  EXPECT_EQ(g.connectivity["dropped_points"], 30);
  EXPECT_EQ(FindComponents(g).count(), 1);
}

TEST(Neighbours, ErrorPolicyNamesTheComponentSizes) {
  NeighboursOptions o;
  o.k = 4;
  o.connect = "error";
  EXPECT_THAT([&] { BuildSpatialGraph(TwoClusters(), o, SilentReporter()); },
              Throws<InputError>(AllOf(Property(&InputError::where, "neighbours.connect"),
                                       Property(&InputError::problem,
                                                HasSubstr("2 components (sizes 100, 30)")))));
}

TEST(Neighbours, StGraphOfUnrelatedSessionsFollowsThePolicy) {
  // Correspondences always link sessions, so split one session's own
  // points: with K = 1 there are no correspondences and sessions stay apart.
  const Trajectories t = Demonstrations(3, 40, 9);
  NeighboursOptions o;
  o.st_K = 1;
  o.connect = "largest";
  const Eigen::MatrixXd x = NeighbourSpace(t, o);
  const auto offsets = t.SessionOffsets();
  const NeighbourGraph g = BuildStGraph(x, offsets, o, SilentReporter());
  EXPECT_EQ(g.connectivity["components"], 3);
  EXPECT_EQ(g.vertices(), offsets[3] - offsets[2]);  // the longest session
  EXPECT_EQ(g.point_index.front(), offsets[2]);
  o.connect = "connect";
  const NeighbourGraph joined = BuildStGraph(x, offsets, o, SilentReporter());
  EXPECT_EQ(FindComponents(joined).count(), 1);
  EXPECT_EQ(joined.connectivity["edges_added"], 2);
  for (const auto& e : joined.connectivity["added"]) {
    EXPECT_NEAR(e[2].get<double>(), WindowedDistance(x, offsets, e[0], e[1], o.st_window), 1e-12)
        << "a joining edge of the ST graph is not a windowed distance";
  }
}

TEST(Neighbours, BuildGraphsWritesBothMethodsAndASummary) {
  const Trajectories t = Demonstrations(3, 60, 10);
  const Graphs graphs = BuildGraphs(t, NeighboursOptions{}, SilentReporter());
  ASSERT_EQ(graphs.methods.size(), 2u);
  EXPECT_EQ(graphs.methods.at("isomap").vertices(), t.TotalSamples());
  EXPECT_EQ(graphs.methods.at("stisomap").correspondences.size(),
            static_cast<std::size_t>(t.TotalSamples() * 3));
  EXPECT_NE(graphs.summary.find("stisomap"), std::string::npos);
  // One artifact per graph (the neighbours.<method> stages), read back together.
  const Artifact isomap = BuildGraph("isomap", t, NeighboursOptions{}, SilentReporter()).ToArtifact();
  const Artifact st = BuildGraph("stisomap", t, NeighboursOptions{}, SilentReporter()).ToArtifact();
  const Graphs back = Graphs::FromArtifacts({&isomap, &st});
  EXPECT_EQ(back.methods.at("stisomap").correspondences, graphs.methods.at("stisomap").correspondences);
  EXPECT_EQ(back.methods.at("isomap").indices, graphs.methods.at("isomap").indices);
  EXPECT_THROW(graphs.ToArtifact(), std::logic_error) << "an artifact holds one graph";
}

TEST(Neighbours, OptionsCheckNamesTheParameter) {
  NeighboursOptions o;
  std::string error;
  EXPECT_TRUE(o.Check(&error));
  o.connect = "bridge";
  EXPECT_FALSE(o.Check(&error));
  EXPECT_NE(error.find("neighbours.connect"), std::string::npos);
  o = NeighboursOptions{};
  o.st_c_ctn = 0;
  EXPECT_FALSE(o.Check(&error));
  EXPECT_NE(error.find("neighbours.st_c_ctn"), std::string::npos);
}

}  // namespace
}  // namespace demoplan
