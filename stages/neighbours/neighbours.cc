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
#include <tbb/parallel_for.h>

#include "schemas/error.h"
#include "schemas/format.h"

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
// length, self-loops are dropped.
NeighbourGraph ToCsr(int n, const std::vector<Edge>& edges) {
  std::vector<std::pair<std::int64_t, double>> entries;  // key = a * n + b
  entries.reserve(2 * edges.size());
  for (const Edge& e : edges) {
    if (e.a == e.b) continue;
    entries.push_back({static_cast<std::int64_t>(e.a) * n + e.b, e.length});
    entries.push_back({static_cast<std::int64_t>(e.b) * n + e.a, e.length});
  }
  std::sort(entries.begin(), entries.end());
  NeighbourGraph g;
  g.indptr.assign(n + 1, 0);
  g.indices.reserve(entries.size());
  g.weights.reserve(entries.size());
  for (std::size_t t = 0; t < entries.size(); ++t) {
    if (t > 0 && entries[t].first == entries[t - 1].first) continue;  // sorted: first is shortest
    const int a = static_cast<int>(entries[t].first / n);
    g.indices.push_back(static_cast<std::int32_t>(entries[t].first % n));
    g.weights.push_back(entries[t].second);
    ++g.indptr[a + 1];
  }
  for (int i = 0; i < n; ++i) g.indptr[i + 1] += g.indptr[i];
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

// For component `members` (vertex ids), its closest pair (p inside, q
// outside) in `space`: through the global tree when the component is small
// (among |C|+1 nearest rows of p one lies outside C), else through a tree
// over the rows outside C.
std::pair<int, int> NearestOutside(const RowMatrix& space, const KdTree& global,
                                   const std::vector<int>& members,
                                   const std::vector<int>& component_of, int component) {
  const int n = static_cast<int>(space.rows());
  const int dims = static_cast<int>(space.cols());
  double best = std::numeric_limits<double>::infinity();
  std::pair<int, int> pair{-1, -1};
  const std::size_t want = members.size() + 1;
  if (want <= 64) {
    std::vector<std::uint32_t> idx(want);
    std::vector<double> d2(want);
    for (int p : members) {
      const auto found = global.knnSearch(space.row(p).data(), want, idx.data(), d2.data());
      for (std::size_t t = 0; t < found; ++t) {
        const int q = static_cast<int>(idx[t]);
        if (component_of[q] == component) continue;
        if (d2[t] < best) {
          best = d2[t];
          pair = {p, q};
        }
        break;
      }
    }
    return pair;
  }
  std::vector<int> outside;
  outside.reserve(n - members.size());
  for (int q = 0; q < n; ++q) {
    if (component_of[q] != component) outside.push_back(q);
  }
  RowCloud cloud(space, &outside);
  auto tree = MakeTree(cloud, dims);
  for (int p : members) {
    std::uint32_t idx = 0;
    double d2 = 0;
    if (tree->knnSearch(space.row(p).data(), 1, &idx, &d2) == 1 && d2 < best) {
      best = d2;
      pair = {p, outside[idx]};
    }
  }
  return pair;
}

// The connectivity policy on a graph whose vertices are still the rows of
// `space`. New edges are the closest pairs in `space` between components
// (Boruvka rounds until one component is left), with lengths from `length`.
void ApplyConnectivity(NeighbourGraph& g, const RowMatrix& space, const KdTree& tree,
                       const std::function<double(int, int)>& length, const std::string& method,
                       const std::string& policy, Reporter& reporter) {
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
  const int n = g.vertices();
  if (policy == "largest") {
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
    return;
  }

  // connect
  UnionFind uf(n);
  for (const Edge& e : EdgesOf(g)) uf.Unite(e.a, e.b);
  std::vector<Edge> added;
  for (;;) {
    std::vector<int> root(n);
    std::map<int, std::vector<int>> members;
    for (int v = 0; v < n; ++v) members[root[v] = uf.Find(v)].push_back(v);
    if (members.size() <= 1) break;
    int largest = members.begin()->first;
    for (const auto& [r, m] : members) {
      if (m.size() > members[largest].size()) largest = r;
    }
    std::vector<Edge> round;
    for (const auto& [r, m] : members) {
      if (r == largest) continue;
      const auto [p, q] = NearestOutside(space, tree, m, root, r);
      if (p >= 0) round.push_back({p, q, length(p, q)});
    }
    if (round.empty()) throw std::logic_error("connectivity repair found no edge between components");
    for (const Edge& e : round) {
      if (uf.Unite(e.a, e.b)) added.push_back(e);
    }
  }
  std::vector<Edge> edges = EdgesOf(g);
  edges.insert(edges.end(), added.begin(), added.end());
  NeighbourGraph joined = ToCsr(n, edges);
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

// Rows processed between progress reports and cancellation checks.
constexpr int kBlock = 8192;

template <class Fn>
void ParallelRows(int n, Reporter& reporter, double from, double to, const std::string& what,
                  Fn&& fn) {
  for (int begin = 0; begin < n; begin += kBlock) {
    if (reporter.Cancelled()) throw Cancelled();
    reporter.Progress(from + (to - from) * begin / std::max(n, 1), what);
    const int end = std::min(n, begin + kBlock);
    tbb::parallel_for(tbb::blocked_range<int>(begin, end, 64), [&](const tbb::blocked_range<int>& r) {
      for (int i = r.begin(); i != r.end(); ++i) fn(i);
    });
  }
}

// Session-start rows whose window is cut short are examined exhaustively
// when there are at most this many of them (always with st_exact).
constexpr int kHeadRowsAlwaysExamined = 128;

}  // namespace

bool NeighboursOptions::Check(std::string* error) const {
  auto fail = [error](const std::string& message) {
    if (error) *error = message;
    return false;
  };
  if (k < 1) return fail("neighbours.k = " + std::to_string(k) + ": must be >= 1");
  if (!(epsilon >= 0)) return fail("neighbours.epsilon = " + std::to_string(epsilon) + ": must be >= 0");
  if (connect != "connect" && connect != "largest" && connect != "error") {
    return fail("neighbours.connect = '" + connect + "': must be connect, largest or error");
  }
  if (st_K < 1) return fail("neighbours.st_K = " + std::to_string(st_K) + ": must be >= 1");
  if (st_window < 1) return fail("neighbours.st_window = " + std::to_string(st_window) + ": must be >= 1");
  if (st_trivial_window < 0) {
    return fail("neighbours.st_trivial_window = " + std::to_string(st_trivial_window) + ": must be >= 0");
  }
  if (!(st_c_ctn > 0)) return fail("neighbours.st_c_ctn = " + std::to_string(st_c_ctn) + ": must be > 0");
  if (!(st_c_atn > 0)) return fail("neighbours.st_c_atn = " + std::to_string(st_c_atn) + ": must be > 0");
  if (st_candidates < 0) {
    return fail("neighbours.st_candidates = " + std::to_string(st_candidates) + ": must be >= 0");
  }
  return true;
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
          .Int("st_candidates", &O::st_candidates, 0, 100000,
               "k-d tree candidates per point before exact windowed distances; 0: automatic")
          .Bool("st_exact", &O::st_exact,
                "grow candidate lists until every correspondence is provably the nearest");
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

  std::vector<std::vector<std::pair<int, double>>> found(n);
  if (options.epsilon > 0) {
    const double r2 = options.epsilon * options.epsilon;
    ParallelRows(n, reporter, 0.05, 0.8, "isomap: epsilon-ball search", [&](int i) {
      std::vector<std::pair<std::uint32_t, double>> hits;
      tree->radiusSearch(space.row(i).data(), r2, hits, nanoflann::SearchParams(32, 0, false));
      for (const auto& [j, d2] : hits) {
        if (static_cast<int>(j) > i) found[i].push_back({static_cast<int>(j), std::sqrt(d2)});
      }
    });
  } else {
    const std::size_t want = std::min<std::size_t>(options.k + 1, n);
    ParallelRows(n, reporter, 0.05, 0.8, "isomap: k-NN search", [&](int i) {
      std::vector<std::uint32_t> idx(want);
      std::vector<double> d2(want);
      const auto got = tree->knnSearch(space.row(i).data(), want, idx.data(), d2.data());
      for (std::size_t t = 0; t < got && static_cast<int>(found[i].size()) < options.k; ++t) {
        if (static_cast<int>(idx[t]) != i) found[i].push_back({static_cast<int>(idx[t]), std::sqrt(d2[t])});
      }
    });
  }
  std::vector<Edge> edges;
  for (int i = 0; i < n; ++i) {
    for (const auto& [j, d] : found[i]) edges.push_back({i, j, d});
  }
  found.clear();
  NeighbourGraph g = ToCsr(n, edges);
  reporter.Progress(0.85, "isomap: connectivity");
  ApplyConnectivity(
      g, space, *tree, [&space](int a, int b) { return (space.row(a) - space.row(b)).norm(); },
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

namespace {

// What ST-Isomap chose for one point.
struct StChoice {
  std::vector<std::pair<int, double>> picks;    // correspondences, in pick order
  std::vector<std::pair<int, double>> spatial;  // k nearest by windowed distance
  bool certified = false;
};

// nanoflann result set: the `capacity` nearest rows outside the excluded
// interval [lo, hi] (a point's own trivial window, masked anyway), sorted.
class KnnOutside {
 public:
  KnnOutside(std::size_t capacity, int lo, int hi) : capacity_(capacity), lo_(lo), hi_(hi) {
    rows_.reserve(capacity);
    dist2_.reserve(capacity);
  }
  std::size_t size() const { return rows_.size(); }
  bool full() const { return rows_.size() == capacity_; }
  double worstDist() const {
    return full() ? dist2_.back() : std::numeric_limits<double>::max();
  }
  bool addPoint(double dist2, std::uint32_t row) {
    if (static_cast<int>(row) >= lo_ && static_cast<int>(row) <= hi_) return true;
    if (full() && dist2 >= dist2_.back()) return true;
    const auto at = std::upper_bound(dist2_.begin(), dist2_.end(), dist2) - dist2_.begin();
    if (full()) {
      rows_.pop_back();
      dist2_.pop_back();
    }
    rows_.insert(rows_.begin() + at, row);
    dist2_.insert(dist2_.begin() + at, dist2);
    return true;
  }
  const std::vector<std::uint32_t>& rows() const { return rows_; }
  const std::vector<double>& dist2() const { return dist2_; }

 private:
  std::size_t capacity_;
  int lo_, hi_;
  std::vector<std::uint32_t> rows_;
  std::vector<double> dist2_;
};

class StSearch {
 public:
  StSearch(const Eigen::MatrixXd& points, const std::vector<int>& offsets,
           const NeighboursOptions& options)
      : x_(points), options_(options), n_(static_cast<int>(points.rows())) {
    const int c = static_cast<int>(points.cols());
    const int w = options.st_window;
    start_.resize(n_);
    end_.resize(n_);
    for (std::size_t s = 0; s + 1 < offsets.size(); ++s) {
      for (int r = offsets[s]; r < offsets[s + 1]; ++r) {
        start_[r] = offsets[s];
        end_[r] = offsets[s + 1];
        if (r - offsets[s] < w - 1) heads_.push_back(r);
      }
    }
    // z_i = [x_i, x_{i-1}, ..., x_{i-w+1}] / sqrt(w), the session's first
    // sample standing in before its start.
    stacked_.resize(n_, static_cast<Eigen::Index>(w) * c);
    const double scale = 1.0 / std::sqrt(static_cast<double>(w));
    for (int r = 0; r < n_; ++r) {
      for (int l = 0; l < w; ++l) {
        stacked_.row(r).segment(static_cast<Eigen::Index>(l) * c, c) =
            x_.row(std::max(r - l, start_[r])) * scale;
      }
    }
    cloud_ = std::make_unique<RowCloud>(stacked_);
    tree_ = MakeTree(*cloud_, static_cast<int>(stacked_.cols()));
    examine_heads_ = options.st_exact || static_cast<int>(heads_.size()) <= kHeadRowsAlwaysExamined;
    // Each pick masks up to 2 tvwin + 1 rows of its session, of which about
    // a quarter lie ahead of the next session's nearest row in the list.
    const int automatic = (options.st_K - 1) * (options.st_trivial_window + 1) / 2 + 16;
    pick_candidates_ = std::max(1, options.st_candidates > 0 ? options.st_candidates : automatic);
    spatial_candidates_ = 2 * options.k + 8;
  }

  const RowMatrix& stacked() const { return stacked_; }
  const KdTree& tree() const { return *tree_; }
  int initial_candidates() const { return pick_candidates_; }
  bool examine_heads() const { return examine_heads_; }

  double Distance(int i, int j) const {
    const int m = std::min({options_.st_window, i - start_[i] + 1, j - start_[j] + 1});
    double sum = 0;
    for (int l = 0; l < m; ++l) sum += (x_.row(i - l) - x_.row(j - l)).norm();
    return sum / m;
  }

  // The choice for point i, retrying with lists twice as long while it is
  // incomplete (or, with st_exact, uncertified). `retries` counts them.
  StChoice Choose(int i, int* retries) const {
    for (int scale = 1;; scale *= 2) {
      bool complete = false, exhaustive = false;
      StChoice choice = ChooseAmong(i, scale, &complete, &exhaustive);
      if (exhaustive || (complete && (choice.certified || !options_.st_exact))) return choice;
      ++*retries;
    }
  }

 private:
  bool IsHead(int r) const { return r - start_[r] < options_.st_window - 1; }

  StChoice ChooseAmong(int i, int scale, bool* complete, bool* exhaustive) const {
    const int wanted = options_.st_K - 1;
    const bool spatial = options_.st_spatial_edges;
    const int tv = options_.st_trivial_window;
    const int own_lo = std::max(start_[i], i - tv), own_hi = std::min(end_[i] - 1, i + tv);
    const int outside_own = n_ - (own_hi - own_lo + 1);
    const double inv_sqrt_w = 1.0 / std::sqrt(static_cast<double>(options_.st_window));
    const long pick_list = static_cast<long>(pick_candidates_) * scale;
    const long spatial_list = static_cast<long>(spatial_candidates_) * scale;

    std::vector<std::pair<double, int>> scored;  // (windowed distance, row)
    double pick_bound = std::numeric_limits<double>::infinity();
    double spatial_bound = std::numeric_limits<double>::infinity();
    *exhaustive = (IsHead(i) && examine_heads_) || (wanted > 0 && pick_list >= outside_own) ||
                  (spatial && spatial_list >= n_ - 1);
    if (*exhaustive) {
      scored.reserve(n_ - 1);
      for (int j = 0; j < n_; ++j) {
        if (j != i) scored.push_back({Distance(i, j), j});
      }
    } else {
      std::vector<int> rows;
      if (wanted > 0) {
        // Rows of the own trivial window are masked: leave them out of the
        // list so that it holds only rows that can be picked.
        KnnOutside result(static_cast<std::size_t>(pick_list), own_lo, own_hi);
        tree_->findNeighbors(result, stacked_.row(i).data(), nanoflann::SearchParams());
        rows.insert(rows.end(), result.rows().begin(), result.rows().end());
        if (result.full()) pick_bound = std::sqrt(result.dist2().back()) * inv_sqrt_w;
      }
      if (spatial) {
        KnnOutside result(static_cast<std::size_t>(spatial_list) + 1, i, i);
        tree_->findNeighbors(result, stacked_.row(i).data(), nanoflann::SearchParams());
        rows.insert(rows.end(), result.rows().begin(), result.rows().end());
        if (result.full()) spatial_bound = std::sqrt(result.dist2().back()) * inv_sqrt_w;
      }
      if (examine_heads_) rows.insert(rows.end(), heads_.begin(), heads_.end());
      std::sort(rows.begin(), rows.end());
      rows.erase(std::unique(rows.begin(), rows.end()), rows.end());
      scored.reserve(rows.size());
      for (int j : rows) {
        if (j != i) scored.push_back({Distance(i, j), j});
      }
    }
    std::sort(scored.begin(), scored.end());

    StChoice choice;
    // Masked rows: a union of intervals [lo, hi] of stacked rows.
    std::vector<std::pair<int, int>> masked{{own_lo, own_hi}};
    for (const auto& [d, j] : scored) {
      if (static_cast<int>(choice.picks.size()) >= wanted) break;
      const bool is_masked = std::any_of(masked.begin(), masked.end(),
                                         [j](const auto& m) { return m.first <= j && j <= m.second; });
      if (is_masked) continue;
      choice.picks.push_back({j, d});
      masked.push_back({std::max(start_[j], j - tv), std::min(end_[j] - 1, j + tv)});
    }
    if (spatial) {
      for (std::size_t t = 0; t < scored.size() && static_cast<int>(t) < options_.k; ++t) {
        choice.spatial.push_back({scored[t].second, scored[t].first});
      }
    }
    // Complete: K-1 picks, or every row that could be picked was listed.
    *complete = *exhaustive || static_cast<int>(choice.picks.size()) >= wanted ||
                pick_bound == std::numeric_limits<double>::infinity();
    if (*exhaustive) {
      choice.certified = true;
      return choice;
    }
    // A row outside a list has D >= its bound (R / sqrt(w) <= D), except a
    // session-start row, which is covered only when examined explicitly.
    bool ok = *complete && !IsHead(i) && examine_heads_;
    for (const auto& p : choice.picks) ok = ok && p.second < pick_bound;
    for (const auto& p : choice.spatial) ok = ok && p.second < spatial_bound;
    choice.certified = ok;
    return choice;
  }

  const Eigen::MatrixXd& x_;
  const NeighboursOptions& options_;
  int n_;
  std::vector<int> start_, end_, heads_;
  RowMatrix stacked_;
  std::unique_ptr<RowCloud> cloud_;
  std::unique_ptr<KdTree> tree_;
  bool examine_heads_ = false;
  int pick_candidates_ = 1;
  int spatial_candidates_ = 1;
};

}  // namespace

NeighbourGraph BuildStGraph(const Eigen::MatrixXd& points, const std::vector<int>& session_offsets,
                            const NeighboursOptions& options, Reporter& reporter) {
  const int n = static_cast<int>(points.rows());
  if (session_offsets.empty() || session_offsets.front() != 0 || session_offsets.back() != n) {
    throw std::logic_error("BuildStGraph: session offsets do not cover the points");
  }
  StSearch search(points, session_offsets, options);
  reporter.Progress(0.05, "stisomap: k-d tree over window-stacked samples built");

  std::vector<StChoice> choices(n);
  std::vector<int> retries(n, 0);
  ParallelRows(n, reporter, 0.05, 0.8, "stisomap: spatio-temporal correspondences",
               [&](int i) { choices[i] = search.Choose(i, &retries[i]); });

  std::vector<Edge> edges;
  NeighbourGraph g;
  int certified = 0;
  for (std::size_t s = 0; s + 1 < session_offsets.size(); ++s) {
    for (int i = session_offsets[s]; i + 1 < session_offsets[s + 1]; ++i) {
      edges.push_back({i, i + 1, search.Distance(i, i + 1) / options.st_c_atn});
    }
  }
  std::vector<std::array<std::int64_t, 2>> correspondences;
  for (int i = 0; i < n; ++i) {
    for (const auto& [j, d] : choices[i].picks) {
      edges.push_back({i, j, d / options.st_c_ctn});
      correspondences.push_back({i, j});
    }
    for (const auto& [j, d] : choices[i].spatial) edges.push_back({i, j, d});
    certified += choices[i].certified;
  }
  choices.clear();
  g = ToCsr(n, edges);
  g.correspondences = std::move(correspondences);
  reporter.Progress(0.85, "stisomap: connectivity");
  ApplyConnectivity(
      g, search.stacked(), search.tree(), [&search](int a, int b) { return search.Distance(a, b); },
      "stisomap", options.connect, reporter);
  g.connectivity["st_candidates"] = search.initial_candidates();
  g.connectivity["st_retries"] = std::accumulate(retries.begin(), retries.end(), 0);
  g.connectivity["st_certified"] = n > 0 ? static_cast<double>(certified) / n : 1.0;
  g.connectivity["st_session_starts_examined"] = search.examine_heads();
  return g;
}

Graphs BuildGraphs(const Trajectories& trajectories, const NeighboursOptions& options,
                   Reporter& reporter) {
  std::string error;
  if (!options.Check(&error)) throw InputError("neighbours parameters", error);
  const Eigen::MatrixXd points = NeighbourSpace(trajectories, options);
  if (points.rows() < 2) {
    throw InputError("neighbours", "needs at least 2 samples, the trajectories hold " +
                                       std::to_string(points.rows()));
  }
  Graphs graphs;
  graphs.methods["isomap"] = BuildSpatialGraph(points, options, reporter);
  graphs.methods["stisomap"] = BuildStGraph(points, trajectories.SessionOffsets(), options, reporter);
  reporter.Progress(1.0, "neighbours done");

  std::ostringstream summary;
  bool first = true;
  for (const auto& [method, g] : graphs.methods) {
    summary << (first ? "" : "; ") << method << ": " << WithThousands(g.vertices()) << " points, "
            << WithThousands(g.edges() / 2) << " edges";
    if (method == "stisomap") summary << ", " << WithThousands(g.correspondences.size()) << " correspondences";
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
    first = false;
  }
  graphs.summary = summary.str();
  reporter.Info(graphs.summary);
  return graphs;
}

}  // namespace demoplan
