#ifndef DEMOPLAN_STAGES_NEIGHBOURS_NEIGHBOURS_H_
#define DEMOPLAN_STAGES_NEIGHBOURS_NEIGHBOURS_H_

#include <string>
#include <vector>

#include <Eigen/Core>

#include "schemas/graph.h"
#include "schemas/params.h"
#include "schemas/reporter.h"
#include "schemas/trajectories.h"

namespace demoplan {

constexpr int kNeighboursStageVersion = 1;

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
  // Candidates per point (outside its own trivial window) taken from the
  // k-d tree over window-stacked vectors before exact windowed distances
  // are computed; 0 chooses (K - 1)(tvwin + 1) / 2 + 16.
  int st_candidates = 0;
  // Grow a point's candidate list until the choice is provably the one an
  // exhaustive search makes (see BuildStGraph).
  bool st_exact = false;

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
// `session_offsets`), as DESIGN section 2 defines it. Every edge length is
// the windowed distance: adjacent temporal neighbours (i +- 1 in the
// session) divided by c_atn; K-1 non-trivial correspondences per point
// (repeatedly the nearest point not masked, masking its +-tvwin samples in
// its session; the point's own +-tvwin masked from the start) divided by
// c_ctn; optionally the k nearest by windowed distance, unscaled. Then the
// connectivity policy. The chosen correspondences (i picked j, in pick
// order) are stored in `correspondences`.
//
// Search: no N x N matrix. Each point's candidates are its nearest rows
// outside its own trivial window in a k-d tree over window-stacked vectors
// z_i = [x_i, ..., x_{i-w+1}] / sqrt(w) (a session's first sample repeated
// before its start), whose distance is the root mean square R of the w
// aligned distances, bounding the windowed (mean) distance D:
// R / sqrt(w) <= D <= R. The choice among the candidates uses exact windowed
// distances (spatial edges take a second list, own window included). It can
// miss a true nearest non-trivial neighbour j when j is not among the
// candidates although it is nearer than a chosen one: when the aligned
// distances over the window are very uneven (trajectories that cross rather
// than run alongside), when the rows masked by earlier picks crowd the list,
// or when i or j lies within w-1 samples of its session start (padding; such
// rows are examined exhaustively when there are at most 128 of them). A point
// whose list runs out before K-1 picks is searched again with a list twice as
// long. With st_exact every choice is certified: the lists grow until each
// chosen D is below R_last / sqrt(w) (R_last: the last listed row's stacked
// distance), with session-start rows always examined exhaustively.
// connectivity["st_certified"] reports the fraction of points whose choice
// is certified either way.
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

// Both graphs of the neighbours stage ("isomap", "stisomap") with a summary.
Graphs BuildGraphs(const Trajectories& trajectories, const NeighboursOptions& options,
                   Reporter& reporter);

}  // namespace demoplan

#endif  // DEMOPLAN_STAGES_NEIGHBOURS_NEIGHBOURS_H_
