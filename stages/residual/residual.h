#ifndef DEMOPLAN_STAGES_RESIDUAL_RESIDUAL_H_
#define DEMOPLAN_STAGES_RESIDUAL_RESIDUAL_H_

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "common/params.h"
#include "common/reporter.h"
#include "schemas/embedding.h"
#include "schemas/graph.h"
#include "schemas/residual.h"
#include "schemas/trajectories.h"
#include "stages/embed/embed.h"

namespace demoplan {

constexpr int kResidualStageVersion = 4;

struct ResidualOptions {
  // Every pair of a point set is used while it has at most this many pairs;
  // above, pairs are sampled (see ResidualVarianceCurves).
  int pair_limit = 5'000'000;
  // Sampled mode: source points drawn (without replacement) for the largest
  // point set; a smaller set gets a proportional share, at least 40. A set
  // that holds at least 40 of the points whose distances the embed stage
  // kept takes those instead (see ResidualVarianceCurves).
  int sources = 400;
  // Sampled mode: partners each source is paired with, drawn from its set
  // (without replacement); 0 pairs every source with every other point.
  int partners = 20'000;
  // Seed of the draws; the same seed gives the same estimate.
  int seed = 1;
  // The elbow: the smallest d after which one more dimension lowers R by
  // less than this (R(d) - R(d+1) < elbow_drop); dmax when none does.
  double elbow_drop = 0.05;

  bool Check(std::string* error) const;
};

// Declares residual.pair_limit, residual.sources, residual.partners,
// residual.seed, residual.elbow_drop.
const ParamTable<ResidualOptions>& ResidualParams();

// The distances an embedding is judged against, by rows.
class ReferenceDistances {
 public:
  using RowUse = std::function<void(int k, const double* dist)>;
  virtual ~ReferenceDistances() = default;
  virtual int size() const = 0;
  // Distances from point `source` to every point into dist[0 .. size()).
  // Called from several threads at once.
  virtual void Row(int source, double* dist) const = 0;
  // The rows of every point of `sources`: use(k, dist) with the distances
  // from sources[k], once for each k, from several threads at once. By
  // default Row for each, in parallel.
  virtual void Rows(const std::vector<int>& sources, const RowUse& use, Reporter& reporter) const;
};

// Geodesic distances through a neighbour graph. Rows for many sources come
// from the row-reusing search of the embed stage (GeodesicRowsFrom) over the
// breadth-first renumbered graph; single rows from Dijkstra.
class GraphGeodesics : public ReferenceDistances {
 public:
  explicit GraphGeodesics(const NeighbourGraph& graph, std::string method = "graph");
  ~GraphGeodesics() override;
  int size() const override { return graph_.vertices(); }
  void Row(int source, double* dist) const override;
  void Rows(const std::vector<int>& sources, const RowUse& use, Reporter& reporter) const override;

 private:
  struct Workspaces;  // the renumbered graph, one ShortestPaths per thread
  const NeighbourGraph& graph_;
  std::string method_;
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

// Reference distances already computed for a fixed sample of pairs: every
// source against every partner (the embed stage keeps the distances from a
// random sample of points to a sample of points, see
// MethodEmbedding::kept_sources).
struct FixedPairs {
  std::vector<int> sources;   // points
  std::vector<int> partners;  // points
  // sources x partners, a row per source.
  Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> distances;
};

// R(d) = 1 - rho^2(reference, |y_i(1..d) - y_j(1..d)|), d = 1..coords.cols(),
// rho Pearson's correlation over the distinct pairs {i, j}, i != j, of each
// point set (indices into the reference and the rows of coords); one curve
// per set, the rows shared between sets.
//
// A set uses every pair when it has at most pair_limit pairs and its rows
// (members x all points) hold at most 2 pair_limit distances. Otherwise it is
// sampled: its sources are its first members in one seeded random order of
// all points (`sources` of them for the largest set, a proportional share
// and at least 40 for a smaller one, so that a group reuses the rows of the
// whole set's sources), and each source is paired with `partners` members of
// its set drawn at random (seeded; every other member when partners is 0 or
// the set is smaller). Only the sources' rows of the reference are computed.
// With `fixed`, a sampled set that holds at least 40 of its sources uses
// them, paired with its members among the fixed partners (at most
// `partners` of them, drawn at random as above), instead: no row of the
// reference is needed for it.
// The standard error is the delete-a-group jackknife over 20 groups of
// sources. When `sampled_sources` is given, it receives each set's sources
// (empty for a set that used every pair). elbow is set by ElbowDimension.
std::vector<ResidualCurve> ResidualVarianceCurves(const ReferenceDistances& reference,
                                                  const Eigen::MatrixXd& coords,
                                                  const std::vector<std::vector<int>>& point_sets,
                                                  const ResidualOptions& options,
                                                  Reporter& reporter,
                                                  std::vector<std::vector<int>>* sampled_sources = nullptr,
                                                  const FixedPairs* fixed = nullptr);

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
