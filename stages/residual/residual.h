#ifndef DEMOPLAN_STAGES_RESIDUAL_RESIDUAL_H_
#define DEMOPLAN_STAGES_RESIDUAL_RESIDUAL_H_

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "schemas/embedding.h"
#include "schemas/graph.h"
#include "schemas/params.h"
#include "schemas/reporter.h"
#include "schemas/residual.h"
#include "schemas/trajectories.h"
#include "stages/embed/embed.h"

namespace demoplan {

constexpr int kResidualStageVersion = 1;

struct ResidualOptions {
  // Every pair of a point set is used while it has at most this many pairs;
  // above, pairs are sampled by source (see ResidualVarianceCurves).
  int pair_limit = 5'000'000;
  // Sampled mode: how many source points are drawn (without replacement).
  int sources = 400;
  // Seed of the source draw; the same seed gives the same estimate.
  int seed = 1;
  // The elbow: the smallest d after which one more dimension lowers R by
  // less than this (R(d) - R(d+1) < elbow_drop); dmax when none does.
  double elbow_drop = 0.05;

  bool Check(std::string* error) const;
};

// Declares residual.pair_limit, residual.sources, residual.seed,
// residual.elbow_drop.
const ParamTable<ResidualOptions>& ResidualParams();

// The distances an embedding is judged against, one row at a time.
class ReferenceDistances {
 public:
  virtual ~ReferenceDistances() = default;
  virtual int size() const = 0;
  // Distances from point `source` to every point into dist[0 .. size()).
  // Called from several threads at once.
  virtual void Row(int source, double* dist) const = 0;
};

// Geodesic distances through a neighbour graph (Dijkstra per row).
class GraphGeodesics : public ReferenceDistances {
 public:
  explicit GraphGeodesics(const NeighbourGraph& graph);
  ~GraphGeodesics() override;
  int size() const override { return graph_.vertices(); }
  void Row(int source, double* dist) const override;

 private:
  struct Workspaces;  // one ShortestPaths per thread
  const NeighbourGraph& graph_;
  std::unique_ptr<Workspaces> workspaces_;
};

// Rows of a geodesic matrix already computed.
class MatrixDistances : public ReferenceDistances {
 public:
  explicit MatrixDistances(const GeodesicMatrix& matrix) : matrix_(matrix) {}
  int size() const override { return matrix_.size(); }
  void Row(int source, double* dist) const override;

 private:
  const GeodesicMatrix& matrix_;
};

// Euclidean distances between the rows of a point matrix.
class EuclideanDistances : public ReferenceDistances {
 public:
  explicit EuclideanDistances(const Eigen::MatrixXd& points) : points_(points) {}
  int size() const override { return static_cast<int>(points_.rows()); }
  void Row(int source, double* dist) const override;

 private:
  const Eigen::MatrixXd& points_;
};

// R(d) = 1 - rho^2(reference, |y_i(1..d) - y_j(1..d)|), d = 1..coords.cols(),
// rho Pearson's correlation over the distinct pairs {i, j}, i != j, of each
// point set (indices into the reference and the rows of coords); one curve
// per set, the rows shared between sets.
//
// A set with at most pair_limit pairs uses every pair. A larger set is
// sampled by source: `sources` of its points are drawn without replacement
// (seeded) and each is paired with every other point of the set, so only
// those rows of the reference are computed; the standard error is the
// delete-a-group jackknife over 20 groups of sources. elbow is set by
// ElbowDimension.
std::vector<ResidualCurve> ResidualVarianceCurves(const ReferenceDistances& reference,
                                                  const Eigen::MatrixXd& coords,
                                                  const std::vector<std::vector<int>>& point_sets,
                                                  const ResidualOptions& options,
                                                  Reporter& reporter);

// One curve over every point.
ResidualCurve ResidualVariance(const ReferenceDistances& reference, const Eigen::MatrixXd& coords,
                               const ResidualOptions& options, Reporter& reporter);

// Isomap / ST-Isomap: geodesics through the method's graph against the
// embedding's distances (the embedding's points are the graph's vertices).
ResidualCurve GraphResidualVariance(const NeighbourGraph& graph, const MethodEmbedding& embedding,
                                    const ResidualOptions& options, Reporter& reporter);

// SVD, as the paper does: the d-dimensional coordinates reprojected into
// the original space (mean + y components'), their Euclidean distances
// against the original points'. `points` are the original points in the
// embedding's order. The reprojection maps onto an orthonormal basis, so
// its distances are those of the coordinates themselves.
ResidualCurve SvdResidualVariance(const Eigen::MatrixXd& points, const MethodEmbedding& embedding,
                                  const ResidualOptions& options, Reporter& reporter);

// The smallest d in 1..dmax-1 with R(d) - R(d+1) < drop; dmax when none.
int ElbowDimension(const std::vector<double>& r, double drop);

// The stage: every method of the embedding, over all its points and per
// skill label (points of sessions without a label only count overall).
Residuals RunResidual(const Trajectories& trajectories, const Graphs& graphs,
                      const Embeddings& embeddings, const ResidualOptions& options,
                      Reporter& reporter);

}  // namespace demoplan

#endif  // DEMOPLAN_STAGES_RESIDUAL_RESIDUAL_H_
