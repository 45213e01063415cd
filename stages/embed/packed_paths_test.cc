#include "stages/embed/packed_paths.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <set>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "stages/embed/embed.h"
#include "testing/graphs.h"

namespace demoplan {
namespace {

using testing::FromEdges;
using testing::KnnGraph;
using testing::RandomPoints;

constexpr float kInf = std::numeric_limits<float>::infinity();

// Float32 Bellman-Ford from the definition: relax every arc, in float32,
// until nothing changes. Its fixed point is, for each vertex, the least
// float32 left-to-right sum of arc lengths over the paths reaching it;
// a search in float32 that ends with every arc relaxed and each distance
// a path's sum must find exactly that.
std::vector<float> FloatBellmanFord(const NeighbourGraph& g, int source) {
  std::vector<float> dist(g.vertices(), kInf);
  dist[source] = 0;
  for (bool changed = true; changed;) {
    changed = false;
    for (int u = 0; u < g.vertices(); ++u) {
      for (auto e = g.indptr[u]; e < g.indptr[u + 1]; ++e) {
        const float candidate = dist[u] + static_cast<float>(g.weights[e]);
        if (candidate < dist[g.indices[e]]) {
          dist[g.indices[e]] = candidate;
          changed = true;
        }
      }
    }
  }
  return dist;
}

// Two random k-NN clouds far apart, optionally joined by one edge between
// their first points.
NeighbourGraph TwoClouds(bool joined) {
  Eigen::MatrixXd x = RandomPoints(240, 3, 11);
  x.bottomRows(120).col(0).array() += 50.0;
  const NeighbourGraph a = KnnGraph(x.topRows(120), 5);
  const NeighbourGraph b = KnnGraph(x.bottomRows(120), 5);
  std::vector<std::tuple<int, int, double>> edges;
  for (const auto* g : {&a, &b}) {
    const int offset = g == &a ? 0 : 120;
    for (int u = 0; u < g->vertices(); ++u) {
      for (auto e = g->indptr[u]; e < g->indptr[u + 1]; ++e) {
        if (u < g->indices[e]) edges.push_back({u + offset, g->indices[e] + offset, g->weights[e]});
      }
    }
  }
  if (joined) edges.push_back({0, 120, (x.row(0) - x.row(120)).norm()});
  return FromEdges(240, edges);
}

struct Fixture {
  std::string name;
  NeighbourGraph graph;
};

std::vector<Fixture> Fixtures() {
  std::vector<Fixture> f;
  f.push_back({"k-NN in 3-D", KnnGraph(RandomPoints(300, 3, 1), 6)});
  f.push_back({"k-NN in 2-D, k = 3", KnnGraph(RandomPoints(300, 2, 2), 3)});
  f.push_back({"two components", TwoClouds(false)});
  f.push_back({"two components joined by one long edge", TwoClouds(true)});
  // A path of 400 unit-scale steps: many arcs per path, so the rounding
  // of float32 sums accumulates.
  {
    std::vector<std::tuple<int, int, double>> edges;
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> step(0.5, 1.5);
    for (int i = 0; i + 1 < 400; ++i) edges.push_back({i, i + 1, step(rng)});
    f.push_back({"path of 400 vertices", FromEdges(400, edges)});
  }
  // Duplicated points: zero-length edges, also between vertices that stay
  // in one bucket.
  {
    Eigen::MatrixXd x = RandomPoints(200, 2, 4);
    x.bottomRows(60) = x.topRows(60);
    f.push_back({"k-NN with duplicated points", KnnGraph(x, 5)});
  }
  // One arc 10^9 times longer than the rest: no ring of buckets spans it,
  // so the search falls back to the radix heap.
  {
    NeighbourGraph g = KnnGraph(RandomPoints(150, 2, 5), 4);
    std::vector<std::tuple<int, int, double>> edges;
    for (int u = 0; u < g.vertices(); ++u) {
      for (auto e = g.indptr[u]; e < g.indptr[u + 1]; ++e) {
        if (u < g.indices[e]) edges.push_back({u, g.indices[e], g.weights[e]});
      }
    }
    edges.push_back({0, 149, 1e8});
    f.push_back({"one arc 1e9 times the others", FromEdges(150, edges)});
  }
  return f;
}

TEST(PackedShortestPaths, EqualFloat32BellmanFordAndDoubleDijkstraOnFixtures) {
  for (const Fixture& f : Fixtures()) {
    SCOPED_TRACE(f.name);
    const NeighbourGraph& g = f.graph;
    const int n = g.vertices();
    const PackedGraph packed(g);
    PackedShortestPaths search(packed);
    ShortestPaths reference(g);
    std::vector<float> dist(n);
    std::vector<double> exact(n);
    for (int s = 0; s < n; s += 17) {
      search.From(s, dist.data());
      ASSERT_EQ(dist, FloatBellmanFord(g, s)) << "source " << s;
      reference.From(s, exact.data());
      for (int v = 0; v < n; ++v) {
        if (std::isinf(exact[v])) {
          ASSERT_TRUE(std::isinf(dist[v])) << s << " -> " << v;
        } else {
          // Each of a path's (at most n - 1) arcs rounds its length and its
          // sum to float32 once.
          ASSERT_NEAR(dist[v], exact[v], 2.0 * n * std::ldexp(exact[v], -24)) << s << " -> " << v;
        }
      }
    }
  }
}

TEST(PackedShortestPaths, ChoosesBucketsOrTheRadixHeapByTheArcLengths) {
  const std::vector<Fixture> f = Fixtures();
  EXPECT_GT(PackedGraph(f.front().graph).bucket_width(), 0);
  const PackedGraph wide(f.back().graph);
  EXPECT_EQ(wide.bucket_width(), 0);
  EXPECT_EQ(wide.longest(), 1e8f);
}

// Renumbering the vertices renumbers the distances and changes nothing
// else, not even the rounding: the result is the least float32 path sum.
TEST(PackedShortestPaths, RenumberedGraphGivesTheSameBits) {
  const NeighbourGraph g = KnnGraph(RandomPoints(400, 3, 6), 6);
  const std::vector<int> order = LocalityOrder(g);
  std::vector<int> rank(order.size());
  for (std::size_t i = 0; i < order.size(); ++i) rank[order[i]] = static_cast<int>(i);
  const PackedGraph plain(g), renumbered(g, order);
  PackedShortestPaths a(plain), b(renumbered);
  std::vector<float> da(400), db(400);
  for (int s = 0; s < 400; s += 23) {
    a.From(s, da.data());
    b.From(rank[s], db.data());
    for (int v = 0; v < 400; ++v) ASSERT_EQ(da[v], db[rank[v]]) << s << " -> " << v;
  }
}

TEST(PackedGraph, RefusesBadWeightsAndOrders) {
  NeighbourGraph g = FromEdges(3, {{0, 1, 1.0}, {1, 2, 2.0}});
  EXPECT_THROW(PackedGraph(g, {0, 1}), std::logic_error);
  EXPECT_THROW(PackedGraph(g, {0, 1, 1}), std::logic_error);
  for (double bad : {-1.0, std::numeric_limits<double>::quiet_NaN(), 1e300}) {
    NeighbourGraph h = g;
    h.weights[1] = bad;
    EXPECT_THROW(PackedGraph{h}, std::logic_error) << bad;
  }
  PackedShortestPaths search{PackedGraph(g)};
  std::vector<float> dist(3);
  EXPECT_THROW(search.From(3, dist.data()), std::logic_error);
}

// Pops as Dijkstra makes them: each push at least the last popped key,
// at most `longest` above it.
template <class Queue, class KeyOf>
std::vector<std::pair<float, int>> DrainRandomly(Queue& q, float longest, unsigned seed, KeyOf key_of) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> step(0.0f, longest);
  std::vector<std::pair<float, int>> popped;
  int next = 0;
  q.push(0.0f, next++);
  while (!q.empty()) {
    const auto e = q.pop();
    popped.push_back({key_of(e), e.vertex});
    const int children = next < 5000 ? static_cast<int>(rng() % 4) : 0;
    for (int c = 0; c < children; ++c) q.push(key_of(e) + (c == 0 ? 0.0f : step(rng)), next++);
  }
  return popped;
}

TEST(FloatRadixHeap, PopsInKeyOrder) {
  FloatRadixHeap heap;
  const auto popped = DrainRandomly(heap, 3.0f, 7, [](const FloatRadixHeap::Entry& e) {
    return FloatRadixHeap::KeyValue(e.key);
  });
  ASSERT_GT(popped.size(), 1000u);
  for (std::size_t i = 1; i < popped.size(); ++i) ASSERT_LE(popped[i - 1].first, popped[i].first) << i;
  std::set<int> ids;
  for (const auto& [key, id] : popped) ids.insert(id);
  EXPECT_EQ(ids.size(), popped.size());
}

TEST(FloatBucketQueue, PopsInBucketOrderAndEveryEntryOnce) {
  const double width = 0.125;
  for (float longest : {0.05f, 3.0f, 40.0f}) {
    SCOPED_TRACE(longest);
    FloatBucketQueue queue(width, longest);
    const auto popped = DrainRandomly(queue, longest, 8, [](const FloatBucketQueue::Entry& e) { return e.key; });
    ASSERT_GT(popped.size(), 1000u);
    for (std::size_t i = 1; i < popped.size(); ++i) {
      ASSERT_LE(std::floor(popped[i - 1].first / width), std::floor(popped[i].first / width)) << i;
    }
    std::set<int> ids;
    for (const auto& [key, id] : popped) ids.insert(id);
    EXPECT_EQ(ids.size(), popped.size());
    queue.clear();
    EXPECT_TRUE(queue.empty());
  }
  EXPECT_THROW(FloatBucketQueue(0.0, 1.0), std::logic_error);
  EXPECT_THROW(FloatBucketQueue(1e-9, 1.0), std::logic_error);
}

}  // namespace
}  // namespace demoplan
