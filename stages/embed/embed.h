#ifndef DEMOPLAN_STAGES_EMBED_EMBED_H_
#define DEMOPLAN_STAGES_EMBED_EMBED_H_

#include <cstdint>
#include <cstdlib>
#include <functional>
#include <new>
#include <utility>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "common/params.h"
#include "common/reporter.h"
#include "schemas/embedding.h"
#include "schemas/graph.h"
#include "stages/embed/radix_heap.h"
#include "schemas/trajectories.h"

namespace demoplan {

constexpr int kEmbedStageVersion = 7;

// `embed.landmarks = auto`.
constexpr int kAutoLandmarks = -1;

struct EmbedOptions {
  // dmax: coordinates for d = 1..dims are computed (and analysed downstream).
  int dims = 10;
  // 0: classical MDS of every geodesic distance; n > 0: landmark MDS with n
  // farthest-point landmarks; kAutoLandmarks: exact up to `exact_limit`
  // points, landmark MDS with `auto_landmarks` landmarks above.
  int landmarks = kAutoLandmarks;
  // Largest graph embedded exactly under `landmarks = auto`. The exact
  // geodesic matrix takes 2 N^2 bytes (200 MB at N = 10,000).
  int exact_limit = 12000;
  // Landmark count chosen by `landmarks = auto` for larger graphs.
  int auto_landmarks = 300;
  // How landmarks are chosen: "random" (a seeded uniform draw; their
  // geodesic rows are independent, so they are computed in parallel, and
  // they are a random sample of sources for the residual stage) or
  // "farthest" (farthest-point, de Silva & Tenenbaum's MaxMin; sequential).
  std::string landmark_rule = "random";
  // Seed of the random landmarks and of the partner sample.
  int seed = 1;
  // Landmark mode: the geodesic distances from every landmark to this many
  // points drawn at random (seeded) are kept in the artifact, so that the
  // residual stage samples its pairs from them instead of searching the
  // graph again; 0 keeps none.
  int landmark_partners = 20'000;
  // Exact mode: the geodesic distances from this many points drawn at random
  // (seeded) to every point are kept in the artifact, so that the residual
  // stage takes its sampled pairs from them instead of searching the graph
  // again; 0 keeps none. Landmark MDS of the first of them
  // (kMaxMdsStartRows) starts the iterative MDS, which changes the
  // embedding within the solver's tolerance only.
  int residual_sources = 400;

  bool Check(std::string* error) const;
};

// Declares embed.dims, embed.landmarks, embed.exact_limit, embed.auto_landmarks,
// embed.landmark_rule, embed.seed, embed.landmark_partners, embed.residual_sources.
const ParamTable<EmbedOptions>& EmbedParams();

// ---------------------------------------------------------------------------
// Geodesic distances over a neighbour graph (Tenenbaum et al. 2000: the
// shortest path through the graph approximates the manifold distance).

// The exact searches' heap (radix_heap.h), over double keys.
using RadixHeap = BasicRadixHeap<double>;

// Dijkstra from one vertex at a time over the CSR graph. One object per
// thread: it owns the heap it works in.
class ShortestPaths {
 public:
  // Throws std::logic_error for a negative or non-finite edge weight.
  explicit ShortestPaths(const NeighbourGraph& graph);
  // Path lengths from `source` to every vertex into dist[0 .. V); +inf for a
  // vertex that cannot be reached.
  void From(int source, double* dist);

 private:
  const NeighbourGraph& graph_;
  RadixHeap heap_;
};

// The vertices in breadth-first order from a peripheral vertex (each further
// component from its lowest vertex), so that neighbours are near each other
// in memory: order[new] = old.
std::vector<int> LocalityOrder(const NeighbourGraph& graph);

// The graph with its vertices renumbered by LocalityOrder; order[new] = old.
// Shortest paths over it are several times faster.
NeighbourGraph LocalityOrdered(const NeighbourGraph& graph, std::vector<int>* order);

// Throws InputError naming the method and the first unreachable vertex (and
// its trajectory row) when the graph has more than one connected component.
void RequireConnected(const NeighbourGraph& graph, const std::string& method);

// Allocates large blocks on transparent huge pages where the kernel offers
// them (madvise): an N x N geodesic matrix otherwise costs one page fault
// per 4 KiB, which dominates filling it on virtual machines.
template <class T>
struct LargeBlockAllocator {
  using value_type = T;
  LargeBlockAllocator() = default;
  template <class U>
  LargeBlockAllocator(const LargeBlockAllocator<U>&) {}
  T* allocate(std::size_t count);
  void deallocate(T* p, std::size_t) { std::free(p); }
  // Elements are left uninitialised: the first write touches the page, and
  // rows are written in parallel.
  template <class U>
  void construct(U*) noexcept {}
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
  template <class U>
  bool operator==(const LargeBlockAllocator<U>&) const { return true; }
};

// A dense symmetric matrix of geodesic distances, stored as float32 (large
// N) or float64. Row-major. Its rows and columns are positions, position p
// holding vertex order()[p] (the identity when order() is empty);
// operator() takes vertices, RowF / RowD and SetRow positions. A new
// matrix's elements are unset until its rows are written.
class GeodesicMatrix {
 public:
  GeodesicMatrix() = default;
  GeodesicMatrix(int n, bool single_precision);
  // `rows` rows of n distances each (rows of a subset of sources).
  GeodesicMatrix(int rows, int n, bool single_precision);
  // n x n with position p holding vertex order[p] (a permutation of 0..n-1).
  GeodesicMatrix(std::vector<int> order, bool single_precision);
  // The same, symmetric, with only its upper triangle stored (half the
  // memory): row i holds columns [i, n).
  static GeodesicMatrix Symmetric(std::vector<int> order, bool single_precision);

  int size() const { return n_; }
  int rows() const { return rows_; }
  bool single_precision() const { return single_; }
  // Only the upper triangle is stored (Symmetric).
  bool upper_only() const { return upper_only_; }
  const std::vector<int>& order() const { return order_; }
  // The position holding vertex v, and the vertex at position p (each the
  // other when order() is empty).
  int Position(int v) const { return rank_.empty() ? v : rank_[v]; }
  int Vertex(int p) const { return order_.empty() ? p : order_[p]; }
  // The element stored at positions (p, q); p <= q when upper_only().
  double At(int p, int q) const {
    const std::size_t at = RowStart(p) + q;
    return single_ ? f_[at] : d_[at];
  }
  // The distance between vertices i and j.
  double operator()(int i, int j) const {
    int p = Position(i), q = Position(j);
    if (upper_only_ && q < p) std::swap(p, q);
    return At(p, q);
  }
  // dist[j] = (*this)(v, j) for every vertex j, read in stored order.
  void VertexRow(int v, double* dist) const;
  // Row i: RowF(i)[j] is element (i, j), for j >= i only when upper_only().
  const float* RowF(int i) const { return f_.data() + RowStart(i); }
  const double* RowD(int i) const { return d_.data() + RowStart(i); }
  float* MutableRowF(int i) { return f_.data() + RowStart(i); }
  double* MutableRowD(int i) { return d_.data() + RowStart(i); }
  // Copies a row of double distances in (not for an upper-only matrix).
  void SetRow(int i, const double* dist);
  // Columns [begin, n) of row i from dist[begin, n); begin >= i when
  // upper_only().
  void SetRowFrom(int i, int begin, const double* dist);
  std::size_t Bytes() const { return f_.size() * sizeof(float) + d_.size() * sizeof(double); }

 private:
  // Where row i's column 0 is (or would be) stored: row i's columns [i, n)
  // follow rows 0..i-1's when upper_only().
  std::size_t RowStart(int i) const {
    const auto row = static_cast<std::size_t>(i);
    return upper_only_ ? row * n_ - row * (row + 1) / 2 : row * n_;
  }

  // order_ and rank_ from a permutation of 0..n-1 (a logic error otherwise).
  void SetOrder(std::vector<int> order);

  int n_ = 0, rows_ = 0;
  bool single_ = false, upper_only_ = false;
  std::vector<int> order_, rank_;
  std::vector<float, LargeBlockAllocator<float>> f_;
  std::vector<double, LargeBlockAllocator<double>> d_;
};

// Above this many vertices geodesic matrices are stored as float32 (their
// relative rounding, 6e-8, is far below what the data carries).
constexpr int kDoublePrecisionGeodesicLimit = 4096;

// Every pairwise geodesic distance: Dijkstra from each vertex, in parallel
// (TBB) over batches of sources, each search reusing the rows of earlier
// batches (a settled vertex with a finished row bounds every distance
// through it at once, so once finished rows surround a source only the
// vertices between them are settled). Each batch is a breadth-first patch
// of neighbours, the patches grown from seeds in a fixed scattered order:
// finished rows spread over the graph, and one batch's searches share the
// rows they read. Symmetry halves the rows' work: the matrix's positions are
// the sources in order, and a source searches only for the columns of
// sources not yet finished (the others are the transpose of finished rows);
// it stops as soon as no vertex left can shorten them. The matrix is
// upper-only (GeodesicMatrix::Symmetric): each pair is stored once.
// Exact: the reuse changes which sums are formed, not the distances, beyond
// rounding; with float32 storage the reused rows carry its rounding (relative
// differences of a few 1e-7 from float64 Dijkstra). Exactly symmetric,
// deterministic, and independent of the thread count. Throws InputError when
// the graph is disconnected; `method` names the graph in that message.
GeodesicMatrix AllPairsGeodesics(const NeighbourGraph& graph, const std::string& method,
                                 Reporter& reporter);

// Geodesic rows from the vertices `sources` (row k from sources[k]) by the
// same row-reusing search: sources in the given order, in batches, each
// search reusing the rows of earlier batches. Exact as AllPairsGeodesics is;
// float32 above kDoublePrecisionGeodesicLimit vertices; independent of the
// thread count. after_batch(rows, begin, end), when given, runs (on the
// calling thread) as soon as rows [begin, end) are final. `what` names the
// graph in messages and progress.
using RowsBatchDone = std::function<void(const GeodesicMatrix& rows, int begin, int end)>;
GeodesicMatrix GeodesicRowsFrom(const NeighbourGraph& graph, const std::vector<int>& sources,
                                const std::string& what, Reporter& reporter,
                                const RowsBatchDone& after_batch = {});

// ---------------------------------------------------------------------------
// Multidimensional scaling.

struct MdsResult {
  Eigen::MatrixXd coords;       // n x dims, column i = sqrt(max(l_i, 0)) v_i
  Eigen::VectorXd eigenvalues;  // dims, descending
  std::string solver;           // "dense", "block Krylov (b vectors, k passes ...)"
  // Iterative solver: its residual check, the largest ||B v - l v||
  // relative to max(|l|, 1e-2 ||B||) over the returned pairs
  // (BlockEigenpairs); 0 for the dense solver.
  double residual = 0;
};

// Below this many points MDS uses a dense eigensolver.
constexpr int kDenseMdsLimit = 600;

// The iterative MDS stops when every returned pair's relative residual is
// at most this.
constexpr double kMdsTolerance = 1e-10;

// Vectors per pass of the iterative MDS: dims plus at least 6 (the gap to
// the unwanted eigenvalues then sets the convergence rate), rounded up to a
// multiple of 8 (a vector register of float64 lanes per row of the block).
constexpr int MdsBlockWidth(int dims) { return (dims + 6 + 7) / 8 * 8; }

// Whether ClassicalMds of n points in `dims` dimensions takes the dense
// solver (small n, or too few points for the iterative one's block).
constexpr bool DenseMdsFor(int n, int dims) { return n <= kDenseMdsLimit || 2 * MdsBlockWidth(dims) > n; }

// The iterative MDS of exact mode starts from landmark MDS of at most this
// many of the rows kept for the residual stage.
constexpr std::size_t kMaxMdsStartRows = 400;

// Classical MDS (Torgerson): the top `dims` eigenpairs of
// B = -1/2 J D^2 J, J = I - 11'/n. For large n a block Krylov solver
// (BlockKrylovEigenpairs) multiplies MdsBlockWidth(dims) vectors per pass,
// with the centring applied inside the product, so no second n x n matrix
// exists and the matrix is read once per pass for the whole block. `start`,
// when given (n x MdsBlockWidth(dims), row v for vertex v), is the solver's
// start block: approximate coordinates, such as landmark MDS's, save passes
// and leave the converged result as it is, up to the tolerance. The dense
// solver ignores it.
MdsResult ClassicalMds(const GeodesicMatrix& distances, int dims, Reporter& reporter,
                       const Eigen::MatrixXd& start = Eigen::MatrixXd());

// Classical MDS's doubly centred matrix B = -1/2 J D^2 J, J = I - 11'/n
// (Torgerson 1952), dense; the solvers below kDenseMdsLimit points start from it.
Eigen::MatrixXd CentredGram(const GeodesicMatrix& distances);

// MDS coordinates sqrt(max(l, 0)) v of the top `dims` eigenpairs (values
// descending), padded with zero columns where fewer exist, signs fixed.
MdsResult MdsFromEigenpairs(const Eigen::VectorXd& values, const Eigen::MatrixXd& vectors, int dims,
                            std::string solver);

// Deterministic sign convention: each column's entry of largest absolute
// value (the first one on ties) is made positive.
void FixSigns(Eigen::MatrixXd* columns);

// Farthest-point landmarks (de Silva & Tenenbaum 2004): the first is the
// vertex farthest from vertex 0, each next one the vertex farthest from
// all chosen so far (lowest index on ties). Returns the landmarks and their
// geodesic rows (count x V, float32) computed on the way.
struct Landmarks {
  std::vector<int> vertices;
  // Row k: geodesics from vertices[k] (row-major, count x V), column j
  // holding vertex order[j]: the order the searches ran in (LocalityOrder),
  // so that no row is permuted; the identity when `order` is empty.
  Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> distances;
  std::vector<int> order;
  std::vector<int> column;  // column[v]: where vertex v is (empty: v)

  // The geodesic from vertices[k] to vertex v.
  float Distance(int k, int v) const { return distances(k, column.empty() ? v : column[v]); }
};
Landmarks FarthestPointLandmarks(const NeighbourGraph& graph, int count, Reporter& reporter);

// `count` distinct vertices drawn uniformly at random (seeded; the same on
// every platform) and their geodesic rows, computed in parallel (de Silva &
// Tenenbaum 2004 take random landmarks too).
Landmarks RandomLandmarks(const NeighbourGraph& graph, int count, std::uint64_t seed,
                          Reporter& reporter);

// Landmark MDS (de Silva & Tenenbaum 2004): classical MDS of the landmarks'
// mutual distances, distance-based triangulation of every other point, then
// a PCA alignment of the result (centred, axes by decreasing variance).
// Eigenvalues are the column sums of squares, as in exact MDS. Coordinates
// are by vertex (row v: vertex v), whatever the landmarks' column order.
MdsResult LandmarkMds(const Landmarks& landmarks, int dims, Reporter& reporter);

// ---------------------------------------------------------------------------
// The methods.

// Isomap / ST-Isomap from the method's graph: geodesics and classical MDS,
// exact or landmark as the options say. point_index is the graph's. In
// landmark mode with random landmarks, their distances to a seeded sample of
// points are kept for the residual stage, and in exact mode the rows of a
// seeded sample of sources (MethodEmbedding::kept_sources, kept_partners,
// kept_distances). In exact mode the iterative MDS starts from landmark MDS
// of those rows (MdsStartBlock in embed.cc) when there are at least twice as
// many as its block has vectors (info "mds_start" says which start it took).
// Throws InputError for a disconnected graph. `method` names it in
// messages and info.
MethodEmbedding EmbedGraph(const NeighbourGraph& graph, const EmbedOptions& options,
                           Reporter& reporter, const std::string& method = "isomap");

// SVD of the centred points (rows): coordinates on the top `dims` principal
// axes, with the mean and the axes kept so that new points can be
// projected: coords = (x - mean) components'. Axes beyond the data's
// dimension are zero. point_index is 0..rows-1.
MethodEmbedding EmbedSvd(const Eigen::MatrixXd& points, int dims);

// One method's embedding, the stages embed.svd, embed.isomap and
// embed.stisomap: "svd" of every stacked sample (`graph` unused), or
// Isomap / ST-Isomap from that method's graph.
Embeddings RunEmbedMethod(const std::string& method, const Trajectories& trajectories,
                          const NeighbourGraph* graph, const EmbedOptions& options,
                          Reporter& reporter);

// SVD of every stacked sample, and Isomap / ST-Isomap from
// whichever of the graphs "isomap", "stisomap" are present, the methods in
// parallel.
Embeddings RunEmbed(const Trajectories& trajectories, const Graphs& graphs,
                    const EmbedOptions& options, Reporter& reporter);

}  // namespace demoplan

#endif  // DEMOPLAN_STAGES_EMBED_EMBED_H_
