#include "stages/neighbours/neighbours.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <numeric>
#include <sstream>
#include <utility>

#include <nanoflann.hpp>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include "common/error.h"
#include "common/format.h"
#include "stages/neighbours/st_search.h"
#include "stages/neighbours/window_tree.h"

namespace demoplan {

namespace {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// nanoflann's view of the rows of a row-major matrix, optionally through an
// index list (a subset of rows).
class RowCloud {
 public:
  explicit RowCloud(const RowMatrix& m, const std::vector<int>* subset = nullptr)
      : m_(m), subset_(subset) {}
  std::size_t kdtree_get_point_count() const {
    return subset_ ? subset_->size() : static_cast<std::size_t>(m_.rows());
  }
  double kdtree_get_pt(std::size_t i, std::size_t d) const {
    return m_(subset_ ? (*subset_)[i] : static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(d));
  }
  template <class BBox>
  bool kdtree_get_bbox(BBox&) const {
    return false;
  }

 private:
  const RowMatrix& m_;
  const std::vector<int>* subset_;
};

using KdTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Adaptor<double, RowCloud>,
                                                    RowCloud, -1, std::uint32_t>;

std::unique_ptr<KdTree> MakeTree(const RowCloud& cloud, int dims) {
  return std::make_unique<KdTree>(dims, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(16));
}

struct Edge {
  int a, b;
  double length;
};

// Symmetric CSR from undirected edges; a repeated edge keeps its shortest
// length, self-loops are dropped. Each row's neighbours in increasing order.
NeighbourGraph ToCsr(int n, const std::vector<Edge>& edges) {
  // Both directions of every edge, bucketed by row, then each row sorted by
  // (neighbour, length): the shortest of a repeated edge comes first.
  std::vector<std::int64_t> start(static_cast<std::size_t>(n) + 1, 0);
  for (const Edge& e : edges) {
    if (e.a == e.b) continue;
    ++start[e.a + 1];
    ++start[e.b + 1];
  }
  for (int i = 0; i < n; ++i) start[i + 1] += start[i];
  std::vector<std::pair<std::int32_t, double>> entries(static_cast<std::size_t>(start[n]));
  {
    std::vector<std::int64_t> next(start.begin(), start.end() - 1);
    for (const Edge& e : edges) {
      if (e.a == e.b) continue;
      entries[next[e.a]++] = {e.b, e.length};
      entries[next[e.b]++] = {e.a, e.length};
    }
  }
  NeighbourGraph g;
  g.indptr.assign(n + 1, 0);
  std::vector<std::int64_t> kept(n, 0);
  tbb::parallel_for(tbb::blocked_range<int>(0, n, 4096), [&](const tbb::blocked_range<int>& r) {
    for (int a = r.begin(); a != r.end(); ++a) {
      const auto first = entries.begin() + start[a], last = entries.begin() + start[a + 1];
      std::sort(first, last);
      // Unique neighbours moved to the front of the row; the first of a run
      // is the shortest.
      auto out = first;
      for (auto t = first; t != last; ++t) {
        if (t != first && t->first == (t - 1)->first) continue;
        *out++ = *t;
      }
      kept[a] = out - first;
    }
  });
  for (int a = 0; a < n; ++a) g.indptr[a + 1] = g.indptr[a] + kept[a];
  g.indices.resize(static_cast<std::size_t>(g.indptr[n]));
  g.weights.resize(static_cast<std::size_t>(g.indptr[n]));
  for (int a = 0; a < n; ++a) {
    for (std::int64_t t = 0; t < kept[a]; ++t) {
      g.indices[g.indptr[a] + t] = entries[start[a] + t].first;
      g.weights[g.indptr[a] + t] = entries[start[a] + t].second;
    }
  }
  g.point_index.resize(n);
  std::iota(g.point_index.begin(), g.point_index.end(), 0);
  return g;
}

std::vector<Edge> EdgesOf(const NeighbourGraph& g) {
  std::vector<Edge> edges;
  for (int i = 0; i < g.vertices(); ++i) {
    for (auto e = g.indptr[i]; e < g.indptr[i + 1]; ++e) {
      if (i < g.indices[e]) edges.push_back({i, g.indices[e], g.weights[e]});
    }
  }
  return edges;
}

class UnionFind {
 public:
  explicit UnionFind(int n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), 0); }
  int Find(int x) {
    while (parent_[x] != x) x = parent_[x] = parent_[parent_[x]];
    return x;
  }
  bool Unite(int a, int b) {
    a = Find(a);
    b = Find(b);
    if (a == b) return false;
    parent_[std::max(a, b)] = std::min(a, b);
    return true;
  }

 private:
  std::vector<int> parent_;
};

std::string SizesText(const std::vector<int>& sizes) {
  std::ostringstream s;
  const std::size_t shown = std::min<std::size_t>(sizes.size(), 10);
  for (std::size_t c = 0; c < shown; ++c) s << (c ? ", " : "") << WithThousands(sizes[c]);
  if (shown < sizes.size()) s << ", ... (" << sizes.size() - shown << " more)";
  return s.str();
}

// Policy "largest": the graph keeps the largest component's vertices
// (renumbered in order), edges and correspondences.
void KeepLargestComponent(const Components& components, const std::string& found, Reporter& reporter,
                          NeighbourGraph& g) {
  const int n = g.vertices();
  std::vector<int> new_id(n, -1);
  std::vector<int> kept;
  for (int v = 0; v < n; ++v) {
    if (components.of_vertex[v] == 0) {
      new_id[v] = static_cast<int>(kept.size());
      kept.push_back(v);
    }
  }
  std::vector<Edge> edges;
  for (const Edge& e : EdgesOf(g)) {
    if (new_id[e.a] >= 0 && new_id[e.b] >= 0) edges.push_back({new_id[e.a], new_id[e.b], e.length});
  }
  NeighbourGraph kept_graph = ToCsr(static_cast<int>(kept.size()), edges);
  for (std::size_t v = 0; v < kept.size(); ++v) kept_graph.point_index[v] = g.point_index[kept[v]];
  for (const auto& [a, b] : g.correspondences) {
    if (new_id[a] >= 0 && new_id[b] >= 0) kept_graph.correspondences.push_back({new_id[a], new_id[b]});
  }
  kept_graph.connectivity = std::move(g.connectivity);
  g = std::move(kept_graph);
  g.connectivity["action"] = "kept the largest component";
  g.connectivity["dropped_points"] = n - static_cast<int>(kept.size());
  reporter.Warn(found + "; kept the largest (" + WithThousands(static_cast<std::int64_t>(kept.size())) +
                " points), dropped " + WithThousands(n - static_cast<std::int64_t>(kept.size())));
}

// One Boruvka round: for every component but the largest, the shortest
// edge from it to another component (`root`: each vertex's component).
std::vector<Edge> ShortestEdgesOut(const WindowTree& search, const std::vector<int>& root,
                                   const std::map<int, std::vector<int>>& members,
                                   tbb::enumerable_thread_specific<WindowTree::Scratch>& scratch) {
  int largest = members.begin()->first;
  for (const auto& [r, m] : members) {
    if (m.size() > members.at(largest).size()) largest = r;
  }
  std::vector<const std::vector<int>*> others;
  for (const auto& [r, m] : members) {
    if (r != largest) others.push_back(&m);
  }
  const std::vector<int> node_label = search.NodeLabels(root);
  std::vector<Edge> round(others.size(), Edge{-1, -1, 0.0});
  tbb::parallel_for(std::size_t{0}, others.size(), [&](std::size_t k) {
    WindowTree::Scratch& s = scratch.local();
    double best = std::numeric_limits<double>::infinity();
    for (int p : *others[k]) {
      const auto [q, d] = search.NearestWithOtherLabel(p, root, node_label, best, s);
      if (q >= 0) {
        best = d;
        round[k] = {p, q, d};
      }
    }
  });
  return round;
}

// The edges that join the graph's components: Boruvka rounds until one
// component is left.
std::vector<Edge> JoiningEdges(const NeighbourGraph& g, const WindowTree& search, const std::string& method,
                               Reporter& reporter) {
  const int n = g.vertices();
  UnionFind uf(n);
  for (const Edge& e : EdgesOf(g)) uf.Unite(e.a, e.b);
  std::vector<Edge> added;
  tbb::enumerable_thread_specific<WindowTree::Scratch> scratch;
  for (int round_number = 1;; ++round_number) {
    if (reporter.Cancelled()) throw Cancelled();
    std::vector<int> root(n);
    std::map<int, std::vector<int>> members;
    for (int v = 0; v < n; ++v) members[root[v] = uf.Find(v)].push_back(v);
    if (members.size() <= 1) break;
    reporter.Progress(0.9, method + ": joining " + WithThousands(static_cast<std::int64_t>(members.size())) +
                               " components, round " + std::to_string(round_number));
    for (const Edge& e : ShortestEdgesOut(search, root, members, scratch)) {
      if (e.a < 0) throw std::logic_error("connectivity repair found no edge between components");
      if (uf.Unite(e.a, e.b)) added.push_back(e);
    }
  }
  return added;
}

// Policy "connect": the graph with the joining edges added (the first 100
// listed in its connectivity record).
void AddJoiningEdges(const std::vector<Edge>& added, const std::string& found, Reporter& reporter,
                     NeighbourGraph& g) {
  std::vector<Edge> edges = EdgesOf(g);
  edges.insert(edges.end(), added.begin(), added.end());
  NeighbourGraph joined = ToCsr(g.vertices(), edges);
  joined.point_index = std::move(g.point_index);
  joined.correspondences = std::move(g.correspondences);
  joined.connectivity = std::move(g.connectivity);
  g = std::move(joined);
  g.connectivity["action"] = "joined the components with the shortest edges between them";
  g.connectivity["edges_added"] = static_cast<int>(added.size());
  nlohmann::json list = nlohmann::json::array();
  for (std::size_t t = 0; t < std::min<std::size_t>(added.size(), 100); ++t) {
    list.push_back({added[t].a, added[t].b, added[t].length});
  }
  g.connectivity["added"] = list;
  reporter.Warn(found + "; joined them with " + std::to_string(added.size()) +
                " shortest edges between components (neighbours.connect=connect)");
}

// The connectivity policy on a graph whose vertices are still the rows of
// `tree` (built on first use). New edges are the closest pairs between
// components under the graph's own distance (Boruvka rounds until one
// component is left; on ties the lowest rows).
void ApplyConnectivity(NeighbourGraph& g, const std::function<const WindowTree&()>& tree,
                       const std::string& method, const std::string& policy, Reporter& reporter) {
  const Components components = FindComponents(g);
  nlohmann::json& c = g.connectivity;
  c["policy"] = policy;
  c["components"] = components.count();
  std::vector<int> shown(components.sizes.begin(),
                         components.sizes.begin() + std::min(components.count(), 100));
  c["sizes"] = shown;
  c["sizes_truncated"] = components.count() > 100;
  c["edges_added"] = 0;
  c["dropped_points"] = 0;
  c["action"] = "none";
  if (components.count() <= 1) return;

  const std::string found = "the " + method + " graph has " + std::to_string(components.count()) +
                            " components (sizes " + SizesText(components.sizes) + ")";
  if (policy == "error") {
    throw InputError("neighbours.connect",
                     found + "; raise neighbours.k, or set neighbours.connect to connect or largest");
  }
  if (policy == "largest") {
    KeepLargestComponent(components, found, reporter, g);
  } else {
    AddJoiningEdges(JoiningEdges(g, tree(), method, reporter), found, reporter, g);
  }
}

// Rows processed between progress reports and cancellation checks.
constexpr int kBlock = 8192;

template <class Fn>
void ParallelRows(int n, Reporter& reporter, double from, double to, const std::string& what,
                  Fn&& fn) {
  InBlocks(n, kBlock, reporter, from, to, what, fn, 64);
}

// Approximate ST search: windowed distances computed per point before the
// search stops opening the tree. Automatic: enough to pass every masked row
// of each pick's session once, and the spatial list twice.
std::int64_t StCandidateBudget(const NeighboursOptions& o) {
  if (o.st_candidates > 0) return o.st_candidates;
  return static_cast<std::int64_t>(o.st_K - 1) * (2 * o.st_trivial_window + 1) +
         (o.st_spatial_edges ? 2 * o.k : 0) + 16;
}

}  // namespace

bool NeighboursOptions::Check(std::string* error) const {
  return NeighboursParams().Check(*this, error);
}

const ParamTable<NeighboursOptions>& NeighboursParams() {
  using O = NeighboursOptions;
  static const ParamTable<O> table =
      ParamTable<O>("neighbours")
          .Int("k", &O::k, 1, 1000, "spatial neighbours per point (Isomap graph)")
          .Double("epsilon", &O::epsilon, 0, 1e300,
                  "> 0: epsilon-ball graph of this radius instead of k-NN")
          .Bool("standardise", &O::standardise,
                "scale every channel to unit standard deviation before distances")
          .Choice("connect", &O::connect, {"connect", "largest", "error"},
                  "disconnected graph: add shortest edges between components, keep the largest, "
                  "or stop with an error")
          .Int("st_K", &O::st_K, 1, 100,
               "ST-Isomap K: each point gets K-1 non-trivial spatio-temporal correspondences")
          .Int("st_window", &O::st_window, 1, 1000,
               "ST-Isomap w: samples in the windowed distance's temporal window")
          .Int("st_trivial_window", &O::st_trivial_window, 0, 100000,
               "ST-Isomap tvwin: samples within this many steps of a match are trivial")
          .Double("st_c_ctn", &O::st_c_ctn, 1e-6, 1e12,
                  "ST-Isomap c_ctn: correspondence edges are divided by this")
          .Double("st_c_atn", &O::st_c_atn, 1e-6, 1e12,
                  "ST-Isomap c_atn: adjacent temporal edges are divided by this")
          .Bool("st_spatial_edges", &O::st_spatial_edges,
                "add the k nearest neighbours (windowed distance) to the ST-Isomap graph")
          .Bool("st_exact", &O::st_exact,
                "exact ST-Isomap correspondences (the definition); false: a bounded search "
                "that reports the points it could not certify")
          .Int("st_candidates", &O::st_candidates, 0, 100000,
               "st_exact = false: windowed distances computed per point before the search "
               "stops; 0: automatic");
  return table;
}

Eigen::MatrixXd NeighbourSpace(const Trajectories& trajectories, const NeighboursOptions& options) {
  Eigen::MatrixXd x = trajectories.Stacked();
  if (options.standardise && x.rows() > 1) {
    const Eigen::RowVectorXd mean = x.colwise().mean();
    x.rowwise() -= mean;
    for (int c = 0; c < x.cols(); ++c) {
      const double sd = std::sqrt(x.col(c).squaredNorm() / static_cast<double>(x.rows() - 1));
      if (sd > 0) x.col(c) /= sd;
    }
  }
  return x;
}

Components FindComponents(const NeighbourGraph& graph) {
  const int n = graph.vertices();
  std::vector<int> label(n, -1);
  std::vector<int> sizes;
  std::vector<int> stack;
  for (int s = 0; s < n; ++s) {
    if (label[s] >= 0) continue;
    const int id = static_cast<int>(sizes.size());
    sizes.push_back(0);
    label[s] = id;
    stack.push_back(s);
    while (!stack.empty()) {
      const int v = stack.back();
      stack.pop_back();
      ++sizes[id];
      for (auto e = graph.indptr[v]; e < graph.indptr[v + 1]; ++e) {
        const int u = graph.indices[e];
        if (label[u] < 0) {
          label[u] = id;
          stack.push_back(u);
        }
      }
    }
  }
  // Renumber by decreasing size (ties: first vertex first).
  std::vector<int> order(sizes.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return sizes[a] > sizes[b]; });
  std::vector<int> rank(sizes.size());
  for (std::size_t r = 0; r < order.size(); ++r) rank[order[r]] = static_cast<int>(r);
  Components c;
  c.of_vertex.resize(n);
  for (int v = 0; v < n; ++v) c.of_vertex[v] = rank[label[v]];
  c.sizes.resize(sizes.size());
  for (std::size_t r = 0; r < order.size(); ++r) c.sizes[r] = sizes[order[r]];
  return c;
}

NeighbourGraph BuildSpatialGraph(const Eigen::MatrixXd& points, const NeighboursOptions& options,
                                 Reporter& reporter) {
  const int n = static_cast<int>(points.rows());
  const int dims = static_cast<int>(points.cols());
  const RowMatrix space = points;
  RowCloud cloud(space);
  auto tree = MakeTree(cloud, dims);
  reporter.Progress(0.05, "isomap: k-d tree built");

  std::vector<Edge> edges;
  if (options.epsilon > 0) {
    std::vector<std::vector<std::pair<int, double>>> found(n);
    const double r2 = options.epsilon * options.epsilon;
    ParallelRows(n, reporter, 0.05, 0.8, "isomap: epsilon-ball search", [&](int i) {
      std::vector<std::pair<std::uint32_t, double>> hits;
      tree->radiusSearch(space.row(i).data(), r2, hits, nanoflann::SearchParams(32, 0, false));
      for (const auto& [j, d2] : hits) {
        if (static_cast<int>(j) > i) found[i].push_back({static_cast<int>(j), std::sqrt(d2)});
      }
    });
    for (int i = 0; i < n; ++i) {
      for (const auto& [j, d] : found[i]) edges.push_back({i, j, d});
    }
  } else {
    // k slots per point (-1: unused), filled in parallel without allocating.
    const int k = options.k;
    const std::size_t want = std::min<std::size_t>(k + 1, n);
    std::vector<Edge> slots(static_cast<std::size_t>(n) * k, Edge{-1, -1, 0.0});
    struct Found {
      std::vector<std::uint32_t> idx;
      std::vector<double> d2;
    };
    tbb::enumerable_thread_specific<Found> scratch([want] { return Found{std::vector<std::uint32_t>(want), std::vector<double>(want)}; });
    ParallelRows(n, reporter, 0.05, 0.8, "isomap: k-NN search", [&](int i) {
      Found& f = scratch.local();
      const auto got = tree->knnSearch(space.row(i).data(), want, f.idx.data(), f.d2.data());
      Edge* out = slots.data() + static_cast<std::size_t>(i) * k;
      int kept = 0;
      for (std::size_t t = 0; t < got && kept < k; ++t) {
        if (static_cast<int>(f.idx[t]) != i) out[kept++] = {i, static_cast<int>(f.idx[t]), std::sqrt(f.d2[t])};
      }
    });
    edges.reserve(slots.size());
    for (const Edge& e : slots) {
      if (e.a >= 0) edges.push_back(e);
    }
  }
  NeighbourGraph g = ToCsr(n, edges);
  edges = {};
  reporter.Progress(0.85, "isomap: connectivity");
  std::unique_ptr<WindowedRows> euclidean_rows;  // w = 1: the Euclidean distance
  std::unique_ptr<WindowTree> euclidean;
  ApplyConnectivity(
      g,
      [&]() -> const WindowTree& {
        if (!euclidean) {
          euclidean_rows = std::make_unique<WindowedRows>(points, std::vector<int>{0, n}, 1);
          euclidean = std::make_unique<WindowTree>(*euclidean_rows);
        }
        return *euclidean;
      },
      "isomap", options.connect, reporter);
  return g;
}

double WindowedDistance(const Eigen::MatrixXd& points, const std::vector<int>& session_offsets,
                        int i, int j, int w) {
  const auto start_of = [&session_offsets](int r) {
    return *(std::upper_bound(session_offsets.begin(), session_offsets.end(), r) - 1);
  };
  const int m = std::min({w, i - start_of(i) + 1, j - start_of(j) + 1});
  double sum = 0;
  for (int l = 0; l < m; ++l) sum += (points.row(i - l) - points.row(j - l)).norm();
  return sum / m;
}

NeighbourGraph BuildStGraph(const Eigen::MatrixXd& points, const std::vector<int>& session_offsets,
                            const NeighboursOptions& options, Reporter& reporter) {
  const int n = static_cast<int>(points.rows());
  if (session_offsets.empty() || session_offsets.front() != 0 || session_offsets.back() != n) {
    throw std::logic_error("BuildStGraph: session offsets do not cover the points");
  }
  const WindowedRows rows(points, session_offsets, options.st_window);
  const std::int64_t budget = StCandidateBudget(options);
  StSearchStats stats;
  std::vector<StChoice> choices = ChooseStCorrespondences(rows, options, budget, reporter, &stats);

  std::vector<Edge> edges;
  for (std::size_t s = 0; s + 1 < session_offsets.size(); ++s) {
    for (int i = session_offsets[s]; i + 1 < session_offsets[s + 1]; ++i) {
      edges.push_back({i, i + 1, rows.Distance(i, i + 1) / options.st_c_atn});
    }
  }
  std::vector<std::array<std::int64_t, 2>> correspondences;
  for (int i = 0; i < n; ++i) {
    for (const auto& [j, d] : choices[i].picks) {
      edges.push_back({i, j, d / options.st_c_ctn});
      correspondences.push_back({i, j});
    }
    for (const auto& [j, d] : choices[i].spatial) edges.push_back({i, j, d});
  }
  choices.clear();
  NeighbourGraph g = ToCsr(n, edges);
  g.correspondences = std::move(correspondences);
  reporter.Progress(0.85, "stisomap: connectivity");
  std::unique_ptr<WindowTree> tree;
  ApplyConnectivity(
      g,
      [&]() -> const WindowTree& {
        if (!tree) tree = std::make_unique<WindowTree>(rows);
        return *tree;
      },
      "stisomap", options.connect, reporter);
  g.connectivity["st_mode"] = options.st_exact ? "exact" : "approximate";
  if (!options.st_exact) g.connectivity["st_candidates"] = budget;
  g.connectivity["st_uncertified"] = stats.uncertified;
  g.connectivity["st_certified"] = n > 0 ? static_cast<double>(n - stats.uncertified) / n : 1.0;
  return g;
}

Graphs BuildGraph(const std::string& method, const Trajectories& trajectories,
                  const NeighboursOptions& options, Reporter& reporter) {
  std::string error;
  if (!options.Check(&error)) throw InputError("neighbours parameters", error);
  if (method != "isomap" && method != "stisomap") {
    throw std::logic_error("BuildGraph: no '" + method + "' graph");
  }
  const Eigen::MatrixXd points = NeighbourSpace(trajectories, options);
  if (points.rows() < 2) {
    throw InputError("neighbours", "needs at least 2 samples, the trajectories hold " +
                                       std::to_string(points.rows()));
  }
  Graphs graphs;
  NeighbourGraph& g = graphs.methods[method];
  g = method == "isomap" ? BuildSpatialGraph(points, options, reporter)
                         : BuildStGraph(points, trajectories.SessionOffsets(), options, reporter);
  reporter.Progress(1.0, method + " graph done");

  std::ostringstream summary;
  summary << method << ": " << WithThousands(g.vertices()) << " points, "
          << WithThousands(g.edges() / 2) << " edges";
  if (method == "stisomap") {
    summary << ", " << WithThousands(g.correspondences.size());
    if (options.st_exact) {
      summary << " exact correspondences";
    } else {
      const std::int64_t uncertified = g.connectivity.value("st_uncertified", std::int64_t{0});
      summary << " APPROXIMATE correspondences (neighbours.st_exact = false): "
              << WithThousands(uncertified) << " of " << WithThousands(g.vertices())
              << " points not certified";
      reporter.Warn("stisomap correspondences are approximate (neighbours.st_exact = false): " +
                    WithThousands(uncertified) + " of " + WithThousands(g.vertices()) +
                    " points could not be certified as the definition's nearest non-trivial "
                    "neighbours");
    }
  }
  const int components = g.connectivity.value("components", 1);
  if (components > 1) {
    summary << ", " << components << " components ";
    const int dropped = g.connectivity.value("dropped_points", 0);
    if (dropped > 0) {
      summary << "(kept the largest, dropped " << WithThousands(dropped) << " points)";
    } else {
      summary << "joined by " << g.connectivity.value("edges_added", 0) << " edges";
    }
  }
  graphs.summary = summary.str();
  reporter.Info(graphs.summary);
  return graphs;
}

Graphs BuildGraphs(const Trajectories& trajectories, const NeighboursOptions& options,
                   Reporter& reporter) {
  Graphs graphs;
  for (const std::string method : {"isomap", "stisomap"}) {
    Graphs one = BuildGraph(method, trajectories, options, reporter);
    graphs.summary += (graphs.summary.empty() ? "" : "; ") + one.summary;
    graphs.methods[method] = std::move(one.methods.at(method));
  }
  return graphs;
}

}  // namespace demoplan
