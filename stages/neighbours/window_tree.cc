#include "stages/neighbours/window_tree.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <numeric>
#include <stdexcept>

#include <tbb/parallel_invoke.h>

namespace demoplan {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Subtrees with more rows than this are built in parallel.
constexpr int kParallelBuildRows = 8192;

using Greater = std::greater<std::pair<double, int>>;

void Push(std::vector<std::pair<double, int>>& heap, double key, int id) {
  heap.push_back({key, id});
  std::push_heap(heap.begin(), heap.end(), Greater());
}

std::pair<double, int> Pop(std::vector<std::pair<double, int>>& heap) {
  std::pop_heap(heap.begin(), heap.end(), Greater());
  const auto top = heap.back();
  heap.pop_back();
  return top;
}

}  // namespace

WindowedRows::WindowedRows(const Eigen::MatrixXd& points, const std::vector<int>& session_offsets,
                           int window)
    : n_(static_cast<int>(points.rows())), c_(static_cast<int>(points.cols())), w_(window) {
  if (w_ < 1) throw std::logic_error("WindowedRows: the window must be at least 1");
  if (session_offsets.empty() || session_offsets.front() != 0 || session_offsets.back() != n_) {
    throw std::logic_error("WindowedRows: session offsets do not cover the points");
  }
  x_.resize(static_cast<std::size_t>(n_) * c_);
  for (int r = 0; r < n_; ++r) {
    for (int d = 0; d < c_; ++d) x_[static_cast<std::size_t>(r) * c_ + d] = points(r, d);
  }
  start_.resize(n_);
  end_.resize(n_);
  for (std::size_t s = 0; s + 1 < session_offsets.size(); ++s) {
    for (int r = session_offsets[s]; r < session_offsets[s + 1]; ++r) {
      start_[r] = session_offsets[s];
      end_[r] = session_offsets[s + 1];
    }
  }
}

double WindowedRows::Distance(int i, int j) const {
  const int m = std::min(WindowOf(i), WindowOf(j));
  double sum = 0;
  for (int l = 0; l < m; ++l) {
    const double* a = Sample(i - l);
    const double* b = Sample(j - l);
    double squared = 0;
    for (int d = 0; d < c_; ++d) {
      const double t = a[d] - b[d];
      squared += t * t;
    }
    sum += std::sqrt(squared);
  }
  return sum / m;
}

WindowTree::WindowTree(const WindowedRows& rows)
    : rows_(rows),
      n_(rows.size()),
      c_(rows.channels()),
      w_(rows.window()),
      box_lags_(std::min(rows.window(), kBoxLags)),
      box_dims_(std::min(rows.window(), kBoxLags) * rows.channels()) {
  if (n_ == 0) return;
  // Full windows first, then the rows whose window is cut short.
  for (int r = 0; r < n_; ++r) {
    if (rows_.WindowOf(r) == w_) order_.push_back(r);
  }
  const int full = static_cast<int>(order_.size());
  for (int r = 0; r < n_; ++r) {
    if (rows_.WindowOf(r) < w_) order_.push_back(r);
  }
  double largest = 0;
  for (int r = 0; r < n_; ++r) {
    for (int d = 0; d < c_; ++d) largest = std::max(largest, std::abs(rows_.Sample(r)[d]));
  }
  mean_margin_ = 1e-13 * largest;
  // Window means: the samples added in lag order, then divided.
  std::vector<double> mean_of_row(static_cast<std::size_t>(n_) * c_, 0.0);
  for (int r = 0; r < n_; ++r) {
    for (int d = 0; d < c_; ++d) {
      double sum = 0;
      for (int l = 0; l < w_; ++l) sum += rows_.Coordinate(r, l, d);
      mean_of_row[static_cast<std::size_t>(r) * c_ + d] = sum / w_;
    }
  }
  const int parts = (full > 0) + (full < n_);
  const int nodes = parts == 2 ? 1 + CountNodes(full) + CountNodes(n_ - full) : CountNodes(n_);
  nodes_.resize(nodes);
  lo_.resize(static_cast<std::size_t>(nodes) * box_dims_);
  hi_.resize(static_cast<std::size_t>(nodes) * box_dims_);
  mlo_.resize(static_cast<std::size_t>(nodes) * c_);
  mhi_.resize(static_cast<std::size_t>(nodes) * c_);
  means_.swap(mean_of_row);  // by row while building
  if (parts == 2) {
    const int left = 1, right = 1 + CountNodes(full);
    tbb::parallel_invoke([&] { Build(left, 0, full); }, [&] { Build(right, full, n_); });
    Node& root = nodes_[0];
    root.begin = 0;
    root.end = n_;
    root.left = left;
    root.right = right;
    root.min_m = std::min(nodes_[left].min_m, nodes_[right].min_m);
    for (int k = 0; k < box_dims_; ++k) {
      lo_[k] = std::min(lo_[left * box_dims_ + k], lo_[right * box_dims_ + k]);
      hi_[k] = std::max(hi_[left * box_dims_ + k], hi_[right * box_dims_ + k]);
    }
    // The mean box only bounds full windows: the root's is never used.
    short_root_ = right;
  } else {
    Build(0, 0, n_);
  }
  // Tree order.
  position_.resize(n_);
  for (int t = 0; t < n_; ++t) position_[order_[t]] = t;
  std::vector<double> means(static_cast<std::size_t>(n_) * c_);
  for (int t = 0; t < n_; ++t) {
    std::copy_n(means_.data() + static_cast<std::size_t>(order_[t]) * c_, c_,
                means.data() + static_cast<std::size_t>(t) * c_);
  }
  means_.swap(means);
  if (w_ <= kBoxLags) {
    stacked_.resize(static_cast<std::size_t>(n_) * box_dims_);
    for (int t = 0; t < n_; ++t) {
      double* out = stacked_.data() + static_cast<std::size_t>(t) * box_dims_;
      for (int l = 0; l < w_; ++l) {
        for (int d = 0; d < c_; ++d) out[l * c_ + d] = rows_.Coordinate(order_[t], l, d);
      }
    }
  }
}

// The same operations as WindowedRows::Distance, on copies of the same values.
double WindowTree::LeafDistance(int query, const double* blocks, int m_query, int t) const {
  if (stacked_.empty()) return rows_.Distance(query, order_[t]);
  const int m = std::min(m_query, rows_.WindowOf(order_[t]));
  const double* b = stacked_.data() + static_cast<std::size_t>(t) * box_dims_;
  double sum = 0;
  for (int l = 0; l < m; ++l) {
    double squared = 0;
    for (int d = 0; d < c_; ++d) {
      const double diff = blocks[l * c_ + d] - b[l * c_ + d];
      squared += diff * diff;
    }
    sum += std::sqrt(squared);
  }
  return sum / m;
}

double WindowTree::MeanBound(const double* query_mean, int t) const {
  const double* b = means_.data() + static_cast<std::size_t>(t) * c_;
  double squared = 0;
  for (int d = 0; d < c_; ++d) {
    const double diff = query_mean[d] - b[d];
    squared += diff * diff;
  }
  return std::max(0.0, std::sqrt(squared) * (1 - 1e-12) - mean_margin_);
}

// Every node is split at its middle row, so a subtree's shape depends on its
// row count alone and node numbers (pre-order) are known before the build.
int WindowTree::CountNodes(int rows) {
  if (rows <= kLeafRows) return 1;
  return 1 + CountNodes(rows / 2) + CountNodes(rows - rows / 2);
}

// means_ is indexed by row during the build.
void WindowTree::Build(int node, int begin, int end) {
  Node& nd = nodes_[node];
  nd.begin = begin;
  nd.end = end;
  double* lo = lo_.data() + static_cast<std::size_t>(node) * box_dims_;
  double* hi = hi_.data() + static_cast<std::size_t>(node) * box_dims_;
  double* mlo = mlo_.data() + static_cast<std::size_t>(node) * c_;
  double* mhi = mhi_.data() + static_cast<std::size_t>(node) * c_;
  std::fill(lo, lo + box_dims_, kInf);
  std::fill(hi, hi + box_dims_, -kInf);
  std::fill(mlo, mlo + c_, kInf);
  std::fill(mhi, mhi + c_, -kInf);
  nd.min_m = w_;
  for (int t = begin; t < end; ++t) {
    const int r = order_[t];
    nd.min_m = std::min(nd.min_m, rows_.WindowOf(r));
    for (int l = 0; l < box_lags_; ++l) {
      for (int d = 0; d < c_; ++d) {
        const double v = rows_.Coordinate(r, l, d);
        lo[l * c_ + d] = std::min(lo[l * c_ + d], v);
        hi[l * c_ + d] = std::max(hi[l * c_ + d], v);
      }
    }
    const double* mean = means_.data() + static_cast<std::size_t>(r) * c_;
    for (int d = 0; d < c_; ++d) {
      mlo[d] = std::min(mlo[d], mean[d]);
      mhi[d] = std::max(mhi[d], mean[d]);
    }
  }
  const int rows = end - begin;
  if (rows <= kLeafRows) return;
  // Split on the window mean's widest channel: the mean bound prunes best
  // when the nodes' means are compact.
  int split = 0;
  for (int d = 1; d < c_; ++d) {
    if (mhi[d] - mlo[d] > mhi[split] - mlo[split]) split = d;
  }
  const int mid = begin + rows / 2;
  std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end,
                   [&](int a, int b) {
                     const double va = means_[static_cast<std::size_t>(a) * c_ + split];
                     const double vb = means_[static_cast<std::size_t>(b) * c_ + split];
                     return va < vb || (va == vb && a < b);
                   });
  nd.left = node + 1;
  nd.right = node + 1 + CountNodes(mid - begin);
  const int left = nd.left, right = nd.right;
  if (rows > kParallelBuildRows) {
    tbb::parallel_invoke([&] { Build(left, begin, mid); }, [&] { Build(right, mid, end); });
  } else {
    Build(left, begin, mid);
    Build(right, mid, end);
  }
}

void WindowTree::LoadQuery(int i, Scratch& s) const {
  const int lags = std::min(rows_.WindowOf(i), box_lags_);
  s.query.resize(static_cast<std::size_t>(box_dims_ + c_));
  for (int l = 0; l < lags; ++l) {
    for (int d = 0; d < c_; ++d) s.query[l * c_ + d] = rows_.Coordinate(i, l, d);
  }
  if (rows_.WindowOf(i) == w_) {
    std::copy_n(means_.data() + static_cast<std::size_t>(position_[i]) * c_, c_, s.query.data() + box_dims_);
  }
}

// Per lag: min over the window lengths m the node allows (m = min(m_i, m_j))
// of 1/m sum_{l < m} b_l, b_l the distance from the query's lag block l to
// the node's box of lag l (lags beyond the boxes contribute 0). With full
// windows on both sides the mean bound instead: on demonstrations it is the
// tighter one nearly everywhere, and far cheaper.
double WindowTree::Bound(int node, const double* query, int m_query) const {
  const Node& nd = nodes_[node];
  if (m_query == w_ && nd.min_m == w_) {
    const double* mlo = mlo_.data() + static_cast<std::size_t>(node) * c_;
    const double* mhi = mhi_.data() + static_cast<std::size_t>(node) * c_;
    const double* q = query + box_dims_;
    double squared = 0;
    for (int d = 0; d < c_; ++d) {
      const double gap = std::max({0.0, mlo[d] - q[d], q[d] - mhi[d]});
      squared += gap * gap;
    }
    return std::max(0.0, std::sqrt(squared) * (1 - 1e-12) - mean_margin_);
  }
  const int m_low = std::min(m_query, nd.min_m);
  const int lags = std::min(m_query, box_lags_);
  const double* lo = lo_.data() + static_cast<std::size_t>(node) * box_dims_;
  const double* hi = hi_.data() + static_cast<std::size_t>(node) * box_dims_;
  double sum = 0, best = kInf;
  for (int l = 0; l < lags; ++l) {
    double squared = 0;
    for (int d = 0; d < c_; ++d) {
      const int k = l * c_ + d;
      const double gap = std::max({0.0, lo[k] - query[k], query[k] - hi[k]});
      squared += gap * gap;
    }
    sum += std::sqrt(squared);
    if (l + 1 >= m_low) best = std::min(best, sum / (l + 1));
  }
  if (m_query > lags) best = std::min(best, sum / m_query);
  return best;
}

WindowTree::Stream::Stream(const WindowTree& tree, Scratch& scratch, int query, int skip_lo,
                           int skip_hi, std::int64_t budget)
    : tree_(tree),
      s_(scratch),
      query_(query),
      skip_lo_(skip_lo),
      skip_hi_(skip_hi),
      m_query_(tree.rows_.WindowOf(query)),
      budget_(budget) {
  s_.nodes.clear();
  s_.points.clear();
  s_.evaluated = 0;
  if (tree_.n_ == 0) return;
  tree_.LoadQuery(query, s_);
  Push(s_.nodes, tree_.Bound(0, s_.query.data(), m_query_), 0);
}

bool WindowTree::Stream::Next(int* row, double* distance) {
  using Entry = std::tuple<double, int, int>;
  auto& points = s_.points;
  for (;;) {
    // Take whichever key is smallest; a node first on a tie, as it may hold
    // an equally near lower row.
    const bool node_first =
        !s_.nodes.empty() && (points.empty() || s_.nodes.front().first <= std::get<0>(points.front()));
    if (!node_first) {
      if (points.empty()) return false;
      std::pop_heap(points.begin(), points.end(), std::greater<Entry>());
      const auto [key, exact, r] = points.back();
      points.pop_back();
      if (exact) {
        *row = r;
        *distance = key;
        return true;
      }
      if (budget_ >= 0 && s_.evaluated >= budget_) {
        spent_ = true;
        continue;  // a row seen but not measured: dropped
      }
      ++s_.evaluated;
      points.push_back({tree_.LeafDistance(query_, s_.query.data(), m_query_, tree_.position_[r]), 1, r});
      std::push_heap(points.begin(), points.end(), std::greater<Entry>());
      continue;
    }
    if (budget_ >= 0 && s_.evaluated >= budget_) {
      spent_ = true;
      s_.nodes.clear();
      continue;
    }
    const int node = Pop(s_.nodes).second;
    const Node& nd = tree_.nodes_[node];
    if (nd.left >= 0) {
      Push(s_.nodes, tree_.Bound(nd.left, s_.query.data(), m_query_), nd.left);
      Push(s_.nodes, tree_.Bound(nd.right, s_.query.data(), m_query_), nd.right);
      continue;
    }
    const bool means = m_query_ == tree_.w_ && nd.min_m == tree_.w_;
    for (int t = nd.begin; t < nd.end; ++t) {
      const int r = tree_.order_[t];
      if (r == query_ || (r >= skip_lo_ && r <= skip_hi_)) continue;
      if (means) {
        points.push_back({tree_.MeanBound(s_.query.data() + tree_.box_dims_, t), 0, r});
      } else {
        ++s_.evaluated;
        points.push_back({tree_.LeafDistance(query_, s_.query.data(), m_query_, t), 1, r});
      }
      std::push_heap(points.begin(), points.end(), std::greater<Entry>());
    }
  }
}

void WindowTree::Within(int i, double tau, int skip_lo, int skip_hi, int root, Scratch& s,
                        std::vector<std::pair<double, int>>& out) const {
  s.evaluated = 0;
  if (n_ == 0 || root < 0) return;
  LoadQuery(i, s);
  const int m_query = rows_.WindowOf(i);
  s.stack.assign(1, root);
  while (!s.stack.empty()) {
    const int node = s.stack.back();
    s.stack.pop_back();
    if (Bound(node, s.query.data(), m_query) > tau) continue;
    const Node& nd = nodes_[node];
    if (nd.left >= 0) {
      s.stack.push_back(nd.right);
      s.stack.push_back(nd.left);
      continue;
    }
    for (int t = nd.begin; t < nd.end; ++t) {
      const int r = order_[t];
      if (r == i || (r >= skip_lo && r <= skip_hi)) continue;
      ++s.evaluated;
      const double d = LeafDistance(i, s.query.data(), m_query, t);
      if (d <= tau) out.push_back({d, r});
    }
  }
}

std::vector<int> WindowTree::NodeLabels(const std::vector<int>& row_label) const {
  std::vector<int> label(nodes_.size(), -1);
  // Pre-order numbering: children come after their parent.
  for (int node = static_cast<int>(nodes_.size()) - 1; node >= 0; --node) {
    const Node& nd = nodes_[node];
    if (nd.left < 0) {
      int common = row_label[order_[nd.begin]];
      for (int t = nd.begin + 1; t < nd.end && common >= 0; ++t) {
        if (row_label[order_[t]] != common) common = -1;
      }
      label[node] = common;
    } else {
      label[node] = label[nd.left] == label[nd.right] ? label[nd.left] : -1;
    }
  }
  return label;
}

std::pair<int, double> WindowTree::NearestWithOtherLabel(int i, const std::vector<int>& row_label,
                                                         const std::vector<int>& node_label,
                                                         double bound, Scratch& s) const {
  std::pair<int, double> best{-1, bound};
  if (n_ == 0) return best;
  const int own = row_label[i];
  const int m_query = rows_.WindowOf(i);
  LoadQuery(i, s);
  s.nodes.clear();
  s.evaluated = 0;
  // Open a node, or measure a row, while it may be nearer than the best, or
  // as near and lower.
  auto worth = [&best](double key) { return key < best.second || (best.first >= 0 && key == best.second); };
  if (node_label[0] != own) Push(s.nodes, Bound(0, s.query.data(), m_query), 0);
  while (!s.nodes.empty() && worth(s.nodes.front().first)) {
    const int node = Pop(s.nodes).second;
    const Node& nd = nodes_[node];
    if (nd.left < 0) {
      const bool means = m_query == w_ && nd.min_m == w_;
      for (int t = nd.begin; t < nd.end; ++t) {
        const int r = order_[t];
        if (row_label[r] == own) continue;
        if (means && !worth(MeanBound(s.query.data() + box_dims_, t))) continue;
        const double d = LeafDistance(i, s.query.data(), m_query, t);
        ++s.evaluated;
        if (d < best.second || (best.first >= 0 && d == best.second && r < best.first)) best = {r, d};
      }
      continue;
    }
    for (int child : {nd.left, nd.right}) {
      if (node_label[child] == own) continue;
      const double key = Bound(child, s.query.data(), m_query);
      if (worth(key)) Push(s.nodes, key, child);
    }
  }
  return best;
}

}  // namespace demoplan
