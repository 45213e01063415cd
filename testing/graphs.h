#ifndef DEMOPLAN_TESTING_GRAPHS_H_
#define DEMOPLAN_TESTING_GRAPHS_H_

// Small worlds for graph and embedding tests: random points and graphs
// built by brute force, independent of the neighbours stage.

#include <algorithm>
#include <cstdint>
#include <random>
#include <set>
#include <tuple>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "schemas/graph.h"

namespace demoplan::testing {

inline Eigen::MatrixXd RandomPoints(int n, int dims, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::MatrixXd x(n, dims);
  for (int i = 0; i < n; ++i) {
    for (int c = 0; c < dims; ++c) x(i, c) = u(rng);
  }
  return x;
}

// Symmetric CSR from an edge list (a, b, length).
inline NeighbourGraph FromEdges(int n, const std::vector<std::tuple<int, int, double>>& edges) {
  std::vector<std::vector<std::pair<int, double>>> adj(n);
  for (const auto& [a, b, w] : edges) {
    adj[a].push_back({b, w});
    adj[b].push_back({a, w});
  }
  NeighbourGraph g;
  g.indptr.push_back(0);
  for (int i = 0; i < n; ++i) {
    for (const auto& [j, w] : adj[i]) {
      g.indices.push_back(j);
      g.weights.push_back(w);
    }
    g.indptr.push_back(static_cast<std::int64_t>(g.indices.size()));
    g.point_index.push_back(i);
  }
  return g;
}

// Brute-force symmetric k-NN graph (an edge when either end lists the other).
inline NeighbourGraph KnnGraph(const Eigen::MatrixXd& x, int k) {
  const int n = static_cast<int>(x.rows());
  std::vector<std::tuple<int, int, double>> edges;
  std::set<std::pair<int, int>> seen;
  for (int i = 0; i < n; ++i) {
    std::vector<std::pair<double, int>> d;
    for (int j = 0; j < n; ++j) {
      if (j != i) d.push_back({(x.row(i) - x.row(j)).norm(), j});
    }
    std::partial_sort(d.begin(), d.begin() + k, d.end());
    for (int m = 0; m < k; ++m) {
      const int a = std::min(i, d[m].second), b = std::max(i, d[m].second);
      if (seen.insert({a, b}).second) edges.push_back({a, b, d[m].first});
    }
  }
  return FromEdges(n, edges);
}

}  // namespace demoplan::testing

#endif  // DEMOPLAN_TESTING_GRAPHS_H_
