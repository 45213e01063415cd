// The default ST-Isomap graph against the brute-force O(N^2) reading of its
// definition (docs/design.md §3.2; Jenkins & Mataric 2004), on data shaped like
// recordings: the WAM scenario through ingest and denoise, sessions that
// return to the same configurations and hold still there, a session logged
// twice, and pen strokes written over one another.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "common/format.h"
#include "datasets/simulator.h"
#include "stages/denoise/denoise.h"
#include "stages/ingest/ingest.h"
#include "stages/neighbours/neighbours.h"
#include "testing/recorded.h"
#include "testing/st_brute_force.h"

namespace demoplan {
namespace {

namespace fs = std::filesystem;

using Definition = testing::StBruteForceGraph;

// The definition with nothing left out: every windowed distance of a point
// (O(N) memory per point, O(N^2) time), sorted with ties to the lower row,
// the nearest unmasked taken K-1 times.
Definition StByDefinition(const Eigen::MatrixXd& x, const std::vector<int>& offsets,
                          const NeighboursOptions& o) {
  const int n = static_cast<int>(x.rows());
  const testing::SessionPositions where(offsets);
  const std::vector<int>& session = where.session;
  const std::vector<int>& pos = where.pos;
  auto windowed = [&](int i, int j) {
    const int m = std::min({o.st_window, pos[i] + 1, pos[j] + 1});
    double sum = 0;
    for (int l = 0; l < m; ++l) sum += (x.row(i - l) - x.row(j - l)).norm();
    return sum / m;
  };
  Definition out;
  auto add = [&out](int a, int b, double length) { out.Add(a, b, length); };
  for (int i = 0; i + 1 < n; ++i) {
    if (session[i] == session[i + 1]) add(i, i + 1, windowed(i, i + 1) / o.st_c_atn);
  }
  std::vector<std::pair<double, int>> row;
  for (int i = 0; i < n; ++i) {
    row.clear();
    for (int j = 0; j < n; ++j) {
      if (j != i) row.push_back({windowed(i, j), j});
    }
    std::sort(row.begin(), row.end());
    auto trivial = [&](int a, int b) {
      return session[a] == session[b] && std::abs(pos[a] - pos[b]) <= o.st_trivial_window;
    };
    std::vector<int> picks;
    for (const auto& [d, j] : row) {
      if (static_cast<int>(picks.size()) == o.st_K - 1) break;
      if (trivial(i, j)) continue;
      if (std::any_of(picks.begin(), picks.end(), [&](int p) { return trivial(p, j); })) continue;
      picks.push_back(j);
      out.correspondences.push_back({i, j});
      add(i, j, d / o.st_c_ctn);
    }
    if (o.st_spatial_edges) {
      for (int t = 0; t < o.k && t < static_cast<int>(row.size()); ++t) add(i, row[t].second, row[t].first);
    }
  }
  return out;
}

std::map<std::pair<int, int>, double> EdgeMap(const NeighbourGraph& g) {
  std::map<std::pair<int, int>, double> edges;
  for (int i = 0; i < g.vertices(); ++i) {
    for (auto e = g.indptr[i]; e < g.indptr[i + 1]; ++e) {
      if (i < g.indices[e]) edges[{i, g.indices[e]}] = g.weights[e];
    }
  }
  return edges;
}

// The graph's correspondences and edges are the definition's; edges joining
// components are left out of the comparison (the definition has none).
void ExpectDefinition(const Trajectories& t, const NeighboursOptions& o, const std::string& what) {
  const Eigen::MatrixXd x = NeighbourSpace(t, o);
  const auto offsets = t.SessionOffsets();
  const NeighbourGraph g = BuildStGraph(x, offsets, o, SilentReporter());
  const Definition want = StByDefinition(x, offsets, o);
  EXPECT_EQ(g.connectivity["st_mode"], "exact") << what;
  EXPECT_EQ(g.connectivity["st_uncertified"], 0) << what;
  ASSERT_EQ(g.correspondences.size(), want.correspondences.size()) << what;
  std::size_t differ = 0;
  for (std::size_t k = 0; k < want.correspondences.size(); ++k) {
    if (g.correspondences[k] != want.correspondences[k] && differ++ < 5) {
      ADD_FAILURE() << what << ": point " << want.correspondences[k][0] << " corresponds with "
                    << g.correspondences[k][1] << ", the definition says " << want.correspondences[k][1];
    }
  }
  EXPECT_EQ(differ, 0u) << what << ": of " << want.correspondences.size() << " correspondences";
  auto got = EdgeMap(g);
  for (const auto& added : g.connectivity.value("added", nlohmann::json::array())) {
    got.erase({std::min(added[0].get<int>(), added[1].get<int>()), std::max(added[0].get<int>(), added[1].get<int>())});
  }
  ASSERT_EQ(got.size(), want.edges.size()) << what;
  for (const auto& [key, length] : want.edges) {
    auto it = got.find(key);
    ASSERT_NE(it, got.end()) << what << ": no edge " << key.first << "-" << key.second;
    EXPECT_NEAR(it->second, length, 1e-12 * std::max(1.0, length)) << what;
  }
  ::testing::Test::RecordProperty(what, std::to_string(x.rows()) + " points, " + std::to_string(want.correspondences.size()) +
                           " correspondences");
}

fs::path Scratch(const std::string& name) {
  fs::path dir = fs::temp_directory_path() / ("demoplan_st_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

Trajectories SimulatedWam(unsigned seed, int per_level, int sessions) {
  SimulateOptions so;
  so.scenario = "wam-touch3";
  so.seed = static_cast<int>(seed);
  so.experienced = per_level;
  so.inexperienced = per_level;
  so.sessions = sessions;
  const fs::path dir = Scratch("wam" + std::to_string(seed));
  Simulate(so, dir.string());
  const Trajectories raw = IngestDataset(dir.string(), IngestOptions{}, SilentReporter());
  fs::remove_all(dir);
  return Denoise(raw, DenoiseOptions{}, SilentReporter());
}

TEST(StDefinition, DefaultGraphOnTheCommittedWamDatasetIsTheDefinition) {
  const Trajectories raw = IngestDataset(std::string(DEMOPLAN_SOURCE_DIR) + "/datasets/wam-touch3",
                                         IngestOptions{}, SilentReporter());
  ExpectDefinition(Denoise(raw, DenoiseOptions{}, SilentReporter()), NeighboursOptions{}, "wam-touch3");
}

TEST(StDefinition, DefaultGraphOnSimulatedWamSessionsIsTheDefinition) {
  for (unsigned seed : {11u, 12u}) {
    ExpectDefinition(SimulatedWam(seed, 4, 2), NeighboursOptions{}, "wam seed " + std::to_string(seed));
  }
}

TEST(StDefinition, SessionsThatReturnToTheSameConfigurationsGiveTheDefinition) {
  // Exact holds and a session logged twice make many exactly equal
  // distances: ties must go to the lower row, as in the definition.
  for (unsigned seed : {1u, 2u, 3u}) {
    for (bool exact_holds : {true, false}) {
      const Trajectories t = testing::RevisitingSessions(9, seed, exact_holds);
      ExpectDefinition(t, NeighboursOptions{},
                       "revisits seed " + std::to_string(seed) + (exact_holds ? " exact holds" : " tremor"));
    }
  }
}

TEST(StDefinition, PenStrokesWrittenOverOneAnotherGiveTheDefinition) {
  for (unsigned seed : {4u, 5u}) {
    ExpectDefinition(testing::StrokeSessions(12, seed), NeighboursOptions{},
                     "strokes seed " + std::to_string(seed));
  }
}

TEST(StDefinition, EveryParameterCombinationGivesTheDefinition) {
  const Trajectories t = testing::RevisitingSessions(6, 7, true);
  // (K, w, tvwin, spatial edges, k)
  for (const auto& [K, w, tv, spatial, k] :
       std::vector<std::tuple<int, int, int, bool, int>>{{4, 5, 15, true, 6},
                                                         {2, 1, 0, false, 8},
                                                         {6, 10, 20, false, 8},
                                                         {3, 3, 5, true, 3},
                                                         {5, 20, 10, false, 8}}) {
    NeighboursOptions o;
    o.st_K = K;
    o.st_window = w;
    o.st_trivial_window = tv;
    o.st_spatial_edges = spatial;
    o.k = k;
    ExpectDefinition(t, o, "K " + std::to_string(K) + ", w " + std::to_string(w) + ", tvwin " +
                               std::to_string(tv) + (spatial ? ", spatial edges" : ""));
  }
}

TEST(StDefinition, TheGraphDoesNotDependOnTheThreadCount) {
  const Trajectories t = SimulatedWam(13, 3, 2);
  const NeighboursOptions o;
  const Eigen::MatrixXd x = NeighbourSpace(t, o);
  auto build = [&] {
    const NeighbourGraph g = BuildStGraph(x, t.SessionOffsets(), o, SilentReporter());
    return std::make_tuple(g.indptr, g.indices, g.weights, g.correspondences);
  };
  const auto both = build();
  tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
  EXPECT_TRUE(build() == both);
}

TEST(StDefinition, ApproximateModeCountsThePointsItCouldNotCertify) {
  const Trajectories t = testing::RevisitingSessions(8, 9, false);
  NeighboursOptions o;
  o.st_exact = false;
  o.st_candidates = 4;  // far too few: most choices stay unproven
  const Graphs graphs = BuildGraphs(t, o, SilentReporter());
  const NeighbourGraph& g = graphs.methods.at("stisomap");
  EXPECT_EQ(g.connectivity["st_mode"], "approximate");
  const auto uncertified = g.connectivity["st_uncertified"].get<std::int64_t>();
  EXPECT_GT(uncertified, 0);
  EXPECT_NEAR(g.connectivity["st_certified"].get<double>(),
              1.0 - static_cast<double>(uncertified) / g.vertices(), 1e-12);
  EXPECT_NE(graphs.summary.find("APPROXIMATE"), std::string::npos) << graphs.summary;
  EXPECT_NE(graphs.summary.find(WithThousands(uncertified) + " of " + WithThousands(g.vertices()) +
                                " points not certified"),
            std::string::npos)
      << graphs.summary;
  // With a budget large enough for every point, it is the definition.
  o.st_candidates = 100000;
  const Eigen::MatrixXd x = NeighbourSpace(t, o);
  const NeighbourGraph full = BuildStGraph(x, t.SessionOffsets(), o, SilentReporter());
  EXPECT_EQ(full.connectivity["st_uncertified"], 0);
  EXPECT_EQ(full.correspondences, StByDefinition(x, t.SessionOffsets(), o).correspondences);
}

}  // namespace
}  // namespace demoplan
