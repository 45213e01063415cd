#include "stages/embed/embed.h"

#include <sys/mman.h>

#include <algorithm>
#include <atomic>
#include <functional>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <mutex>
#include <numeric>
#include <random>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_group.h>

#include "common/error.h"
#include "common/format.h"
#include "common/reporter.h"
#include "stages/embed/block_krylov.h"
#include "stages/embed/packed_paths.h"

namespace demoplan {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

void ThrowIfCancelled(Reporter& reporter) {
  if (reporter.Cancelled()) throw Cancelled();
}

// One reporter shared by work running at the same time: calls in turn.
class SerialReporter : public Reporter {
 public:
  explicit SerialReporter(Reporter& inner) : inner_(inner) {}
  void Progress(double fraction, std::string_view what) override {
    std::lock_guard<std::mutex> lock(mutex_);
    inner_.Progress(fraction, what);
  }
  void Info(std::string_view message) override {
    std::lock_guard<std::mutex> lock(mutex_);
    inner_.Info(message);
  }
  void Warn(std::string_view message) override {
    std::lock_guard<std::mutex> lock(mutex_);
    inner_.Warn(message);
  }
  bool Cancelled() const override { return inner_.Cancelled(); }

 private:
  Reporter& inner_;
  std::mutex mutex_;
};

// Sources of the all-pairs computation are taken in a fixed pseudo-random
// order, in batches of this many; a source may reuse the rows of earlier
// batches only. The schedule does not depend on the thread count, so the
// result does not either.
constexpr int kGeodesicBatch = 64;

// A fixed pseudo-random permutation of 0..n-1 (Fisher-Yates over splitmix64),
// the same on every platform.
std::vector<int> ScatteredOrder(int n) {
  std::vector<int> order(n);
  for (int i = 0; i < n; ++i) order[i] = i;
  std::uint64_t state = 0x5eed0f15eedULL;
  auto next = [&state] {
    std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  };
  for (int i = n - 1; i > 0; --i) std::swap(order[i], order[next() % static_cast<std::uint64_t>(i + 1)]);
  return order;
}

// `count` distinct values of 0..n-1 drawn uniformly (partial Fisher-Yates
// over mt19937_64 with a multiply-shift bound, the same on every platform).
std::vector<int> SeededSample(int n, int count, std::uint64_t seed) {
  std::mt19937_64 rng(seed * 0x9E3779B97F4A7C15ull + 0x5eed);
  std::vector<int> all(n);
  for (int i = 0; i < n; ++i) all[i] = i;
  for (int k = 0; k < count; ++k) {
    const auto pick = static_cast<std::uint64_t>(
        (static_cast<unsigned __int128>(rng()) * static_cast<std::uint64_t>(n - k)) >> 64);
    std::swap(all[k], all[k + static_cast<int>(pick)]);
  }
  all.resize(count);
  return all;
}

// The two loops over whole rows that the exact geodesics and MDS spend their
// time in, compiled for the vector units the machine has (the build targets
// baseline x86-64). Element-wise minima and sums round the same on every
// target, so LowerThrough gives the same bytes everywhere.
#if defined(__GNUC__) && defined(__x86_64__) && !defined(__clang__)
#define DEMOPLAN_VECTOR_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define DEMOPLAN_VECTOR_CLONES
#endif

// dist[t] = min(dist[t], through + row[t]) for every t.
template <class T>
inline void LowerThroughRow(double through, const T* row, double* dist, int n) {
  for (int t = 0; t < n; ++t) {
    const double candidate = through + static_cast<double>(row[t]);
    dist[t] = candidate < dist[t] ? candidate : dist[t];
  }
}
DEMOPLAN_VECTOR_CLONES void LowerThrough(double through, const float* row, double* dist, int n) {
  LowerThroughRow(through, row, dist, n);
}
DEMOPLAN_VECTOR_CLONES void LowerThrough(double through, const double* row, double* dist, int n) {
  LowerThroughRow(through, row, dist, n);
}

// As LowerThroughRow, and returns the largest dist[t] afterwards (0 for an
// empty row): eight lanes at a time, so that the maximum does not keep the
// loop from being vectorised.
template <class T>
__attribute__((always_inline)) inline double LowerThroughRowMax(double through, const T* row, double* dist,
                                                                int n) {
  typedef double Lanes __attribute__((vector_size(64)));
  typedef T Narrow __attribute__((vector_size(8 * sizeof(T))));
  const Lanes add = Lanes{} + through;
  Lanes most = Lanes{};
  int t = 0;
  for (; t + 8 <= n; t += 8) {
    Narrow r;
    __builtin_memcpy(&r, row + t, sizeof r);
    const Lanes candidate = __builtin_convertvector(r, Lanes) + add;
    Lanes d;
    __builtin_memcpy(&d, dist + t, sizeof d);
    const Lanes lowered = candidate < d ? candidate : d;
    __builtin_memcpy(dist + t, &lowered, sizeof lowered);
    most = lowered > most ? lowered : most;
  }
  double result = 0;
  for (int k = 0; k < 8; ++k) result = most[k] > result ? most[k] : result;
  for (; t < n; ++t) {
    const double candidate = through + static_cast<double>(row[t]);
    dist[t] = candidate < dist[t] ? candidate : dist[t];
    result = dist[t] > result ? dist[t] : result;
  }
  return result;
}
DEMOPLAN_VECTOR_CLONES double LowerThroughMax(double through, const float* row, double* dist, int n) {
  return LowerThroughRowMax(through, row, dist, n);
}
DEMOPLAN_VECTOR_CLONES double LowerThroughMax(double through, const double* row, double* dist, int n) {
  return LowerThroughRowMax(through, row, dist, n);
}

// y_r(:) += sum_j s_r[j] x(j, :) for four rows r of precomputed squares s_r
// and a row-major block x of width 8 L: each x row is loaded once for the
// four rows, each square broadcast once for the whole block. Always inlined,
// so that it is compiled for the caller's vector unit.
template <int L>
__attribute__((always_inline)) inline void SquaresTimesBlock(const double* s, int n, const double* x, double* const* y) {
  typedef double Lanes __attribute__((vector_size(64)));
  Lanes acc[4][L];
  for (int r = 0; r < 4; ++r) {
    for (int l = 0; l < L; ++l) acc[r][l] = Lanes{0, 0, 0, 0, 0, 0, 0, 0};
  }
  for (int j = 0; j < n; ++j) {
    Lanes v[L];
    for (int l = 0; l < L; ++l) __builtin_memcpy(&v[l], x + (static_cast<std::size_t>(j) * L + l) * 8, sizeof(Lanes));
    for (int r = 0; r < 4; ++r) {
      const double sr = s[r * n + j];
      for (int l = 0; l < L; ++l) acc[r][l] += sr * v[l];
    }
  }
  for (int r = 0; r < 4; ++r) {
    for (int l = 0; l < L; ++l) {
      for (int k = 0; k < 8; ++k) y[r][l * 8 + k] += acc[r][l][k];
    }
  }
}

// Four rows of D^2 X over columns [0, n) of the given row pointers (a
// tile): y[r](:) += sum_j rows[r][j]^2 x(j, :), x row-major of width b
// (a multiple of 8, at most 64). `squares` holds 4 n doubles. Each matrix
// element is read once for all b vectors; every sum is formed in the same
// order on every target and thread count.
template <class T>
__attribute__((always_inline)) inline void SquaredRowsTimesBlockRows(const T* const* rows, int n, const double* x, int b,
                                      double* const* y, double* squares) {
  for (int r = 0; r < 4; ++r) {
    const T* row = rows[r];
    double* out = squares + static_cast<std::size_t>(r) * n;
    for (int j = 0; j < n; ++j) out[j] = static_cast<double>(row[j]) * static_cast<double>(row[j]);
  }
  switch (b / 8) {
    case 1: SquaresTimesBlock<1>(squares, n, x, y); break;
    case 2: SquaresTimesBlock<2>(squares, n, x, y); break;
    case 3: SquaresTimesBlock<3>(squares, n, x, y); break;
    case 4: SquaresTimesBlock<4>(squares, n, x, y); break;
    case 5: SquaresTimesBlock<5>(squares, n, x, y); break;
    case 6: SquaresTimesBlock<6>(squares, n, x, y); break;
    case 7: SquaresTimesBlock<7>(squares, n, x, y); break;
    case 8: SquaresTimesBlock<8>(squares, n, x, y); break;
    default: throw std::logic_error("SquaredRowsTimesBlock: block width must be 8..64");
  }
}
DEMOPLAN_VECTOR_CLONES void SquaredRowsTimesBlock(const float* const* rows, int n, const double* x,
                                                  int b, double* const* y, double* squares) {
  SquaredRowsTimesBlockRows(rows, n, x, b, y, squares);
}
DEMOPLAN_VECTOR_CLONES void SquaredRowsTimesBlock(const double* const* rows, int n, const double* x,
                                                  int b, double* const* y, double* squares) {
  SquaredRowsTimesBlockRows(rows, n, x, b, y, squares);
}

// Rows per group of the transposed product: eight while the block is at
// most 16 wide (their x then fit in registers beside the sums), else four.
constexpr int TransposeGroupRows(int b) { return b <= 16 ? 8 : 4; }

// y(j, :) += sum_r s_r[j] x_r(:) for R rows r of precomputed squares s_r
// over columns j of [0, n) and a row-major block y of width 8 L (the
// transpose of SquaresTimesBlock): the R rows' x are held in registers,
// each y row is loaded and stored once for all of them, its sum split in
// two chains of R / 2 rows.
template <int R, int L>
__attribute__((always_inline)) inline void BlockTimesSquares(const double* s, int n, const double* const* x,
                                                             double* y) {
  typedef double Lanes __attribute__((vector_size(64)));
  Lanes xr[R][L];
  for (int r = 0; r < R; ++r) {
    for (int l = 0; l < L; ++l) __builtin_memcpy(&xr[r][l], x[r] + l * 8, sizeof(Lanes));
  }
  for (int j = 0; j < n; ++j) {
    Lanes out[L], second[L];
    double* yj = y + static_cast<std::size_t>(j) * L * 8;
    for (int l = 0; l < L; ++l) {
      __builtin_memcpy(&out[l], yj + l * 8, sizeof(Lanes));
      second[l] = Lanes{};
    }
    for (int r = 0; r < R / 2; ++r) {
      const double sa = s[r * n + j], sb = s[(r + R / 2) * n + j];
      for (int l = 0; l < L; ++l) {
        out[l] += sa * xr[r][l];
        second[l] += sb * xr[r + R / 2][l];
      }
    }
    for (int l = 0; l < L; ++l) {
      out[l] += second[l];
      __builtin_memcpy(yj + l * 8, &out[l], sizeof(Lanes));
    }
  }
}

// The transposed product of TransposeGroupRows(b) rows over columns [0, n)
// of the given row pointers: y(j, :) += sum_r rows[r][j]^2 x[r](:), y
// row-major of width b (a multiple of 8, at most 64), x[r] the rows'
// entries of the block; squares holds 8 n doubles.
template <class T>
__attribute__((always_inline)) inline void SquaredRowsIntoColumnsRows(const T* const* rows, int n,
                                                                      const double* const* x, int b,
                                                                      double* y, double* squares) {
  for (int r = 0; r < TransposeGroupRows(b); ++r) {
    const T* row = rows[r];
    double* out = squares + static_cast<std::size_t>(r) * n;
    for (int j = 0; j < n; ++j) out[j] = static_cast<double>(row[j]) * static_cast<double>(row[j]);
  }
  switch (b / 8) {
    case 1: BlockTimesSquares<8, 1>(squares, n, x, y); break;
    case 2: BlockTimesSquares<8, 2>(squares, n, x, y); break;
    case 3: BlockTimesSquares<4, 3>(squares, n, x, y); break;
    case 4: BlockTimesSquares<4, 4>(squares, n, x, y); break;
    case 5: BlockTimesSquares<4, 5>(squares, n, x, y); break;
    case 6: BlockTimesSquares<4, 6>(squares, n, x, y); break;
    case 7: BlockTimesSquares<4, 7>(squares, n, x, y); break;
    case 8: BlockTimesSquares<4, 8>(squares, n, x, y); break;
    default: throw std::logic_error("SquaredRowsIntoColumns: block width must be 8..64");
  }
}
DEMOPLAN_VECTOR_CLONES void SquaredRowsIntoColumns(const float* const* rows, int n, const double* const* x,
                                                   int b, double* y, double* squares) {
  SquaredRowsIntoColumnsRows(rows, n, x, b, y, squares);
}
DEMOPLAN_VECTOR_CLONES void SquaredRowsIntoColumns(const double* const* rows, int n, const double* const* x,
                                                   int b, double* y, double* squares) {
  SquaredRowsIntoColumnsRows(rows, n, x, b, y, squares);
}

std::int32_t CheckedVertex(std::int32_t v, int n) {
  if (v < 0 || v >= n) throw std::logic_error("neighbour graph: vertex index out of range");
  return v;
}

// A bound through a finished row carries that row's rounding (float32:
// 6e-8 relative; float64: sums in another order). An edge that beats it by
// less would only restore the rounding, yet it would put the vertex back
// into the heap and with it everything behind, which the bound spared: such
// a gain is not taken. Distances stay within this of exact.
constexpr double kFloatKeep = 1 - 2.5e-7;
constexpr double kDoubleKeep = 1 - 1e-12;

// Dijkstra from one source that reuses finished rows of the geodesic matrix.
// When a vertex u whose row is finished is settled at distance d(s, u), every
// vertex t gets d(s, u) + D(u, t) as an upper bound and u's edges are not
// expanded: each t whose shortest path passes through u then holds its final
// distance, and so does every vertex behind it, so none of them needs to be
// settled. A vertex lowered that way is left out of the heap (its stale
// entry is skipped); one whose true path avoids every finished row is
// reached by ordinary relaxation. Once finished rows surround the source,
// only the few vertices between them are settled.
class ReusingShortestPaths {
 public:
  // row_of[v] >= 0: vertex v's distances are finished, in that row of `rows`.
  ReusingShortestPaths(const NeighbourGraph& graph, const GeodesicMatrix& rows,
                       const std::vector<std::int32_t>& row_of)
      : graph_(graph), rows_(rows), row_of_(row_of),
        keep_(rows.single_precision() ? kFloatKeep : kDoubleKeep) {}

  void From(int source, double* dist) {
    const int n = graph_.vertices();
    std::fill(dist, dist + n, kInf);
    heap_.clear();
    dist[source] = 0.0;
    heap_.push_back({0.0, source});
    const std::int64_t* indptr = graph_.indptr.data();
    const std::int32_t* indices = graph_.indices.data();
    const double* weights = graph_.weights.data();
    while (!heap_.empty()) {
      std::pop_heap(heap_.begin(), heap_.end(), Later);
      const Entry top = heap_.back();
      heap_.pop_back();
      if (top.key != dist[top.vertex]) continue;  // lowered since it was pushed
      const int u = top.vertex;
      if (const std::int32_t row = row_of_[u]; row >= 0) {
        if (rows_.single_precision()) {
          LowerThrough(top.key, rows_.RowF(row), dist, n);
        } else {
          LowerThrough(top.key, rows_.RowD(row), dist, n);
        }
        continue;
      }
      for (std::int64_t e = indptr[u]; e < indptr[u + 1]; ++e) {
        const std::int32_t v = indices[e];
        const double candidate = top.key + weights[e];
        if (candidate < dist[v] * keep_) {
          dist[v] = candidate;
          heap_.push_back({candidate, v});
          std::push_heap(heap_.begin(), heap_.end(), Later);
        }
      }
    }
  }

 private:
  struct Entry {
    double key;
    std::int32_t vertex;
  };
  static bool Later(const Entry& a, const Entry& b) { return a.key > b.key; }

  const NeighbourGraph& graph_;
  const GeodesicMatrix& rows_;
  const std::vector<std::int32_t>& row_of_;
  double keep_;
  std::vector<Entry> heap_;
};

// Rows of `matrix` from the vertices `sources`: source k's distances go to
// row row_for[k]. Sources are taken in order, in batches; a search reuses
// the rows of earlier batches only, so the result does not depend on the
// thread count. after_batch(matrix, begin, end) runs once sources
// [begin, end) are final.
void ReusingRows(const NeighbourGraph& graph, const std::vector<int>& sources,
                 const std::vector<int>& row_for, GeodesicMatrix& matrix, const std::string& what,
                 Reporter& reporter, const RowsBatchDone& after_batch) {
  const int n = graph.vertices();
  const int count = static_cast<int>(sources.size());
  std::vector<std::int32_t> row_of(n, -1);
  tbb::enumerable_thread_specific<ReusingShortestPaths> paths(
      [&] { return ReusingShortestPaths(graph, matrix, row_of); });
  tbb::enumerable_thread_specific<std::vector<double>> rows([n] { return std::vector<double>(n); });
  const int report_every = std::max(kGeodesicBatch, count / 50);
  for (int begin = 0, reported = 0; begin < count; begin += kGeodesicBatch) {
    ThrowIfCancelled(reporter);
    const int end = std::min(count, begin + kGeodesicBatch);
    tbb::parallel_for(tbb::blocked_range<int>(begin, end, 1), [&](const tbb::blocked_range<int>& r) {
      ReusingShortestPaths& sp = paths.local();
      std::vector<double>& row = rows.local();
      for (int q = r.begin(); q < r.end(); ++q) {
        sp.From(sources[q], row.data());
        matrix.SetRow(row_for[q], row.data());
      }
    });
    for (int q = begin; q < end; ++q) row_of[sources[q]] = row_for[q];
    if (after_batch) after_batch(matrix, begin, end);
    if (end - reported >= report_every || end == count) {
      reporter.Progress(static_cast<double>(end) / count, what);
      reported = end;
    }
  }
}

// The all-pairs search by symmetry, over a graph whose vertices are the
// matrix's positions, sources taken in position order. When position
// `first` starts a batch, the rows of positions [0, first) are finished, and
// a source s >= first needs only columns [first, n): the rest of its row is
// their transpose. It searches as ReusingShortestPaths does, lowering through
// the finished rows over those columns alone, with two more savings:
// - a finished vertex v reached by an edge is only worth lowering through
//   when the edge lies on a shortest path to it, which its own row tells at
//   once (D(v, s) is finished); otherwise a shorter path reaches v through
//   another finished vertex, whose row already covers v's;
// - once the vertex popped is at least as far as every wanted column's
//   bound, nothing left in the heap can shorten one, so the search stops.
//   Both skip only work that changes no wanted distance.
class TriangularShortestPaths {
 public:
  TriangularShortestPaths(const NeighbourGraph& graph, const GeodesicMatrix& matrix)
      : graph_(graph), matrix_(matrix),
        keep_(matrix.single_precision() ? kFloatKeep : kDoubleKeep) {}

  // Distances from position `source` (>= first) to positions [first, n)
  // into dist[first, n); dist[0, first) is left as scratch. finished[v] is
  // the distance from v < first to the source, column `source` of the
  // finished rows (gathered once per batch: read from the rows themselves,
  // each would cost a cache miss).
  void From(int source, int first, const float* finished, double* dist) {
    const int n = graph_.vertices();
    std::fill(dist, dist + n, kInf);
    heap_.clear();
    dist[source] = 0.0;
    heap_.push(0.0, source);
    const std::int64_t* indptr = graph_.indptr.data();
    const std::int32_t* indices = graph_.indices.data();
    const double* weights = graph_.weights.data();
    double bound = kInf;  // dist[t] <= bound for every t >= first
    while (!heap_.empty()) {
      const RadixHeap::Entry top = heap_.pop();
      const int u = top.vertex;
      const double du = RadixHeap::KeyValue(top.key);
      if (du != dist[u]) continue;  // lowered since it was pushed
      if (du >= bound) break;
      if (u < first) {
        bound = matrix_.single_precision()
                    ? LowerThroughMax(du, matrix_.RowF(u) + first, dist + first, n - first)
                    : LowerThroughMax(du, matrix_.RowD(u) + first, dist + first, n - first);
        continue;
      }
      for (std::int64_t e = indptr[u]; e < indptr[u + 1]; ++e) {
        const std::int32_t v = indices[e];
        const double candidate = du + weights[e];
        if (v < first) {
          if (candidate < dist[v] && candidate <= finished[v] * kTieSlack) {
            dist[v] = candidate;
            heap_.push(candidate, v);
          }
        } else if (candidate < dist[v] * keep_) {
          dist[v] = candidate;
          heap_.push(candidate, v);
        }
      }
    }
  }

 private:
  // A candidate within this factor of a finished distance counts as on a
  // shortest path: far above float32's rounding (a missed vertex would cost
  // exactness, a spare one only a lowering).
  static constexpr double kTieSlack = 1 + 1e-5;

  const NeighbourGraph& graph_;
  const GeodesicMatrix& matrix_;
  double keep_;
  RadixHeap heap_;
};

// The graph with vertex order[p] renamed p. Throws std::logic_error for a
// negative or non-finite edge weight (the searches' heaps need them).
NeighbourGraph Relabelled(const NeighbourGraph& graph, const std::vector<int>& order) {
  const int n = graph.vertices();
  std::vector<int> rank(n);
  for (int p = 0; p < n; ++p) rank[order[p]] = p;
  NeighbourGraph out;
  out.indptr.reserve(n + 1);
  out.indices.reserve(graph.indices.size());
  out.weights.reserve(graph.weights.size());
  out.indptr.push_back(0);
  for (int p = 0; p < n; ++p) {
    const int v = order[p];
    for (std::int64_t e = graph.indptr[v]; e < graph.indptr[v + 1]; ++e) {
      const double w = graph.weights[e];
      if (!(w >= 0) || !std::isfinite(w)) {
        throw std::logic_error("geodesics: edge weights must be finite and non-negative");
      }
      out.indices.push_back(rank[graph.indices[e]]);
      out.weights.push_back(w);
    }
    out.indptr.push_back(static_cast<std::int64_t>(out.indices.size()));
  }
  return out;
}

// The all-pairs search's order of sources: breadth-first patches of one
// batch each, grown from seeds taken in the scattered order (a patch takes
// only vertices not in an earlier one). The finished rows are then spread
// over the graph as the scattered order spreads them, while the sources of
// one batch are neighbours: their searches lower through mostly the same
// finished rows, which stay in cache between them (reading those rows from
// memory is most of the search's time).
std::vector<int> PatchOrder(const NeighbourGraph& graph) {
  const int n = graph.vertices();
  std::vector<char> taken(n, 0);
  std::vector<int> order, queue;
  order.reserve(n);
  for (int seed : ScatteredOrder(n)) {
    if (taken[seed]) continue;
    queue.assign(1, seed);
    taken[seed] = 1;
    std::size_t head = 0;
    while (head < queue.size() && head < static_cast<std::size_t>(kGeodesicBatch)) {
      const int u = queue[head++];
      order.push_back(u);
      for (std::int64_t e = graph.indptr[u]; e < graph.indptr[u + 1]; ++e) {
        const int v = CheckedVertex(graph.indices[e], n);
        if (!taken[v]) {
          taken[v] = 1;
          queue.push_back(v);
        }
      }
    }
    // Reached but not taken: free for later patches.
    for (std::size_t k = head; k < queue.size(); ++k) taken[queue[k]] = 0;
  }
  return order;
}

// Every row of the upper-only `matrix` (positions as the vertices of
// `graph`), by TriangularShortestPaths over batches of sources in position
// order.
void TriangularAllPairs(const NeighbourGraph& graph, GeodesicMatrix& matrix, const std::string& what,
                        Reporter& reporter) {
  if (!matrix.upper_only()) throw std::logic_error("TriangularAllPairs: needs an upper-only matrix");
  const int n = graph.vertices();
  tbb::enumerable_thread_specific<TriangularShortestPaths> paths(
      [&] { return TriangularShortestPaths(graph, matrix); });
  tbb::enumerable_thread_specific<std::vector<double>> rows([n] { return std::vector<double>(n); });
  const int report_every = std::max(kGeodesicBatch, n / 50);
  // columns[k * n + v] = D(v, first + k) for the finished v < first.
  std::vector<float> columns(static_cast<std::size_t>(kGeodesicBatch) * n);
  // within[a * kGeodesicBatch + b]: the search from first + a's distance to
  // first + b, both ends of every pair inside the batch.
  std::vector<double> within(static_cast<std::size_t>(kGeodesicBatch) * kGeodesicBatch);
  for (int first = 0, reported = 0; first < n; first += kGeodesicBatch) {
    ThrowIfCancelled(reporter);
    const int end = std::min(n, first + kGeodesicBatch);
    tbb::parallel_for(tbb::blocked_range<int>(0, first, 256), [&](const tbb::blocked_range<int>& r) {
      for (int v = r.begin(); v < r.end(); ++v) {
        for (int k = 0; k < end - first; ++k) {
          columns[static_cast<std::size_t>(k) * n + v] = static_cast<float>(
              matrix.single_precision() ? matrix.RowF(v)[first + k] : matrix.RowD(v)[first + k]);
        }
      }
    });
    tbb::parallel_for(tbb::blocked_range<int>(first, end, 1), [&](const tbb::blocked_range<int>& r) {
      TriangularShortestPaths& sp = paths.local();
      std::vector<double>& row = rows.local();
      for (int s = r.begin(); s < r.end(); ++s) {
        sp.From(s, first, columns.data() + static_cast<std::size_t>(s - first) * n, row.data());
        std::copy(row.begin() + first, row.begin() + end,
                  within.begin() + static_cast<std::size_t>(s - first) * kGeodesicBatch);
        matrix.SetRowFrom(s, s, row.data());
      }
    });
    // Pairs within the batch were searched from both ends, summed along
    // different paths or in a different order; both bound the same distance
    // from above (up to rounding), so the smaller is kept.
    for (int s = first; s < end; ++s) {
      for (int t = s + 1; t < end; ++t) {
        const double shorter = std::min(within[static_cast<std::size_t>(s - first) * kGeodesicBatch + (t - first)],
                                        within[static_cast<std::size_t>(t - first) * kGeodesicBatch + (s - first)]);
        if (matrix.single_precision()) {
          matrix.MutableRowF(s)[t] = static_cast<float>(shorter);
        } else {
          matrix.MutableRowD(s)[t] = shorter;
        }
      }
    }
    if (end - reported >= report_every || end == n) {
      reporter.Progress(static_cast<double>(end) / n, what);
      reported = end;
    }
  }
}

// Y = -1/2 J D^2 J X for a block X without forming J D^2 J: centre X's
// columns, multiply by the squared distances, centre the result's columns.
// One pass over the stored matrix per block. An upper-only matrix is read
// twice, each half once: the rows times X (each output row owned by one
// task), then the transpose, column tiles into their own output rows; so
// the sums are formed in the same order on every thread count.
class CentredSquaredDistancesBlock {
 public:
  explicit CentredSquaredDistancesBlock(const GeodesicMatrix& d) : d_(d) {}

  void operator()(const VectorBlock& x_in, VectorBlock* y_out) const {
    const int n = d_.size();
    const int b = static_cast<int>(x_in.cols());
    const VectorBlock x = x_in.rowwise() - x_in.colwise().mean();
    VectorBlock& y = *y_out;
    y.setZero(n, b);
    if (d_.upper_only()) {
      UpperRowsTimesBlock(x, &y);
      UpperTransposeTimesBlock(x, &y);
    } else {
      RowsTimesBlock(x, &y);
    }
    y = -0.5 * (y.rowwise() - y.colwise().mean());
  }

 private:
  // Column tiles of 2,048 (a 256 KiB tile of a 16-wide block stays in
  // cache), groups of four rows in parallel.
  static constexpr int kTile = 2048;
  // The transpose's column tiles: one task's output rows.
  static constexpr int kTransposeTile = 512;

  // y(i, :) += sum_j D(i, j)^2 x(j, :) over every column of a full matrix.
  void RowsTimesBlock(const VectorBlock& x, VectorBlock* y_out) const {
    VectorBlock& y = *y_out;
    const int n = d_.size();
    const int b = static_cast<int>(x.cols());
    const int groups = (n + 3) / 4;
    tbb::enumerable_thread_specific<std::vector<double>> buffers(
        [b] { return std::vector<double>(4 * kTile + b); });
    tbb::parallel_for(tbb::blocked_range<int>(0, groups, 4), [&](const tbb::blocked_range<int>& r) {
      std::vector<double>& buffer = buffers.local();
      double* squares = buffer.data();
      double* discard = buffer.data() + 4 * kTile;  // rows past the last
      for (int t = 0; t < n; t += kTile) {
        const int width = std::min(kTile, n - t);
        const double* xt = x.data() + static_cast<std::size_t>(t) * b;
        for (int g = r.begin(); g < r.end(); ++g) {
          double* out[4];
          int rows[4];
          for (int k = 0; k < 4; ++k) {
            rows[k] = std::min(4 * g + k, n - 1);
            out[k] = 4 * g + k < n ? y.data() + static_cast<std::size_t>(rows[k]) * b : discard;
          }
          RowsTimesTile(rows, t, width, xt, b, out, squares);
        }
      }
    });
  }

  // Four rows' columns [t, t + width) times the block rows xt.
  void RowsTimesTile(const int* rows, int t, int width, const double* xt, int b, double* const* out,
                     double* squares) const {
    if (d_.single_precision()) {
      const float* p[4] = {d_.RowF(rows[0]) + t, d_.RowF(rows[1]) + t, d_.RowF(rows[2]) + t, d_.RowF(rows[3]) + t};
      SquaredRowsTimesBlock(p, width, xt, b, out, squares);
    } else {
      const double* p[4] = {d_.RowD(rows[0]) + t, d_.RowD(rows[1]) + t, d_.RowD(rows[2]) + t, d_.RowD(rows[3]) + t};
      SquaredRowsTimesBlock(p, width, xt, b, out, squares);
    }
  }

  double Squared(int i, int j) const {
    const double v = d_.At(i, j);
    return v * v;
  }

  // y(i, :) += sum_{j > i} D(i, j)^2 x(j, :): groups of four rows over the
  // columns right of the group, the few inside it one by one; rows after
  // the last whole group one by one.
  void UpperRowsTimesBlock(const VectorBlock& x, VectorBlock* y_out) const {
    VectorBlock& y = *y_out;
    const int n = d_.size();
    const int b = static_cast<int>(x.cols());
    const int groups = n / 4;
    tbb::enumerable_thread_specific<std::vector<double>> buffers([] { return std::vector<double>(4 * kTile); });
    tbb::parallel_for(tbb::blocked_range<int>(0, groups, 4), [&](const tbb::blocked_range<int>& r) {
      double* squares = buffers.local().data();
      for (int g = r.begin(); g < r.end(); ++g) {
        const int i0 = 4 * g;
        for (int a = 0; a < 4; ++a) {
          for (int j = i0 + a + 1; j < i0 + 4; ++j) y.row(i0 + a) += Squared(i0 + a, j) * x.row(j);
        }
      }
      for (int t = 0; t < n; t += kTile) {
        for (int g = r.begin(); g < r.end(); ++g) {
          const int i0 = 4 * g;
          const int begin = std::max(t, i0 + 4), end = std::min(n, t + kTile);
          if (begin >= end) continue;
          const int rows[4] = {i0, i0 + 1, i0 + 2, i0 + 3};
          double* out[4];
          for (int k = 0; k < 4; ++k) out[k] = y.data() + static_cast<std::size_t>(i0 + k) * b;
          RowsTimesTile(rows, begin, end - begin, x.data() + static_cast<std::size_t>(begin) * b, b, out, squares);
        }
      }
    });
    for (int i = 4 * groups; i < n; ++i) {
      for (int j = i + 1; j < n; ++j) y.row(i) += Squared(i, j) * x.row(j);
    }
  }

  // y(j, :) += sum_{i < j} D(i, j)^2 x(i, :): each task one tile of output
  // rows j, taking the rows above them in order, a group at a time
  // (TransposeGroupRows).
  void UpperTransposeTimesBlock(const VectorBlock& x, VectorBlock* y_out) const {
    VectorBlock& y = *y_out;
    const int n = d_.size();
    const int b = static_cast<int>(x.cols());
    const int rows = TransposeGroupRows(b);
    const int groups = n / rows;
    const int tiles = (n + kTransposeTile - 1) / kTransposeTile;
    tbb::enumerable_thread_specific<std::vector<double>> buffers(
        [] { return std::vector<double>(8 * kTransposeTile); });
    tbb::parallel_for(0, tiles, [&](int tile) {
      double* squares = buffers.local().data();
      const int t = tile * kTransposeTile, t_end = std::min(n, t + kTransposeTile);
      for (int g = 0; g < groups && rows * g < t_end; ++g) {
        const int i0 = rows * g;
        // Columns inside the group: j in (i, i0 + rows), one by one.
        for (int a = 0; a < rows; ++a) {
          for (int j = std::max(t, i0 + a + 1); j < std::min(t_end, i0 + rows); ++j) {
            y.row(j) += Squared(i0 + a, j) * x.row(i0 + a);
          }
        }
        const int begin = std::max(t, i0 + rows);
        if (begin >= t_end) continue;
        const double* xr[8];
        const float* pf[8];
        const double* pd[8];
        for (int k = 0; k < rows; ++k) {
          xr[k] = x.data() + static_cast<std::size_t>(i0 + k) * b;
          if (d_.single_precision()) {
            pf[k] = d_.RowF(i0 + k) + begin;
          } else {
            pd[k] = d_.RowD(i0 + k) + begin;
          }
        }
        double* yt = y.data() + static_cast<std::size_t>(begin) * b;
        if (d_.single_precision()) {
          SquaredRowsIntoColumns(pf, t_end - begin, xr, b, yt, squares);
        } else {
          SquaredRowsIntoColumns(pd, t_end - begin, xr, b, yt, squares);
        }
      }
      for (int i = rows * groups; i < n; ++i) {
        for (int j = std::max(t, i + 1); j < t_end; ++j) y.row(j) += Squared(i, j) * x.row(i);
      }
    });
  }

  const GeodesicMatrix& d_;
};

MdsResult DenseMds(const GeodesicMatrix& distances, int dims) {
  const Eigen::MatrixXd b = CentredGram(distances);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(b);
  if (eig.info() != Eigen::Success) throw std::runtime_error("dense MDS: eigensolver failed");
  const Eigen::VectorXd values = eig.eigenvalues().reverse();
  const Eigen::MatrixXd vectors = eig.eigenvectors().rowwise().reverse();
  return MdsFromEigenpairs(values, vectors, dims, "dense");
}

}  // namespace

MdsResult MdsFromEigenpairs(const Eigen::VectorXd& values, const Eigen::MatrixXd& vectors, int dims,
                            std::string solver) {
  MdsResult result;
  const int n = static_cast<int>(vectors.rows());
  result.coords = Eigen::MatrixXd::Zero(n, dims);
  result.eigenvalues = Eigen::VectorXd::Zero(dims);
  const int have = std::min<int>(dims, static_cast<int>(values.size()));
  for (int i = 0; i < have; ++i) {
    result.eigenvalues[i] = values[i];
    result.coords.col(i) = vectors.col(i) * std::sqrt(std::max(values[i], 0.0));
  }
  FixSigns(&result.coords);
  result.solver = std::move(solver);
  return result;
}

Eigen::MatrixXd CentredGram(const GeodesicMatrix& distances) {
  const int n = distances.size();
  Eigen::MatrixXd squared(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) squared(i, j) = distances(i, j) * distances(i, j);
  }
  const Eigen::VectorXd row_mean = squared.rowwise().mean();
  const double grand_mean = row_mean.mean();
  Eigen::MatrixXd b(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      b(i, j) = -0.5 * (squared(i, j) - row_mean[i] - row_mean[j] + grand_mean);
    }
  }
  return b;
}

bool EmbedOptions::Check(std::string* error) const {
  const bool landmark_mds = landmarks > 0 && landmarks != kAutoLandmarks;
  return EmbedParams().Check(*this, error) &&
         (!landmark_mds || OptionAbove(error, "embed.landmarks", landmarks, "embed.dims", dims,
                                       "landmark MDS needs more landmarks than dimensions")) &&
         OptionAbove(error, "embed.auto_landmarks", auto_landmarks, "embed.dims", dims);
}

const ParamTable<EmbedOptions>& EmbedParams() {
  static const ParamTable<EmbedOptions> table =
      ParamTable<EmbedOptions>("embed")
          .Int("dims", &EmbedOptions::dims, 1, 50,
               "dmax: the largest dimension embedded and analysed")
          .Int("landmarks", &EmbedOptions::landmarks, 0, 1'000'000,
               "0: exact classical MDS; n > 0: landmark MDS with n landmarks; auto: exact up to "
               "embed.exact_limit points, else embed.auto_landmarks landmarks",
               {{"auto", kAutoLandmarks}})
          .Int("exact_limit", &EmbedOptions::exact_limit, 1, 100'000,
               "largest point count embedded exactly when embed.landmarks = auto "
               "(the geodesic matrix takes 2 N^2 bytes)")
          .Int("auto_landmarks", &EmbedOptions::auto_landmarks, 2, 1'000'000,
               "landmark count used by embed.landmarks = auto above embed.exact_limit")
          .Choice("landmark_rule", &EmbedOptions::landmark_rule, {"random", "farthest"},
                  "landmarks drawn at random (seeded; computed in parallel) or farthest-point "
                  "(sequential)")
          .Int("seed", &EmbedOptions::seed, 0, 2'147'483'647,
               "seed of the random landmarks and of the sampled points kept for the residual")
          .Int("landmark_partners", &EmbedOptions::landmark_partners, 0, 100'000'000,
               "landmark mode (random landmarks): points drawn at random whose distances to "
               "every landmark are kept for the residual stage; 0: none")
          .Int("residual_sources", &EmbedOptions::residual_sources, 0, 1'000'000,
               "exact mode: points drawn at random whose distances to every point are kept for "
               "the residual stage; 0: none");
  return table;
}

// ---------------------------------------------------------------------------

ShortestPaths::ShortestPaths(const NeighbourGraph& graph) : graph_(graph) {
  for (double w : graph.weights) {
    if (!(w >= 0) || !std::isfinite(w)) {
      throw std::logic_error("ShortestPaths: edge weights must be finite and non-negative");
    }
  }
}

void ShortestPaths::From(int source, double* dist) {
  const int n = graph_.vertices();
  if (source < 0 || source >= n) throw std::logic_error("ShortestPaths: source out of range");
  std::fill(dist, dist + n, kInf);
  heap_.clear();
  const std::int64_t* indptr = graph_.indptr.data();
  const std::int32_t* indices = graph_.indices.data();
  const double* weights = graph_.weights.data();
  dist[source] = 0.0;
  heap_.push(0.0, source);
  while (!heap_.empty()) {
    const RadixHeap::Entry top = heap_.pop();
    const std::int32_t u = top.vertex;
    const double du = RadixHeap::KeyValue(top.key);
    if (du != dist[u]) continue;  // lowered since it was pushed
    for (std::int64_t e = indptr[u]; e < indptr[u + 1]; ++e) {
      const std::int32_t v = indices[e];
      const double candidate = du + weights[e];
      if (candidate < dist[v]) {
        dist[v] = candidate;
        heap_.push(candidate, v);
      }
    }
  }
}

std::vector<int> LocalityOrder(const NeighbourGraph& graph) {
  const int n = graph.vertices();
  // Breadth-first order; each component started from its lowest vertex,
  // the first from the vertex a breadth-first search from 0 reaches last.
  auto bfs = [&graph, n](int start, std::vector<int>& out, std::vector<int>& rank) {
    std::size_t head = out.size();
    rank[start] = static_cast<int>(out.size());
    out.push_back(start);
    while (head < out.size()) {
      const int u = out[head++];
      for (std::int64_t e = graph.indptr[u]; e < graph.indptr[u + 1]; ++e) {
        const int v = CheckedVertex(graph.indices[e], n);
        if (rank[v] < 0) {
          rank[v] = static_cast<int>(out.size());
          out.push_back(v);
        }
      }
    }
  };
  std::vector<int> rank(n, -1), probe, order;
  int start = 0;
  if (n > 0) {
    bfs(0, probe, rank);
    start = probe.back();
    std::fill(rank.begin(), rank.end(), -1);
  }
  order.reserve(n);
  if (n > 0) bfs(start, order, rank);
  for (int v = 0; v < n; ++v) {
    if (rank[v] < 0) bfs(v, order, rank);
  }
  return order;
}

NeighbourGraph LocalityOrdered(const NeighbourGraph& graph, std::vector<int>* order) {
  const int n = graph.vertices();
  *order = LocalityOrder(graph);
  std::vector<int> rank(n);
  for (int i = 0; i < n; ++i) rank[(*order)[i]] = i;
  NeighbourGraph out;
  out.indptr.reserve(n + 1);
  out.indices.reserve(graph.indices.size());
  out.weights.reserve(graph.weights.size());
  out.point_index.reserve(n);
  out.indptr.push_back(0);
  for (int i = 0; i < n; ++i) {
    const int old = (*order)[i];
    for (std::int64_t e = graph.indptr[old]; e < graph.indptr[old + 1]; ++e) {
      out.indices.push_back(rank[graph.indices[e]]);
      out.weights.push_back(graph.weights[e]);
    }
    out.indptr.push_back(static_cast<std::int64_t>(out.indices.size()));
    out.point_index.push_back(old < static_cast<int>(graph.point_index.size()) ? graph.point_index[old] : old);
  }
  return out;
}

void RequireConnected(const NeighbourGraph& graph, const std::string& method) {
  const int n = graph.vertices();
  if (n == 0) throw InputError("graph", "graph '" + method + "' has no vertices");
  std::vector<char> seen(n, 0);
  std::vector<std::int32_t> stack{0};
  seen[0] = 1;
  int reached = 1;
  while (!stack.empty()) {
    const std::int32_t u = stack.back();
    stack.pop_back();
    for (std::int64_t e = graph.indptr[u]; e < graph.indptr[u + 1]; ++e) {
      const std::int32_t v = CheckedVertex(graph.indices[e], n);
      if (!seen[v]) {
        seen[v] = 1;
        ++reached;
        stack.push_back(v);
      }
    }
  }
  if (reached == n) return;
  const int first = static_cast<int>(std::find(seen.begin(), seen.end(), 0) - seen.begin());
  const std::int64_t row = first < static_cast<int>(graph.point_index.size())
                               ? graph.point_index[first]
                               : first;
  throw InputError("graph",
                   "graph '" + method + "' is disconnected: " + WithThousands(n - reached) + " of " +
                       WithThousands(n) + " vertices cannot be reached from vertex 0, the first being " +
                       "vertex " + std::to_string(first) + " (trajectory row " +
                       std::to_string(row) + "); geodesic distances are undefined there. Set "
                       "neighbours.connect to connect or largest, or raise neighbours.k");
}

template <class T>
T* LargeBlockAllocator<T>::allocate(std::size_t count) {
  constexpr std::size_t kHugePage = std::size_t{2} << 20;
  const std::size_t bytes = count * sizeof(T);
  void* p = nullptr;
  if (bytes >= 2 * kHugePage) {
    p = std::aligned_alloc(kHugePage, (bytes + kHugePage - 1) / kHugePage * kHugePage);
    if (p) madvise(p, bytes, MADV_HUGEPAGE);  // advice only: failure is harmless
  } else {
    p = std::malloc(std::max<std::size_t>(bytes, 1));
  }
  if (!p) throw std::bad_alloc();
  return static_cast<T*>(p);
}
template struct LargeBlockAllocator<float>;
template struct LargeBlockAllocator<double>;

GeodesicMatrix::GeodesicMatrix(int n, bool single_precision) : GeodesicMatrix(n, n, single_precision) {}

GeodesicMatrix::GeodesicMatrix(int rows, int n, bool single_precision)
    : n_(n), rows_(rows), single_(single_precision) {
  const std::size_t cells = static_cast<std::size_t>(rows) * n;
  if (single_) {
    f_.resize(cells);
  } else {
    d_.resize(cells);
  }
}

GeodesicMatrix::GeodesicMatrix(std::vector<int> order, bool single_precision)
    : GeodesicMatrix(static_cast<int>(order.size()), single_precision) {
  SetOrder(std::move(order));
}

GeodesicMatrix GeodesicMatrix::Symmetric(std::vector<int> order, bool single_precision) {
  GeodesicMatrix m(0, 0, single_precision);
  m.n_ = m.rows_ = static_cast<int>(order.size());
  m.upper_only_ = true;
  const std::size_t n = order.size();
  if (single_precision) {
    m.f_.resize(n * (n + 1) / 2);
  } else {
    m.d_.resize(n * (n + 1) / 2);
  }
  m.SetOrder(std::move(order));
  return m;
}

void GeodesicMatrix::SetOrder(std::vector<int> order) {
  rank_.assign(order.size(), -1);
  for (std::size_t p = 0; p < order.size(); ++p) {
    const int v = order[p];
    if (v < 0 || v >= n_ || rank_[v] >= 0) throw std::logic_error("GeodesicMatrix: order is not a permutation");
    rank_[v] = static_cast<int>(p);
  }
  order_ = std::move(order);
}

void GeodesicMatrix::VertexRow(int v, double* dist) const {
  const int p = Position(v);
  // Row p's stored columns in one sweep; an upper-only matrix's columns
  // before p are column p of the rows above.
  for (int q = upper_only_ ? p : 0; q < n_; ++q) dist[Vertex(q)] = At(p, q);
  if (upper_only_) {
    for (int q = 0; q < p; ++q) dist[Vertex(q)] = At(q, p);
  }
}

void GeodesicMatrix::SetRowFrom(int i, int begin, const double* dist) {
  if (upper_only_ && begin < i) throw std::logic_error("GeodesicMatrix::SetRowFrom: below the diagonal");
  const std::size_t at = RowStart(i);
  if (single_) {
    for (int j = begin; j < n_; ++j) f_[at + j] = static_cast<float>(dist[j]);
  } else {
    std::copy(dist + begin, dist + n_, d_.begin() + at + begin);
  }
}

void GeodesicMatrix::SetRow(int i, const double* dist) {
  if (upper_only_) throw std::logic_error("GeodesicMatrix::SetRow: an upper-only matrix has no whole rows");
  const std::size_t at = RowStart(i);
  if (single_) {
    for (int j = 0; j < n_; ++j) f_[at + j] = static_cast<float>(dist[j]);
  } else {
    std::copy(dist, dist + n_, d_.begin() + at);
  }
}

GeodesicMatrix AllPairsGeodesics(const NeighbourGraph& graph, const std::string& method,
                                 Reporter& reporter) {
  RequireConnected(graph, method);
  const int n = graph.vertices();
  std::vector<int> sources = PatchOrder(graph);
  const NeighbourGraph by_position = Relabelled(graph, sources);
  GeodesicMatrix matrix = GeodesicMatrix::Symmetric(std::move(sources), n > kDoublePrecisionGeodesicLimit);
  TriangularAllPairs(by_position, matrix, method + ": geodesic distances", reporter);
  return matrix;
}


GeodesicMatrix GeodesicRowsFrom(const NeighbourGraph& graph, const std::vector<int>& sources,
                                const std::string& what, Reporter& reporter,
                                const RowsBatchDone& after_batch) {
  RequireConnected(graph, what);
  const int n = graph.vertices();
  for (int s : sources) {
    if (s < 0 || s >= n) throw std::logic_error("GeodesicRowsFrom: source out of range");
  }
  GeodesicMatrix rows(static_cast<int>(sources.size()), n, n > kDoublePrecisionGeodesicLimit);
  std::vector<int> row_for(sources.size());
  for (std::size_t k = 0; k < sources.size(); ++k) row_for[k] = static_cast<int>(k);
  ReusingRows(graph, sources, row_for, rows, what, reporter, after_batch);
  return rows;
}

// ---------------------------------------------------------------------------

void FixSigns(Eigen::MatrixXd* columns) {
  for (Eigen::Index c = 0; c < columns->cols(); ++c) {
    Eigen::Index at = 0;
    double best = -1.0;
    for (Eigen::Index r = 0; r < columns->rows(); ++r) {
      const double a = std::abs((*columns)(r, c));
      if (a > best) {
        best = a;
        at = r;
      }
    }
    if (columns->rows() > 0 && (*columns)(at, c) < 0) columns->col(c) *= -1.0;
  }
}

MdsResult ClassicalMds(const GeodesicMatrix& distances, int dims, Reporter& reporter,
                       const Eigen::MatrixXd& start) {
  const int n = distances.size();
  const int block = MdsBlockWidth(dims);
  if (DenseMdsFor(n, dims)) return DenseMds(distances, dims);
  reporter.Progress(0.0, "classical MDS (block Krylov)");
  const CentredSquaredDistancesBlock op(distances);
  Eigen::MatrixXd start_by_position;
  if (start.size() > 0) {
    if (start.rows() != n || start.cols() != block) {
      throw std::logic_error("ClassicalMds: the start block must be n x MdsBlockWidth(dims)");
    }
    start_by_position.resize(n, block);
    const std::vector<int>& order = distances.order();
    for (int p = 0; p < n; ++p) start_by_position.row(p) = start.row(order.empty() ? p : order[p]);
  }
  const BlockEigenpairs eig =
      BlockKrylovEigenpairs(n, dims, block, std::cref(op), kMdsTolerance, 400, start_by_position);
  reporter.Progress(1.0, "classical MDS (block Krylov)");
  std::ostringstream solver;
  solver << "block Krylov (" << block << " vectors, " << eig.passes
         << " passes over the matrix; largest relative residual " << std::setprecision(2)
         << eig.residual << ")";
  // The operator's rows are the matrix's positions: back to vertices.
  Eigen::MatrixXd vectors(eig.vectors.rows(), eig.vectors.cols());
  const std::vector<int>& order = distances.order();
  for (int p = 0; p < n; ++p) vectors.row(order.empty() ? p : order[p]) = eig.vectors.row(p);
  MdsResult result = MdsFromEigenpairs(eig.values, vectors, dims, solver.str());
  result.residual = eig.residual;
  return result;
}

namespace {

// Asks for transparent huge pages over the whole 2 MiB pages inside a new,
// untouched block (advice only): the landmark rows of a million points take
// over a gigabyte, which is otherwise a page fault per 4 KiB.
void AdviseHugePages(void* block, std::size_t bytes) {
  constexpr std::uintptr_t kHugePage = std::uintptr_t{2} << 20;
  const auto begin = (reinterpret_cast<std::uintptr_t>(block) + kHugePage - 1) & ~(kHugePage - 1);
  const auto end = (reinterpret_cast<std::uintptr_t>(block) + bytes) & ~(kHugePage - 1);
  if (end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
}

void ResizeLandmarkRows(Landmarks* landmarks, int count, int n) {
  landmarks->distances.resize(count, n);
  AdviseHugePages(landmarks->distances.data(), landmarks->distances.size() * sizeof(float));
}

// A graph's vertices in the locality order (LocalityOrdered) and the packed
// graph over them, for the landmark searches.
struct LandmarkSearchGraph {
  explicit LandmarkSearchGraph(const NeighbourGraph& graph)
      : order(LocalityOrder(graph)), rank(order.size()), packed(graph, order) {
    for (std::size_t i = 0; i < order.size(); ++i) rank[order[i]] = static_cast<int>(i);
  }
  std::vector<int> order;  // order[local] = vertex
  std::vector<int> rank;   // rank[vertex] = local
  PackedGraph packed;
};

}  // namespace

Landmarks FarthestPointLandmarks(const NeighbourGraph& graph, int count, Reporter& reporter) {
  RequireConnected(graph, "landmarks");
  const int n = graph.vertices();
  count = std::min(count, n);
  Landmarks result;
  ResizeLandmarkRows(&result, count, n);
  // Work in the locality order; ties are broken by the original index.
  LandmarkSearchGraph local(graph);
  const std::vector<int>& order = local.order;
  std::vector<float> row(n);
  std::vector<float> nearest(n, std::numeric_limits<float>::infinity());
  PackedShortestPaths paths(local.packed);
  auto farthest = [&order, n](const std::vector<float>& d) {
    int best = 0;
    for (int i = 1; i < n; ++i) {
      if (d[i] > d[best] || (d[i] == d[best] && order[i] < order[best])) best = i;
    }
    return best;
  };
  paths.From(local.rank[0], row.data());
  int next = farthest(row);
  for (int k = 0; k < count; ++k) {
    ThrowIfCancelled(reporter);
    result.vertices.push_back(order[next]);
    float* out = result.distances.data() + static_cast<std::size_t>(k) * n;
    paths.From(next, out);
    for (int j = 0; j < n; ++j) nearest[j] = std::min(nearest[j], out[j]);
    next = farthest(nearest);
    if ((k + 1) % 16 == 0 || k + 1 == count) {
      reporter.Progress(static_cast<double>(k + 1) / count, "farthest-point landmarks");
    }
  }
  result.order = std::move(local.order);
  result.column = std::move(local.rank);
  return result;
}

Landmarks RandomLandmarks(const NeighbourGraph& graph, int count, std::uint64_t seed,
                          Reporter& reporter) {
  RequireConnected(graph, "landmarks");
  const int n = graph.vertices();
  count = std::min(count, n);
  Landmarks result;
  result.vertices = SeededSample(n, count, seed);
  ResizeLandmarkRows(&result, count, n);
  LandmarkSearchGraph local(graph);
  tbb::enumerable_thread_specific<PackedShortestPaths> paths(
      [&local] { return PackedShortestPaths(local.packed); });
  const int chunk = std::max(16, count / 20);
  for (int begin = 0; begin < count; begin += chunk) {
    ThrowIfCancelled(reporter);
    const int end = std::min(count, begin + chunk);
    tbb::parallel_for(tbb::blocked_range<int>(begin, end, 1), [&](const tbb::blocked_range<int>& r) {
      PackedShortestPaths& search = paths.local();
      for (int k = r.begin(); k < r.end(); ++k) {
        search.From(local.rank[result.vertices[k]],
                    result.distances.data() + static_cast<std::size_t>(k) * n);
      }
    });
    reporter.Progress(static_cast<double>(end) / count, "random landmarks");
  }
  result.order = std::move(local.order);
  result.column = std::move(local.rank);
  return result;
}

MdsResult LandmarkMds(const Landmarks& landmarks, int dims, Reporter& reporter) {
  const int m = static_cast<int>(landmarks.vertices.size());
  const Eigen::Index n = landmarks.distances.cols();
  // Squared distances among the landmarks, symmetrised.
  Eigen::MatrixXd delta(m, m);
  for (int a = 0; a < m; ++a) {
    for (int b = 0; b < m; ++b) {
      const double d = 0.5 * (static_cast<double>(landmarks.Distance(a, landmarks.vertices[b])) +
                              landmarks.Distance(b, landmarks.vertices[a]));
      delta(a, b) = d * d;
    }
  }
  const Eigen::VectorXd delta_mean = delta.rowwise().mean();
  const double grand = delta_mean.mean();
  Eigen::MatrixXd b(m, m);
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < m; ++j) {
      b(i, j) = -0.5 * (delta(i, j) - delta_mean[i] - delta_mean[j] + grand);
    }
  }
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(b);
  if (eig.info() != Eigen::Success) throw std::runtime_error("landmark MDS: eigensolver failed");
  const Eigen::VectorXd values = eig.eigenvalues().reverse();
  const Eigen::MatrixXd vectors = eig.eigenvectors().rowwise().reverse();
  // Pseudo-inverse transpose of the landmark coordinates: v_i' / sqrt(l_i).
  Eigen::MatrixXd pinv = Eigen::MatrixXd::Zero(dims, m);
  for (int i = 0; i < std::min(dims, m); ++i) {
    if (values[i] > 0) pinv.row(i) = vectors.col(i).transpose() / std::sqrt(values[i]);
  }
  // Distance-based triangulation: y_x = -1/2 pinv (delta_x - delta_mean),
  // one matrix product per block of points. The blocks are fixed, so the
  // sums do not depend on the thread count.
  Eigen::MatrixXd y(dims, n);
  const Eigen::MatrixXd half_pinv = -0.5 * pinv;
  constexpr Eigen::Index kBlock = 512;
  const Eigen::Index blocks = (n + kBlock - 1) / kBlock;
  reporter.Progress(0.0, "landmark triangulation");
  tbb::parallel_for(tbb::blocked_range<Eigen::Index>(0, blocks, 1),
                    [&](const tbb::blocked_range<Eigen::Index>& r) {
                      Eigen::MatrixXd centred(m, kBlock);
                      for (Eigen::Index block = r.begin(); block < r.end(); ++block) {
                        const Eigen::Index begin = block * kBlock;
                        const Eigen::Index width = std::min(kBlock, n - begin);
                        for (int k = 0; k < m; ++k) {
                          const float* row = landmarks.distances.data() + static_cast<std::size_t>(k) * n + begin;
                          for (Eigen::Index j = 0; j < width; ++j) {
                            const double d = row[j];
                            centred(k, j) = d * d - delta_mean[k];
                          }
                        }
                        y.middleCols(begin, width).noalias() = half_pinv * centred.leftCols(width);
                      }
                    },
                    tbb::simple_partitioner());
  // PCA alignment: centred, axes by decreasing variance.
  const Eigen::VectorXd centre = y.rowwise().mean();
  y.colwise() -= centre;
  const Eigen::MatrixXd scatter = y * y.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> pca(scatter);
  const Eigen::MatrixXd axes = pca.eigenvectors().rowwise().reverse();
  MdsResult result;
  const Eigen::MatrixXd aligned = (axes.transpose() * y).transpose();
  if (landmarks.order.empty()) {
    result.coords = aligned;
  } else {
    result.coords.resize(n, dims);
    for (Eigen::Index j = 0; j < n; ++j) result.coords.row(landmarks.order[j]) = aligned.row(j);
  }
  FixSigns(&result.coords);
  result.eigenvalues = result.coords.colwise().squaredNorm().transpose();
  result.solver = "landmark (" + std::to_string(m) + " landmarks, dense)";
  reporter.Progress(1.0, "landmark triangulation");
  return result;
}

namespace {

// Landmark mode: every random landmark against a seeded sample of
// options.landmark_partners points.
void KeepLandmarkPairs(const Landmarks& chosen, const EmbedOptions& options, int n,
                       MethodEmbedding* embedding, nlohmann::json* info) {
  const int partners = std::min(options.landmark_partners, n);
  if (partners == 0) return;
  std::vector<int> sample = SeededSample(n, partners, static_cast<std::uint64_t>(options.seed) + 1);
  std::sort(sample.begin(), sample.end());
  embedding->kept_sources.assign(chosen.vertices.begin(), chosen.vertices.end());
  embedding->kept_partners.assign(sample.begin(), sample.end());
  embedding->kept_distances.resize(static_cast<Eigen::Index>(chosen.vertices.size()), partners);
  for (Eigen::Index k = 0; k < embedding->kept_distances.rows(); ++k) {
    for (int p = 0; p < partners; ++p) {
      embedding->kept_distances(k, p) = chosen.Distance(static_cast<int>(k), sample[p]);
    }
  }
  (*info)["landmark_partners"] = partners;
}

// Exact mode: the rows of a seeded sample of options.residual_sources
// points, against every point (column = vertex). The matrix is read in its
// own order: a source's stored row, then the columns above it row by row
// (element by element in vertex order would be a cache miss each).
Landmarks SampledRows(const GeodesicMatrix& geodesics, const EmbedOptions& options) {
  const int n = geodesics.size();
  const int sources = std::min(options.residual_sources, n);
  Landmarks rows;
  if (sources == 0) return rows;
  rows.vertices = SeededSample(n, sources, static_cast<std::uint64_t>(options.seed) + 2);
  auto& kept = rows.distances;
  kept.resize(sources, n);
  const GeodesicMatrix& m = geodesics;
  // (position, k) by position.
  std::vector<std::pair<int, int>> by_position(sources);
  for (int k = 0; k < sources; ++k) by_position[k] = {m.Position(rows.vertices[k]), k};
  std::sort(by_position.begin(), by_position.end());
  const bool upper = m.upper_only();
  // Row p's columns [p, n) (every column for a whole matrix).
  tbb::parallel_for(0, sources, [&](int s) {
    const auto [p, k] = by_position[s];
    for (int q = upper ? p : 0; q < n; ++q) kept(k, m.Vertex(q)) = static_cast<float>(m.At(p, q));
  });
  // Upper-only: columns [0, p) of row p, as row q's column p for q < p.
  if (upper) {
    tbb::parallel_for(tbb::blocked_range<int>(0, n, 64), [&](const tbb::blocked_range<int>& r) {
      for (int q = r.begin(); q < r.end(); ++q) {
        auto first = std::upper_bound(by_position.begin(), by_position.end(), std::make_pair(q, sources));
        for (auto it = first; it != by_position.end(); ++it) {
          kept(it->second, m.Vertex(q)) = static_cast<float>(m.At(q, it->first));
        }
      }
    });
  }
  return rows;
}

// The sampled rows (SampledRows) as the residual stage's pairs: every
// kept source against every one of the n points.
void KeepExactRows(Landmarks&& rows, int n, MethodEmbedding* embedding, nlohmann::json* info) {
  if (rows.vertices.empty()) return;
  embedding->kept_sources.assign(rows.vertices.begin(), rows.vertices.end());
  embedding->kept_partners.resize(n);
  std::iota(embedding->kept_partners.begin(), embedding->kept_partners.end(), 0);
  embedding->kept_distances = std::move(rows.distances);
  (*info)["residual_sources"] = rows.vertices.size();
}

// The iterative MDS's start block (n x MdsBlockWidth(dims), by vertex):
// landmark MDS of the first kMaxMdsStartRows kept rows in its leading
// `dims` columns, approximations of the eigenvectors wanted; the other
// columns zero, which the solver fills with its pseudo-random ones, so the
// Krylov space still starts from generic directions. Empty when the dense
// solver runs or the rows are fewer than twice the block. info's
// "mds_start" says which start the iterative solver gets.
Eigen::MatrixXd MdsStartBlock(const Landmarks& kept, int dims, int n, nlohmann::json* info) {
  if (DenseMdsFor(n, dims)) return Eigen::MatrixXd();
  const int block = MdsBlockWidth(dims);
  const int rows = static_cast<int>(std::min<std::size_t>(kept.vertices.size(), kMaxMdsStartRows));
  if (rows < 2 * block) {
    (*info)["mds_start"] = "a fixed pseudo-random block";
    return Eigen::MatrixXd();
  }
  (*info)["mds_start"] = "landmark MDS of " + std::to_string(rows) + " kept rows, " + std::to_string(dims) +
                         " of " + std::to_string(block) + " vectors";
  Eigen::MatrixXd start = Eigen::MatrixXd::Zero(n, block);
  if (rows == static_cast<int>(kept.vertices.size())) {
    start.leftCols(dims) = LandmarkMds(kept, dims, SilentReporter()).coords;
  } else {
    Landmarks first;
    first.vertices.assign(kept.vertices.begin(), kept.vertices.begin() + rows);
    first.distances = kept.distances.topRows(rows);
    start.leftCols(dims) = LandmarkMds(first, dims, SilentReporter()).coords;
  }
  return start;
}

}  // namespace

// ---------------------------------------------------------------------------

MethodEmbedding EmbedGraph(const NeighbourGraph& graph, const EmbedOptions& options,
                           Reporter& reporter, const std::string& method) {
  RequireConnected(graph, method);
  const int n = graph.vertices();
  int landmarks = options.landmarks;
  if (landmarks == kAutoLandmarks) landmarks = n <= options.exact_limit ? 0 : options.auto_landmarks;
  if (landmarks >= n) landmarks = 0;

  MethodEmbedding embedding;
  embedding.point_index = graph.point_index;
  MdsResult mds;
  nlohmann::json info = {{"vertices", n},
                         {"edges", graph.edges() / 2},
                         {"dims", options.dims},
                         {"sign_convention", "the largest-magnitude entry of each axis is positive"}};
  if (landmarks == 0) {
    const GeodesicMatrix geodesics = AllPairsGeodesics(graph, method, reporter);
    ThrowIfCancelled(reporter);
    Landmarks kept = SampledRows(geodesics, options);
    const Eigen::MatrixXd start = MdsStartBlock(kept, options.dims, n, &info);
    mds = ClassicalMds(geodesics, options.dims, reporter, start);
    info["mode"] = "exact";
    info["geodesic_storage"] = geodesics.single_precision() ? "float32" : "float64";
    KeepExactRows(std::move(kept), n, &embedding, &info);
  } else {
    const bool random = options.landmark_rule == "random";
    const Landmarks chosen = random ? RandomLandmarks(graph, landmarks, options.seed, reporter)
                                    : FarthestPointLandmarks(graph, landmarks, reporter);
    ThrowIfCancelled(reporter);
    mds = LandmarkMds(chosen, options.dims, reporter);
    embedding.landmarks.assign(chosen.vertices.begin(), chosen.vertices.end());
    info["mode"] = "landmark";
    info["landmarks"] = chosen.vertices.size();
    info["landmark_rule"] = random ? "uniform at random, embed.seed = " + std::to_string(options.seed)
                                   : "farthest point, starting from the vertex farthest from vertex 0";
    info["geodesic_storage"] = "float32";
    // The residual stage's pairs: random landmark x a seeded sample of
    // points (farthest-point landmarks are no random sample of sources).
    if (random) KeepLandmarkPairs(chosen, options, n, &embedding, &info);
  }
  info["solver"] = mds.solver;
  if (mds.residual > 0) info["eigen_residual"] = mds.residual;
  embedding.coords = std::move(mds.coords);
  embedding.eigenvalues = std::move(mds.eigenvalues);
  for (Eigen::Index i = 0; i < embedding.coords.size(); ++i) {
    if (!std::isfinite(embedding.coords.data()[i])) {
      throw std::logic_error(method + " embedding has a non-finite coordinate");
    }
  }
  embedding.info = std::move(info);
  return embedding;
}

MethodEmbedding EmbedSvd(const Eigen::MatrixXd& points, int dims) {
  const Eigen::Index n = points.rows();
  const Eigen::Index c = points.cols();
  MethodEmbedding embedding;
  embedding.point_index.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) embedding.point_index[i] = i;
  embedding.mean = n > 0 ? Eigen::VectorXd(points.colwise().mean().transpose())
                         : Eigen::VectorXd::Zero(c);
  const Eigen::MatrixXd centred = points.rowwise() - embedding.mean.transpose();
  embedding.components = Eigen::MatrixXd::Zero(dims, c);
  embedding.eigenvalues = Eigen::VectorXd::Zero(dims);
  if (n > 0 && c > 0) {
    Eigen::BDCSVD<Eigen::MatrixXd> svd(centred, Eigen::ComputeThinV);
    const Eigen::Index have = std::min<Eigen::Index>(dims, svd.singularValues().size());
    const double scale = 1.0 / std::max<double>(1.0, static_cast<double>(n - 1));
    for (Eigen::Index i = 0; i < have; ++i) {
      const double s = svd.singularValues()[i];
      embedding.eigenvalues[i] = s * s * scale;
      embedding.components.row(i) = svd.matrixV().col(i).transpose();
    }
    Eigen::MatrixXd axes = embedding.components.transpose();
    FixSigns(&axes);
    embedding.components = axes.transpose();
  }
  embedding.coords = centred * embedding.components.transpose();
  embedding.info = {{"mode", "exact"},
                    {"points", n},
                    {"channels", c},
                    {"dims", dims},
                    {"solver", "BDCSVD of the centred samples"},
                    {"sign_convention", "the largest-magnitude entry of each axis is positive"}};
  if (dims > c) embedding.info["note"] = "axes beyond the channel count are zero";
  return embedding;
}

namespace {

void RequireGraphRows(const NeighbourGraph& graph, const std::string& method, Eigen::Index rows) {
  if (method == "svd") throw InputError("graph", "a graph may not be named 'svd'");
  for (std::int64_t row : graph.point_index) {
    if (row < 0 || row >= rows) {
      throw InputError("graph", "graph '" + method + "' refers to trajectory row " +
                                    std::to_string(row) + ", but the trajectories have " +
                                    WithThousands(rows) + " rows");
    }
  }
}

// ", isomap (exact, 1,234 points, 300 landmarks)".
std::string MethodSummary(const std::string& method, const MethodEmbedding& e, int points) {
  std::ostringstream summary;
  summary << method << " (" << e.info["mode"].get<std::string>() << ", " << WithThousands(points)
          << " points";
  if (e.info.contains("landmarks")) summary << ", " << e.info["landmarks"].get<int>() << " landmarks";
  summary << ")";
  return summary.str();
}

}  // namespace

Embeddings RunEmbedMethod(const std::string& method, const Trajectories& trajectories,
                          const NeighbourGraph* graph, const EmbedOptions& options,
                          Reporter& reporter) {
  std::string error;
  if (!options.Check(&error)) throw InputError("embed parameters", error);
  const Eigen::MatrixXd stacked = trajectories.Stacked();
  if (stacked.rows() == 0) throw InputError("trajectories", "no samples to embed");
  Embeddings result;
  result.dmax = options.dims;
  std::ostringstream summary;
  summary << "embedded " << WithThousands(stacked.rows()) << " samples in " << options.dims
          << (options.dims == 1 ? " dimension: " : " dimensions: ");
  if (method == "svd") {
    result.methods["svd"] = EmbedSvd(stacked, options.dims);
    summary << "svd";
  } else {
    if (graph == nullptr) throw std::logic_error("RunEmbedMethod: " + method + " needs its graph");
    RequireGraphRows(*graph, method, stacked.rows());
    MethodEmbedding& e = result.methods[method];
    e = EmbedGraph(*graph, options, reporter, method);
    summary << MethodSummary(method, e, graph->vertices());
  }
  reporter.Progress(1.0, method + " embedded");
  result.summary = summary.str();
  return result;
}

Embeddings RunEmbed(const Trajectories& trajectories, const Graphs& graphs,
                    const EmbedOptions& options, Reporter& reporter) {
  const Eigen::MatrixXd stacked = trajectories.Stacked();
  if (stacked.rows() == 0) throw InputError("trajectories", "no samples to embed");
  Embeddings result;
  result.dmax = options.dims;
  result.methods["svd"] = EmbedSvd(stacked, options.dims);
  std::ostringstream summary;
  summary << "embedded " << WithThousands(stacked.rows()) << " samples in " << options.dims
          << (options.dims == 1 ? " dimension: svd" : " dimensions: svd");
  for (const auto& [method, graph] : graphs.methods) RequireGraphRows(graph, method, stacked.rows());
  // The methods are independent: embedded at the same time, each using
  // both cores where its own work allows.
  std::map<std::string, MethodEmbedding> embedded;
  for (const auto& [method, graph] : graphs.methods) embedded[method];
  SerialReporter shared(reporter);
  tbb::task_group group;
  for (const auto& [method, graph] : graphs.methods) {
    MethodEmbedding* out = &embedded.at(method);
    group.run([&, out, m = method, g = &graph] { *out = EmbedGraph(*g, options, shared, m); });
  }
  group.wait();
  for (auto& [method, e] : embedded) {
    summary << ", " << MethodSummary(method, e, graphs.methods.at(method).vertices());
    result.methods[method] = std::move(e);
  }
  result.summary = summary.str();
  return result;
}

}  // namespace demoplan
