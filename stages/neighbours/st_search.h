#ifndef DEMOPLAN_STAGES_NEIGHBOURS_ST_SEARCH_H_
#define DEMOPLAN_STAGES_NEIGHBOURS_ST_SEARCH_H_

#include <algorithm>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "common/error.h"
#include "common/reporter.h"
#include "stages/neighbours/neighbours.h"
#include "stages/neighbours/window_tree.h"

namespace demoplan {

// fn(k) for k in [0, count), in parallel within blocks of `block`; progress
// from `from` to `to` and a cancellation check between blocks.
template <class Fn>
void InBlocks(int count, int block, Reporter& reporter, double from, double to,
              const std::string& what, Fn&& fn, int grain = 1) {
  for (int begin = 0; begin < count; begin += block) {
    if (reporter.Cancelled()) throw Cancelled();
    reporter.Progress(from + (to - from) * begin / std::max(count, 1), what);
    const int end = std::min(count, begin + block);
    tbb::parallel_for(tbb::blocked_range<int>(begin, end, grain), [&](const tbb::blocked_range<int>& r) {
      for (int k = r.begin(); k != r.end(); ++k) fn(k);
    });
  }
}

// What ST-Isomap chose for one point.
struct StChoice {
  std::vector<std::pair<int, double>> picks;    // correspondences, in pick order
  std::vector<std::pair<int, double>> spatial;  // k nearest by windowed distance
  bool certified = true;
  std::int64_t evaluated = 0;  // windowed distances computed
};

// How the choices were found.
struct StSearchStats {
  std::int64_t evaluated = 0;     // windowed distances computed, all points
  std::int64_t uncertified = 0;   // approximate mode: choices not proven
};

// Jenkins & Mataric's choice for every row of `rows`: K-1 non-trivial
// correspondences (and, with st_spatial_edges, the k nearest rows), as
// docs/design.md §3.2 defines them; ties go to the lower row.
//
// Exact mode. The windowed distance is a mean over lags of Euclidean
// distances of aligned samples, so the distance between two full windows'
// means is at most D(i, j) (the norm of a mean is at most the mean of the
// norms): every row within tau of i is found by a radius search over the
// window means (nanoflann), plus the few rows whose window is cut short
// (the WindowTree's subtree of them). Walking those rows in increasing
// distance gives the definition's choice as soon as the walk completes
// within tau, since it then saw the whole sorted prefix the exhaustive walk
// sees. Points of a session are taken in order and tau comes from the
// predecessor's choice: the rows after its correspondences are nearly
// always the point's own, so tau is nearly always just the radius needed.
// A point whose walk does not complete within tau, whose radius holds too
// many rows, or whose window is cut short is searched through the
// WindowTree instead, which streams rows in increasing distance directly.
//
// Approximate mode (st_exact = false): every point through the WindowTree
// with a budget of distances; choices found after the budget ran out are
// counted as uncertified.
//
// Parallel over pieces of sessions; the result does not depend on the
// thread count or on the search's radii, only on the definition.
std::vector<StChoice> ChooseStCorrespondences(const WindowedRows& rows,
                                              const NeighboursOptions& options,
                                              std::int64_t budget, Reporter& reporter,
                                              StSearchStats* stats);

}  // namespace demoplan

#endif  // DEMOPLAN_STAGES_NEIGHBOURS_ST_SEARCH_H_
