// ST-Isomap's geodesics against a brute-force reading of docs/design.md §3.2
// (Jenkins & Mataric 2004) on small data.
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "stages/embed/embed.h"
#include "stages/neighbours/neighbours.h"

namespace demoplan {
namespace {

TEST(StIsomapGeodesics, EqualABruteForceImplementation) {
  // Three sessions of a smooth 7-D motion, each a little different.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> vary(-0.1, 0.1);
  const int sessions = 3, samples = 40, channels = 7;
  Eigen::MatrixXd x(sessions * samples, channels);
  std::vector<int> offsets{0};
  for (int s = 0; s < sessions; ++s) {
    const double phase = vary(rng), gain = 1 + vary(rng);
    for (int i = 0; i < samples; ++i) {
      const double t = i / double(samples - 1);
      for (int c = 0; c < channels; ++c) {
        x(s * samples + i, c) = gain * std::sin(3 * t + c * 0.4 + phase) + 0.01 * vary(rng);
      }
    }
    offsets.push_back((s + 1) * samples);
  }
  NeighboursOptions o;
  o.st_K = 4;
  o.st_window = 5;
  o.st_trivial_window = 5;
  o.st_c_ctn = 10;
  o.st_c_atn = 1;
  o.st_exact = true;
  o.connect = "error";
  const NeighbourGraph graph = BuildStGraph(x, offsets, o, SilentReporter());
  const GeodesicMatrix ours = AllPairsGeodesics(graph, "stisomap", SilentReporter());

  // Brute force: every windowed distance, the masked nearest picks, the
  // temporal edges, then Floyd-Warshall.
  const int n = static_cast<int>(x.rows());
  auto session = [&](int i) { return i / samples; };
  Eigen::MatrixXd w(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) w(i, j) = WindowedDistance(x, offsets, i, j, o.st_window);
  }
  const double inf = std::numeric_limits<double>::infinity();
  Eigen::MatrixXd d = Eigen::MatrixXd::Constant(n, n, inf);
  auto edge = [&](int a, int b, double length) {
    d(a, b) = std::min(d(a, b), length);
    d(b, a) = std::min(d(b, a), length);
  };
  for (int i = 0; i < n; ++i) {
    d(i, i) = 0;
    if (i + 1 < n && session(i + 1) == session(i)) edge(i, i + 1, w(i, i + 1) / o.st_c_atn);
    std::vector<bool> masked(n, false);
    auto mask_around = [&](int c) {
      for (int j = 0; j < n; ++j) {
        if (session(j) == session(c) && std::abs(j - c) <= o.st_trivial_window) masked[j] = true;
      }
    };
    mask_around(i);
    for (int pick = 0; pick < o.st_K - 1; ++pick) {
      int best = -1;
      for (int j = 0; j < n; ++j) {
        if (!masked[j] && (best < 0 || w(i, j) < w(i, best))) best = j;
      }
      if (best < 0) break;
      edge(i, best, w(i, best) / o.st_c_ctn);
      mask_around(best);
    }
  }
  for (int k = 0; k < n; ++k) {
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j < n; ++j) d(i, j) = std::min(d(i, j), d(i, k) + d(k, j));
    }
  }
  ASSERT_EQ(ours.size(), n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      ASSERT_TRUE(std::isfinite(d(i, j)));
      ASSERT_NEAR(ours(i, j), d(i, j), 1e-9 * (1 + d(i, j))) << i << " -> " << j;
    }
  }
}

}  // namespace
}  // namespace demoplan
