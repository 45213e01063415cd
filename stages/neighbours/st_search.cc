#include "stages/neighbours/st_search.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <string>

#include <nanoflann.hpp>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include "common/error.h"

namespace demoplan {
namespace {

// Rows per piece of a session searched in order by one thread.
constexpr int kPieceRows = 512;

// The definition's walk over rows in increasing (distance, row) order:
// each row not masked becomes a pick and masks its own +-tvwin samples; the
// first k rows are the spatial neighbours. Feed rows with Offer until
// Done().
class StWalk {
 public:
  StWalk(const WindowedRows& rows, const NeighboursOptions& o, int i, StChoice* choice)
      : rows_(rows), tv_(o.st_trivial_window), wanted_(o.st_K - 1),
        spatial_(o.st_spatial_edges ? o.k : 0), choice_(choice) {
    masked_.push_back({std::max(rows.session_start(i), i - tv_), std::min(rows.session_end(i) - 1, i + tv_)});
  }
  bool Done() const {
    return static_cast<int>(choice_->picks.size()) >= wanted_ &&
           static_cast<int>(choice_->spatial.size()) >= spatial_;
  }
  void Offer(int j, double d) {
    if (static_cast<int>(choice_->spatial.size()) < spatial_) choice_->spatial.push_back({j, d});
    if (static_cast<int>(choice_->picks.size()) >= wanted_) return;
    for (const auto& [lo, hi] : masked_) {
      if (lo <= j && j <= hi) return;
    }
    choice_->picks.push_back({j, d});
    masked_.push_back({std::max(rows_.session_start(j), j - tv_), std::min(rows_.session_end(j) - 1, j + tv_)});
  }
  int own_lo() const { return masked_.front().first; }
  int own_hi() const { return masked_.front().second; }

 private:
  const WindowedRows& rows_;
  int tv_, wanted_, spatial_;
  StChoice* choice_;
  std::vector<std::pair<int, int>> masked_;
};

// Through the WindowTree: rows streamed in increasing distance.
StChoice ChooseByTree(const WindowTree& tree, const NeighboursOptions& o, std::int64_t budget,
                      WindowTree::Scratch& scratch, int i) {
  StChoice choice;
  StWalk walk(tree.rows(), o, i, &choice);
  if (walk.Done()) return choice;
  // Without spatial edges the own window is never needed: leave it out.
  const bool spatial = o.st_spatial_edges;
  WindowTree::Stream stream(tree, scratch, i, spatial ? i : walk.own_lo(), spatial ? i : walk.own_hi(),
                            budget);
  int j = 0;
  double d = 0;
  while (!walk.Done() && stream.Next(&j, &d)) walk.Offer(j, d);
  choice.certified = !stream.budget_spent();
  choice.evaluated = scratch.evaluated;
  return choice;
}

// nanoflann's view of the window means of the rows with full windows, in
// one row-major block.
class MeanCloud {
 public:
  MeanCloud(const WindowTree& tree, const std::vector<int>& rows) : c_(tree.rows().channels()) {
    means_.resize(rows.size() * c_);
    for (std::size_t k = 0; k < rows.size(); ++k) {
      std::copy_n(tree.WindowMean(rows[k]), c_, means_.data() + k * c_);
    }
  }
  std::size_t kdtree_get_point_count() const { return means_.size() / std::max<std::size_t>(c_, 1); }
  double kdtree_get_pt(std::size_t i, std::size_t d) const { return means_[i * c_ + d]; }
  template <class BBox>
  bool kdtree_get_bbox(BBox&) const {
    return false;
  }

 private:
  std::size_t c_;
  std::vector<double> means_;
};

using MeanTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, MeanCloud>,
                                                      MeanCloud, -1, std::uint32_t>;

// The exact search by radius for points with full windows. Every row j
// with D(i, j) <= tau has its window mean within tau of i's (the norm of a
// mean is at most the mean of the norms) when its window is full: those come
// from a radius search over the window means (nanoflann); the few rows
// whose window is cut short come from the WindowTree's subtree of them.
// The rows within tau, walked in increasing distance, give the definition's
// choice once the walk completes within tau: it then saw the same sorted
// prefix an exhaustive walk sees; otherwise the WindowTree's stream decides.
// Points of a session are taken in order, tau from the predecessor's choice
// (Guess), since correspondences move along with the point.
class MeanSearch {
 public:
  MeanSearch(const WindowTree& tree, const NeighboursOptions& o)
      : tree_(tree), o_(o), full_(FullWindows(tree.rows())), cloud_(tree, full_),
        index_(tree.rows().channels(), cloud_, nanoflann::KDTreeSingleIndexAdaptorParams(10)) {
  }

  struct Scratch {
    WindowTree::Scratch tree;
    std::vector<std::pair<std::uint32_t, double>> hits;
    std::vector<std::pair<double, int>> found;
  };

  // Rows [begin, end) of one session, in order, each searched within the
  // radius its predecessor's choice suggests (Guess).
  void ChoosePiece(int begin, int end, Scratch& s, std::vector<StChoice>& out) const {
    const WindowedRows& rows = tree_.rows();
    for (int i = begin; i < end; ++i) {
      const double tau = i > begin ? Guess(i, out[i - 1]) : -1;
      if (rows.WindowOf(i) == rows.window() && tau >= 0 && Choose(i, tau, s, &out[i])) {
      } else {
        out[i] = ChooseByTree(tree_, o_, -1, s.tree, i);
      }
    }
  }

  // The radius i's search starts from. Correspondences move along with the
  // point: the rows after its predecessor's choices are usually its own, so
  // the farthest of them is usually just the radius it needs (the walk
  // completes within it). A choice at its session's end, or one that would
  // land on i itself, has no successor: then the predecessor's farthest
  // choice with some room.
  double Guess(int i, const StChoice& before) const {
    const WindowedRows& rows = tree_.rows();
    double tau = 0;
    bool shifted = true;
    const auto take = [&](int j) {
      if (j + 1 >= rows.session_end(j) || j + 1 == i) {
        shifted = false;
      } else {
        tau = std::max(tau, rows.Distance(i, j + 1));
      }
    };
    for (const auto& p : before.picks) take(p.first);
    for (const auto& p : before.spatial) take(p.first);
    return shifted ? tau : kRadiusGrowth * Reached(before);
  }

 private:
  // The farthest row the walk took.
  static double Reached(const StChoice& c) {
    double d = 0;
    for (const auto& p : c.picks) d = std::max(d, p.second);
    for (const auto& p : c.spatial) d = std::max(d, p.second);
    return d;
  }

  // The choice for i from the rows within tau; false when the walk does not
  // complete within tau or too many rows lie within it (the WindowTree's
  // stream, which needs no radius, then makes the choice: doubling a radius
  // in a dense cluster of 7-D means multiplies the rows in it by 2^7).
  bool Choose(int i, double tau, Scratch& s, StChoice* choice) const {
    const WindowedRows& rows = tree_.rows();
    const bool spatial = o_.st_spatial_edges;
    *choice = StChoice{};
    StWalk walk(rows, o_, i, choice);
    if (walk.Done()) return true;
    // Without spatial edges the own window is never needed: leave it out.
    const int skip_lo = spatial ? i : walk.own_lo(), skip_hi = spatial ? i : walk.own_hi();
    const double radius = tau * (1 + 1e-12) + tree_.mean_margin();
    index_.radiusSearch(tree_.WindowMean(i), radius * radius * (1 + 1e-12), s.hits,
                        nanoflann::SearchParams(32, 0, false));
    if (static_cast<std::int64_t>(s.hits.size()) > kRadiusRowsLimit) return false;
    s.found.clear();
    tree_.Within(i, tau, skip_lo, skip_hi, tree_.short_windows_root(), s.tree, s.found);
    choice->evaluated = s.tree.evaluated;
    for (const auto& hit : s.hits) {
      const int j = full_[hit.first];
      if (j == i || (j >= skip_lo && j <= skip_hi)) continue;
      const double d = rows.Distance(i, j);
      ++choice->evaluated;
      if (d <= tau) s.found.push_back({d, j});
    }
    std::sort(s.found.begin(), s.found.end());
    for (const auto& [d, j] : s.found) {
      if (walk.Done()) break;
      walk.Offer(j, d);
    }
    return walk.Done();
  }

  static std::vector<int> FullWindows(const WindowedRows& rows) {
    std::vector<int> full;
    for (int r = 0; r < rows.size(); ++r) {
      if (rows.WindowOf(r) == rows.window()) full.push_back(r);
    }
    return full;
  }

  // Without shifted choices a point's radius is its predecessor's times
  // this: windows that run alongside move smoothly, and the rows within a
  // radius grow as its seventh power in a dense cluster of 7-D means.
  static constexpr double kRadiusGrowth = 1.05;
  // A point whose radius holds more rows than this is searched through the
  // WindowTree's stream instead.
  static constexpr std::int64_t kRadiusRowsLimit = 300;

  const WindowTree& tree_;
  const NeighboursOptions& o_;
  std::vector<int> full_;  // rows with full windows, the index's points
  MeanCloud cloud_;
  MeanTree index_;
};

}  // namespace

std::vector<StChoice> ChooseStCorrespondences(const WindowedRows& rows,
                                              const NeighboursOptions& options,
                                              std::int64_t budget, Reporter& reporter,
                                              StSearchStats* stats) {
  const int n = rows.size();
  std::vector<StChoice> choices(n);
  const WindowTree tree(rows);
  reporter.Progress(0.05, "stisomap: tree over window-stacked samples built");
  if (options.st_exact) {
    const MeanSearch search(tree, options);
    std::vector<std::pair<int, int>> pieces;
    for (int r = 0; r < n; r = rows.session_end(r)) {
      for (int b = r; b < rows.session_end(r); b += kPieceRows) {
        pieces.push_back({b, std::min(rows.session_end(r), b + kPieceRows)});
      }
    }
    tbb::enumerable_thread_specific<MeanSearch::Scratch> scratch;
    InBlocks(static_cast<int>(pieces.size()), 64, reporter, 0.05, 0.8,
             "stisomap: exact spatio-temporal correspondences", [&](int k) {
               search.ChoosePiece(pieces[k].first, pieces[k].second, scratch.local(), choices);
             });
  } else {
    tbb::enumerable_thread_specific<WindowTree::Scratch> scratch;
    InBlocks(n, 8192, reporter, 0.05, 0.8, "stisomap: approximate spatio-temporal correspondences",
             [&](int i) { choices[i] = ChooseByTree(tree, options, budget, scratch.local(), i); });
  }
  if (stats) {
    *stats = StSearchStats{};
    for (const StChoice& c : choices) {
      stats->evaluated += c.evaluated;
      stats->uncertified += !c.certified;
    }
  }
  return choices;
}

}  // namespace demoplan
