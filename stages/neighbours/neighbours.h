#ifndef DEMOPLAN_STAGES_NEIGHBOURS_NEIGHBOURS_H_
#define DEMOPLAN_STAGES_NEIGHBOURS_NEIGHBOURS_H_

#include <string>
#include <vector>

#include <Eigen/Core>

#include "common/params.h"
#include "common/reporter.h"
#include "schemas/graph.h"
#include "schemas/trajectories.h"

namespace demoplan {

constexpr int kNeighboursStageVersion = 3;

struct NeighboursOptions {
  // Spatial neighbours per point. Larger k connects more of the data but
  // short-circuits the manifold across nearby, unrelated trajectory parts.
  int k = 8;
  // > 0: epsilon-ball graph of this radius (channel units, after
  // standardisation) instead of k-NN.
  double epsilon = 0.0;
  // Divide every channel by its standard deviation (after centring) before
  // any distance is taken; for channels with different units.
  bool standardise = false;
  // What to do when a graph has several components: "connect" (add the
  // shortest edges between components, as scikit-learn does), "largest"
  // (keep the largest component, as Tenenbaum's code does) or "error".
  std::string connect = "connect";

  // ST-Isomap (Jenkins & Mataric 2004). K: each point gets K-1 non-trivial
  // spatio-temporal correspondences.
  int st_K = 4;
  // w: samples in the temporal window of the windowed distance.
  int st_window = 5;
  // tvwin: samples within this many steps (same session) of a point or of
  // a chosen correspondence are trivial matches and masked.
  int st_trivial_window = 15;
  // Correspondence edges are shortened by this factor.
  double st_c_ctn = 100.0;
  // Adjacent temporal neighbour edges are shortened by this factor.
  double st_c_atn = 1.0;
  // Add the k nearest neighbours (by windowed distance) as plain edges too.
  bool st_spatial_edges = false;
  // The correspondences are the exact definition, found by a search that
  // proves each choice (see BuildStGraph). false: the search stops after
  // st_candidates windowed distances per point and takes the nearest rows
  // it has seen; points whose choice it could not prove are counted and the
  // stage's summary says so.
  bool st_exact = true;
  // st_exact = false: windowed distances computed per point before the
  // search stops; 0 chooses (K - 1)(2 tvwin + 1) + 16 (+ 2k with spatial edges).
  int st_candidates = 0;

  bool Check(std::string* error) const;
};

const ParamTable<NeighboursOptions>& NeighboursParams();

// The space distances are taken in: the stacked samples (rows), standardised
// per channel when options.standardise.
Eigen::MatrixXd NeighbourSpace(const Trajectories& trajectories, const NeighboursOptions& options);

// The spatial (Isomap) graph over the rows of `points`: k-NN or epsilon-ball
// through a k-d tree, symmetrised (an edge when either end lists the
// other), Euclidean edge lengths; then the connectivity policy.
NeighbourGraph BuildSpatialGraph(const Eigen::MatrixXd& points, const NeighboursOptions& options,
                                 Reporter& reporter);

// ST-Isomap's windowed distance between stacked rows i and j: the mean of
// |x_{i-l} - x_{j-l}| over l = 0 .. m-1, where m = min(w, samples of i's
// session up to i, samples of j's session up to j): the window never crosses
// a session start. `session_offsets` as Trajectories::SessionOffsets.
double WindowedDistance(const Eigen::MatrixXd& points, const std::vector<int>& session_offsets,
                        int i, int j, int w);

// The ST-Isomap graph over the rows of `points` (sessions as
// `session_offsets`), as docs/design.md §3.2 defines it. Every edge length is
// the windowed distance: adjacent temporal neighbours (i +- 1 in the
// session) divided by c_atn; K-1 non-trivial correspondences per point
// (repeatedly the nearest point not masked, masking its +-tvwin samples in
// its session; the point's own +-tvwin masked from the start) divided by
// c_ctn; optionally the k nearest by windowed distance, unscaled. Then the
// connectivity policy. The chosen correspondences (i picked j, in pick
// order) are stored in `correspondences`.
//
// Search: no N x N matrix. A k-d tree over window-stacked samples with
// lower bounds of the windowed distance (WindowTree) streams each point's
// rows in increasing windowed distance (ties: lower row first), and the
// definition walks that stream until it has K-1 picks (and k spatial
// neighbours): exactly the rows an exhaustive search chooses. Points are
// searched in parallel; the result does not depend on the thread count.
// With st_exact = false a point's search stops after st_candidates distances,
// and connectivity["st_uncertified"] counts the points whose choice was then
// not proven ("st_certified" is the proven fraction).
NeighbourGraph BuildStGraph(const Eigen::MatrixXd& points, const std::vector<int>& session_offsets,
                            const NeighboursOptions& options, Reporter& reporter);

// Components of a graph: the component id of every vertex (0 = largest,
// ids by decreasing size) and the sizes.
struct Components {
  std::vector<int> of_vertex;
  std::vector<int> sizes;
  int count() const { return static_cast<int>(sizes.size()); }
};
Components FindComponents(const NeighbourGraph& graph);

// One graph, "isomap" (BuildSpatialGraph) or "stisomap" (BuildStGraph), in
// the neighbour space, with a summary: the neighbours.isomap and
// neighbours.stisomap stages.
Graphs BuildGraph(const std::string& method, const Trajectories& trajectories,
                  const NeighboursOptions& options, Reporter& reporter);

// Both graphs ("isomap", "stisomap") with a summary.
Graphs BuildGraphs(const Trajectories& trajectories, const NeighboursOptions& options,
                   Reporter& reporter);

}  // namespace demoplan

#endif  // DEMOPLAN_STAGES_NEIGHBOURS_NEIGHBOURS_H_
