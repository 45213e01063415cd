#ifndef DEMOPLAN_STAGES_NEIGHBOURS_WINDOW_TREE_H_
#define DEMOPLAN_STAGES_NEIGHBOURS_WINDOW_TREE_H_

#include <algorithm>
#include <cstdint>
#include <tuple>
#include <utility>
#include <vector>

#include <Eigen/Core>

namespace demoplan {

// Exact nearest-neighbour search under ST-Isomap's windowed distance
// (Jenkins & Mataric 2004; docs/design.md §3.2):
//
//   D(i, j) = 1/m sum_{l < m} |x_{i-l} - x_{j-l}|,  m = min(w, m_i, m_j),
//
// m_r = min(w, samples of r's session up to r), so a window never crosses a
// session start. With w = 1 it is the Euclidean distance.
//
// A k-d tree over the rows with two lower bounds of D:
//  - the window mean: |mean_l x_{i-l} - mean_l x_{j-l}| <= D(i, j) (the norm
//    of a mean is at most the mean of the norms), when both windows hold w
//    samples. On demonstrations, whose windows run alongside one another, it
//    is nearly D itself; the tree is split on the means (7-D for 7 joints).
//  - per lag, where a window is cut short by its session start: the distance
//    from the query's sample x_{i-l} to the box of the node's samples
//    x_{j-l}, averaged over the window lengths the node's rows allow (a
//    session's first sample stands in before its start; those lags never
//    enter a distance).
// Rows with cut windows form a subtree of their own under the root, so the
// mean bound holds everywhere else.
// nanoflann's trees prune only with metrics that add up per coordinate;
// these bounds do not, so the tree is our own.
//
// The per-lag bound and the distance are evaluated with the same operations
// in the same order (a box gap is never larger than the coordinate
// difference it bounds, and correctly rounded arithmetic is monotone); the
// mean bound, computed from rounded means, is lowered by a margin far
// larger than its rounding. Neither ever exceeds the computed distance, so
// searches are exact to the last bit, and ties go to the lower row.
// The samples and sessions the windowed distance is taken over.
class WindowedRows {
 public:
  // points: one sample per row, sessions as Trajectories::SessionOffsets.
  WindowedRows(const Eigen::MatrixXd& points, const std::vector<int>& session_offsets, int window);

  int size() const { return n_; }
  int channels() const { return c_; }
  int window() const { return w_; }
  int session_start(int r) const { return start_[r]; }
  int session_end(int r) const { return end_[r]; }
  // m_r = min(w, samples of r's session up to r).
  int WindowOf(int r) const { return std::min(w_, r - start_[r] + 1); }
  // Sample r - lag, or the session's first sample before its start.
  double Coordinate(int r, int lag, int channel) const {
    return x_[static_cast<std::size_t>(std::max(r - lag, start_[r])) * c_ + channel];
  }
  const double* Sample(int r) const { return x_.data() + static_cast<std::size_t>(r) * c_; }

  // D(i, j) as above: per lag the channels summed in order, then the lags.
  double Distance(int i, int j) const;

 private:
  int n_ = 0, c_ = 0, w_ = 1;
  std::vector<double> x_;  // row-major samples
  std::vector<int> start_, end_;
};

class WindowTree {
 public:
  // Keeps a reference to rows.
  explicit WindowTree(const WindowedRows& rows);

  const WindowedRows& rows() const { return rows_; }

  // Per-thread working memory of the searches.
  struct Scratch {
    std::vector<std::pair<double, int>> nodes;  // min-heap of (bound, node)
    // Min-heap of (key, exact, row): a bound (exact = 0) or the distance
    // (exact = 1). At equal keys a bound comes first: it may hide an
    // equally near row.
    std::vector<std::tuple<double, int, int>> points;
    std::vector<double> query;  // the query's lag blocks, then its window mean
    std::vector<int> stack;      // nodes still to open (Within)
    std::int64_t evaluated = 0;  // distances computed by the last search
  };

  // The rows j != i, except those in [skip_lo, skip_hi], in increasing
  // (D(i, j), j) order:
  //
  //   WindowTree::Stream s(tree, scratch, i, lo, hi);
  //   for (int j; double d; s.Next(&j, &d);) ...
  //
  // With a budget >= 0, no more than about that many distances are computed;
  // once it is spent the stream continues over the rows already seen (by
  // their distance) and is no longer exact: budget_spent() says so.
  class Stream {
   public:
    Stream(const WindowTree& tree, Scratch& scratch, int query, int skip_lo, int skip_hi,
           std::int64_t budget = -1);
    bool Next(int* row, double* distance);
    bool budget_spent() const { return spent_; }

   private:
    const WindowTree& tree_;
    Scratch& s_;
    int query_, skip_lo_, skip_hi_, m_query_;
    std::int64_t budget_;
    bool spent_ = false;
  };

  // Every row j != i outside [skip_lo, skip_hi] with D(i, j) <= tau in the
  // subtree `root`, as (distance, row), appended to `out`.
  void Within(int i, double tau, int skip_lo, int skip_hi, int root, Scratch& scratch,
              std::vector<std::pair<double, int>>& out) const;
  // The subtree of the rows whose window is cut short by their session
  // start; -1 when there are none (or only those).
  int short_windows_root() const { return short_root_; }
  // The mean of row r's window (rows with full windows only).
  const double* WindowMean(int r) const { return means_.data() + static_cast<std::size_t>(position_[r]) * c_; }
  // How far below the true mean bound its rounded value may be taken.
  double mean_margin() const { return mean_margin_; }

  // Labels of the tree nodes for a labelling of the rows: a node's label is
  // that of its rows when they all share one, else -1.
  std::vector<int> NodeLabels(const std::vector<int>& row_label) const;

  // The nearest row j (lowest on ties) with row_label[j] != row_label[i] and
  // D(i, j) < bound; {-1, bound} when there is none. node_label from
  // NodeLabels(row_label).
  std::pair<int, double> NearestWithOtherLabel(int i, const std::vector<int>& row_label,
                                               const std::vector<int>& node_label, double bound,
                                               Scratch& scratch) const;

 private:
  struct Node {
    int begin = 0, end = 0;  // rows order_[begin .. end)
    int left = -1, right = -1;
    int min_m = 0;           // smallest window length of its rows
  };
  static constexpr int kLeafRows = 16;
  // Lag blocks kept in the node boxes; a longer window is bounded by its
  // first kBoxLags lags only (still a lower bound, a looser one).
  static constexpr int kBoxLags = 16;

  static int CountNodes(int rows);
  void Build(int node, int begin, int end);
  void LoadQuery(int i, Scratch& s) const;
  // The lower bound of D from the query to every row of the node.
  double Bound(int node, const double* query, int m_query) const;
  // The mean bound to the row at tree position t (both windows full).
  double MeanBound(const double* query_mean, int t) const;
  // D(query row, row at tree position t), the query's lag blocks loaded.
  double LeafDistance(int query, const double* blocks, int m_query, int t) const;

  const WindowedRows& rows_;
  int n_ = 0, c_ = 0, w_ = 1, box_lags_ = 1, box_dims_ = 0;
  // The mean bound is lowered by this: many times the rounding of window
  // means of samples as large as the largest.
  double mean_margin_ = 0;
  int short_root_ = -1;
  std::vector<int> order_;     // tree position -> row
  std::vector<int> position_;  // row -> tree position
  // With w <= kBoxLags: every row's lag blocks in tree order, so that a
  // leaf's rows are read from one contiguous block.
  std::vector<double> stacked_;
  std::vector<double> means_;  // window means in tree order (full windows)
  std::vector<Node> nodes_;
  std::vector<double> lo_, hi_;    // per-lag boxes, box_dims_ per node
  std::vector<double> mlo_, mhi_;  // boxes of the window means, c_ per node
};

}  // namespace demoplan

#endif  // DEMOPLAN_STAGES_NEIGHBOURS_WINDOW_TREE_H_
