#include "stages/residual/residual.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <set>
#include <sstream>
#include <stdexcept>

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include "common/error.h"
#include "common/format.h"

namespace demoplan {
namespace {

constexpr int kJackknifeGroups = 20;

// Centred moments of (x, y) pairs, merged pairwise (Chan, Golub & LeVeque
// 1979) so that sums over many rows keep their precision.
struct Moments {
  double n = 0, mx = 0, my = 0, sxx = 0, syy = 0, sxy = 0;

  void Merge(const Moments& o) {
    if (o.n == 0) return;
    if (n == 0) {
      *this = o;
      return;
    }
    const double total = n + o.n;
    const double dx = o.mx - mx;
    const double dy = o.my - my;
    const double w = n * o.n / total;
    sxx += o.sxx + dx * dx * w;
    syy += o.syy + dy * dy * w;
    sxy += o.sxy + dx * dy * w;
    mx += dx * o.n / total;
    my += dy * o.n / total;
    n = total;
  }
  // 1 - rho^2; 1 when either variable is constant (nothing is explained).
  double Residual() const {
    if (n < 2 || sxx <= 0 || syy <= 0) return 1.0;
    const double rho = sxy / std::sqrt(sxx * syy);
    // |rho| can pass 1 by rounding when the two agree exactly.
    return std::max(0.0, 1.0 - rho * rho);
  }
};

// Raw sums of one row, turned into centred moments once the row is done.
struct RowSums {
  double n = 0, sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
  Moments ToMoments() const {
    Moments m;
    if (n == 0) return m;
    m.n = n;
    m.mx = sx / n;
    m.my = sy / n;
    m.sxx = std::max(0.0, sxx - sx * m.mx);
    m.syy = std::max(0.0, syy - sy * m.my);
    m.sxy = sxy - sx * m.my;
    return m;
  }
};

// A uniform integer in [0, bound) from 64 random bits (multiply-shift), so
// that the draw is the same with every standard library.
std::uint64_t Below(std::mt19937_64& rng, std::uint64_t bound) {
  return static_cast<std::uint64_t>((static_cast<unsigned __int128>(rng()) * bound) >> 64);
}

// One source row of one point set: which positions of the set it pairs with.
struct SourceTask {
  int set = 0;
  int position = 0;  // in the set
  int block = 0;     // jackknife group (sampled mode)
};

// A sampled set's partner: its position in the set and, for fixed pairs,
// its column of FixedPairs::distances.
struct Partner {
  int position = 0;
  int column = -1;
};

}  // namespace

bool ResidualOptions::Check(std::string* error) const {
  return ResidualParams().Check(*this, error);
}

const ParamTable<ResidualOptions>& ResidualParams() {
  static const ParamTable<ResidualOptions> table =
      ParamTable<ResidualOptions>("residual")
          .Int("pair_limit", &ResidualOptions::pair_limit, 1, 2'000'000'000,
               "every pair is used while a point set has at most this many pairs; above, "
               "pairs are sampled by source")
          .Int("sources", &ResidualOptions::sources, 2 * kJackknifeGroups, 1'000'000,
               "sampled mode: source points drawn for the largest point set (a smaller set: a "
               "proportional share, at least 40), unless the embed stage kept the distances of "
               "at least 40 of the set's points (embed.residual_sources, landmark partners)")
          .Int("partners", &ResidualOptions::partners, 0, 2'000'000'000,
               "sampled mode: partners drawn for each source from its point set; 0: every other "
               "point")
          .Int("seed", &ResidualOptions::seed, 0, 2'147'483'647,
               "seed of the sampled sources and partners")
          .Double("elbow_drop", &ResidualOptions::elbow_drop, 1e-6, 0.999999,
                  "elbow: the smallest d with R(d) - R(d+1) below this");
  return table;
}

void ReferenceDistances::Rows(const std::vector<int>& sources, const RowUse& use,
                              Reporter& reporter) const {
  tbb::enumerable_thread_specific<std::vector<double>> rows([this] { return std::vector<double>(size()); });
  const int count = static_cast<int>(sources.size());
  const int chunk = std::max(64, count / 50);
  for (int begin = 0; begin < count; begin += chunk) {
    if (reporter.Cancelled()) throw Cancelled();
    const int end = std::min(count, begin + chunk);
    tbb::parallel_for(tbb::blocked_range<int>(begin, end, 1), [&](const tbb::blocked_range<int>& r) {
      std::vector<double>& row = rows.local();
      for (int k = r.begin(); k < r.end(); ++k) {
        Row(sources[k], row.data());
        use(k, row.data());
      }
    });
    reporter.Progress(static_cast<double>(end) / count, "residual variance");
  }
}

// Searches run over the breadth-first renumbered graph (see
// LocalityOrdered); rows are put back in the original order.
struct GraphGeodesics::Workspaces {
  explicit Workspaces(const NeighbourGraph& graph)
      : local(LocalityOrdered(graph, &order)),
        rank(order.size()),
        paths([this] { return ShortestPaths(local); }),
        rows([this] { return std::vector<double>(order.size()); }) {
    for (std::size_t i = 0; i < order.size(); ++i) rank[order[i]] = static_cast<int>(i);
  }
  std::vector<int> order;
  NeighbourGraph local;
  std::vector<int> rank;
  tbb::enumerable_thread_specific<ShortestPaths> paths;
  tbb::enumerable_thread_specific<std::vector<double>> rows;
};

GraphGeodesics::GraphGeodesics(const NeighbourGraph& graph, std::string method)
    : graph_(graph), method_(std::move(method)), workspaces_(std::make_unique<Workspaces>(graph)) {}

GraphGeodesics::~GraphGeodesics() = default;

void GraphGeodesics::Row(int source, double* dist) const {
  std::vector<double>& row = workspaces_->rows.local();
  workspaces_->paths.local().From(workspaces_->rank[source], row.data());
  const std::vector<int>& order = workspaces_->order;
  for (std::size_t j = 0; j < order.size(); ++j) dist[order[j]] = row[j];
}

void GraphGeodesics::Rows(const std::vector<int>& sources, const RowUse& use,
                          Reporter& reporter) const {
  const Workspaces& w = *workspaces_;
  std::vector<int> local(sources.size());
  for (std::size_t k = 0; k < sources.size(); ++k) local[k] = w.rank[sources[k]];
  const int n = size();
  tbb::enumerable_thread_specific<std::vector<double>> buffers([n] { return std::vector<double>(n); });
  // Each batch is handed on as soon as it is final; the rows stay for the
  // later batches' searches to reuse.
  GeodesicRowsFrom(w.local, local, method_ + ": geodesic rows for the residual", reporter,
                          [&](const GeodesicMatrix& rows, int begin, int end) {
                            tbb::parallel_for(begin, end, [&](int k) {
                              std::vector<double>& dist = buffers.local();
                              for (int t = 0; t < n; ++t) {
                                dist[w.order[t]] = rows.single_precision() ? rows.RowF(k)[t] : rows.RowD(k)[t];
                              }
                              use(k, dist.data());
                            });
                          });
}

void MatrixDistances::Row(int source, double* dist) const { matrix_.VertexRow(source, dist); }

void EuclideanDistances::Row(int source, double* dist) const {
  const Eigen::Index n = points_.rows();
  for (Eigen::Index j = 0; j < n; ++j) dist[j] = (points_.row(j) - points_.row(source)).norm();
}

int ElbowDimension(const std::vector<double>& r, double drop) {
  const int dmax = static_cast<int>(r.size());
  for (int d = 1; d < dmax; ++d) {
    if (r[d - 1] - r[d] < drop) return d;
  }
  return dmax;
}

namespace {

using RowMajorMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// Each point's place in one seeded random order of every point: a sampled
// set's sources are its first members in it, so that sets share sources
// (and rows).
std::vector<int> RandomRank(int n, int seed) {
  std::mt19937_64 rng(static_cast<std::uint64_t>(seed) * 0x9E3779B97F4A7C15ull);
  std::vector<int> order(n);
  for (int p = 0; p < n; ++p) order[p] = p;
  for (int k = 0; k + 1 < n; ++k) {
    std::swap(order[k], order[k + static_cast<int>(Below(rng, static_cast<std::uint64_t>(n - k)))]);
  }
  std::vector<int> rank(n);
  for (int k = 0; k < n; ++k) rank[order[k]] = k;
  return rank;
}

// Per point, its row of FixedPairs::distances as a source and its column
// as a partner; -1 where it is neither (everywhere without fixed pairs).
struct FixedIndex {
  std::vector<int> row, column;
};

FixedIndex IndexFixedPairs(const FixedPairs* fixed, int n) {
  FixedIndex index{std::vector<int>(n, -1), std::vector<int>(n, -1)};
  if (!fixed) return index;
  if (fixed->distances.rows() != static_cast<Eigen::Index>(fixed->sources.size()) ||
      fixed->distances.cols() != static_cast<Eigen::Index>(fixed->partners.size())) {
    throw std::logic_error("ResidualVarianceCurves: fixed pairs are not sources x partners");
  }
  for (std::size_t k = 0; k < fixed->sources.size(); ++k) index.row.at(fixed->sources[k]) = static_cast<int>(k);
  for (std::size_t c = 0; c < fixed->partners.size(); ++c) index.column.at(fixed->partners[c]) = static_cast<int>(c);
  return index;
}

// Which rows each point set needs, and in which mode: its curve (points,
// pairs, sampled), a sampled set's partners, and one task per source,
// filed under the point whose reference row it needs or under its row of
// the fixed pairs.
struct SamplingPlan {
  std::vector<ResidualCurve> curves;
  std::vector<std::vector<Partner>> partners;           // sampled sets
  std::map<int, std::vector<SourceTask>> by_source;     // point -> tasks needing its row
  std::vector<std::pair<int, SourceTask>> fixed_tasks;  // (fixed row, task)
};

// Sources of a sampled set of m points: `sources` for the largest set, a
// proportional share (at least two per jackknife group) for a smaller one.
std::int64_t SourceShare(std::int64_t m, std::size_t largest, const ResidualOptions& options) {
  return std::max<std::int64_t>(
      2 * kJackknifeGroups,
      (static_cast<std::int64_t>(options.sources) * m + static_cast<std::int64_t>(largest) - 1) /
          static_cast<std::int64_t>(largest));
}

// Every pair: each member but the last is a source, paired with the
// members after it.
void PlanEveryPair(int s, const std::vector<int>& set, SamplingPlan* plan) {
  const std::int64_t m = static_cast<std::int64_t>(set.size());
  plan->curves[s].pairs = m * (m - 1) / 2;
  for (int a = 0; a + 1 < m; ++a) plan->by_source[set[a]].push_back({s, a, 0});
}

// A seeded draw of `wanted` of 0..m-1, sorted (all of them when wanted >= m):
// set s's partner positions under residual.seed.
std::vector<int> DrawPartners(int s, std::int64_t m, std::int64_t wanted, const ResidualOptions& options) {
  std::vector<int> pool(m);
  for (int a = 0; a < m; ++a) pool[a] = a;
  if (wanted >= m) return pool;
  std::mt19937_64 draw(static_cast<std::uint64_t>(options.seed) * 0x9E3779B97F4A7C15ull + 1 + s);
  for (std::int64_t k = 0; k < wanted; ++k) {
    std::swap(pool[k], pool[k + static_cast<std::int64_t>(Below(draw, static_cast<std::uint64_t>(m - k)))]);
  }
  pool.resize(wanted);
  std::sort(pool.begin(), pool.end());
  return pool;
}

// residual.partners's bound on a set of m: 0 means every member.
std::int64_t WantedPartners(std::int64_t m, const ResidualOptions& options) {
  return options.partners > 0 ? std::min<std::int64_t>(options.partners, m) : m;
}

// The fixed pairs, when the set holds at least two of their sources per
// jackknife group: those sources, in their row order, against the set's
// members among the fixed partners (at most residual.partners of them, a
// seeded draw). False (and nothing planned) otherwise.
bool PlanFixedPairs(int s, const std::vector<int>& set, const FixedIndex& fixed,
                    const ResidualOptions& options, SamplingPlan* plan,
                    std::vector<std::vector<int>>* sampled_sources) {
  const int m = static_cast<int>(set.size());
  std::vector<int> fixed_sources;  // positions in the set
  for (int a = 0; a < m; ++a) {
    if (fixed.row[set[a]] >= 0) fixed_sources.push_back(a);
  }
  std::sort(fixed_sources.begin(), fixed_sources.end(),
            [&](int a, int b) { return fixed.row[set[a]] < fixed.row[set[b]]; });
  if (static_cast<int>(fixed_sources.size()) < 2 * kJackknifeGroups) return false;
  std::vector<Partner> candidates;
  for (int b = 0; b < m; ++b) {
    if (fixed.column[set[b]] >= 0) candidates.push_back({b, fixed.column[set[b]]});
  }
  const auto available = static_cast<std::int64_t>(candidates.size());
  std::vector<Partner>& partners = plan->partners[s];
  for (int c : DrawPartners(s, available, WantedPartners(available, options), options)) {
    partners.push_back(candidates[c]);
  }
  std::vector<char> is_partner(m, 0);
  for (const Partner& p : partners) is_partner[p.position] = 1;
  ResidualCurve& curve = plan->curves[s];
  curve.pairs = 0;
  for (int k = 0; k < static_cast<int>(fixed_sources.size()); ++k) {
    const int a = fixed_sources[k];
    plan->fixed_tasks.push_back({fixed.row[set[a]], {s, a, k % kJackknifeGroups}});
    curve.pairs += static_cast<std::int64_t>(partners.size()) - is_partner[a];
    if (sampled_sources) (*sampled_sources)[s].push_back(set[a]);
  }
  return true;
}

// Sampled sources and partners: the set's first `share` members in the
// random order, each paired with a seeded draw of `partners` members.
void PlanSampledPairs(int s, const std::vector<int>& set, std::int64_t share,
                      const std::vector<int>& rank, const ResidualOptions& options,
                      SamplingPlan* plan, std::vector<std::vector<int>>* sampled_sources) {
  const std::int64_t m = static_cast<std::int64_t>(set.size());
  std::vector<int> by_rank(m);
  for (int a = 0; a < m; ++a) by_rank[a] = a;
  std::sort(by_rank.begin(), by_rank.end(), [&](int a, int b) { return rank[set[a]] < rank[set[b]]; });
  by_rank.resize(share);
  // Partners: a seeded draw from the set.
  std::vector<Partner>& partners = plan->partners[s];
  std::vector<char> is_partner(m, 0);
  for (int b : DrawPartners(s, m, WantedPartners(m, options), options)) {
    partners.push_back({b, -1});
    is_partner[b] = 1;
  }
  ResidualCurve& curve = plan->curves[s];
  curve.pairs = 0;
  for (int k = 0; k < static_cast<int>(share); ++k) {
    const int a = by_rank[k];
    plan->by_source[set[a]].push_back({s, a, k % kJackknifeGroups});
    curve.pairs += static_cast<std::int64_t>(partners.size()) - is_partner[a];
    if (sampled_sources) (*sampled_sources)[s].push_back(set[a]);
  }
}

// Every pair while a set is small enough (pairs and rows, see
// ResidualVarianceCurves), else the fixed pairs when they cover it, else
// sampled sources and partners.
SamplingPlan PlanPointSets(const std::vector<std::vector<int>>& point_sets, int n,
                           const std::vector<int>& rank, const FixedPairs* fixed,
                           const FixedIndex& fixed_index, const ResidualOptions& options,
                           std::vector<std::vector<int>>* sampled_sources) {
  const int sets = static_cast<int>(point_sets.size());
  SamplingPlan plan;
  plan.curves.resize(sets);
  plan.partners.resize(sets);
  std::size_t largest = 0;
  for (const auto& set : point_sets) largest = std::max(largest, set.size());
  if (sampled_sources) sampled_sources->assign(sets, {});
  for (int s = 0; s < sets; ++s) {
    const auto& set = point_sets[s];
    const std::int64_t m = static_cast<std::int64_t>(set.size());
    if (m < 3) throw std::logic_error("ResidualVarianceCurves: a point set needs 3 points");
    for (int p : set) {
      if (p < 0 || p >= n) throw std::logic_error("ResidualVarianceCurves: point out of range");
    }
    plan.curves[s].points = m;
    const std::int64_t all_pairs = m * (m - 1) / 2;
    const std::int64_t share = SourceShare(m, largest, options);
    const bool affordable = m * static_cast<std::int64_t>(n) <= 2 * static_cast<std::int64_t>(options.pair_limit);
    if ((all_pairs <= options.pair_limit && affordable) || m <= share) {
      PlanEveryPair(s, set, &plan);
      continue;
    }
    plan.curves[s].sampled = true;
    if (fixed && PlanFixedPairs(s, set, fixed_index, options, &plan, sampled_sources)) continue;
    PlanSampledPairs(s, set, share, rank, options, &plan, sampled_sources);
  }
  return plan;
}

// Tasks: those needing a row of the reference, in the random order (their
// searches then reuse one another best), then those on fixed pairs. Each
// task's moments are kept apart and merged in task order afterwards, so
// that the result does not depend on the threads.
struct TaskOrder {
  std::vector<int> sources;             // points whose reference rows are needed
  std::vector<std::size_t> first_task;  // sources[k]'s tasks: first_task[k] .. first_task[k + 1]
  std::vector<SourceTask> tasks;
  std::size_t row_tasks = 0;            // tasks[row_tasks ..) are on fixed pairs
};

TaskOrder OrderTasks(const SamplingPlan& plan, const std::vector<int>& rank) {
  TaskOrder order;
  for (const auto& [point, list] : plan.by_source) order.sources.push_back(point);
  std::sort(order.sources.begin(), order.sources.end(), [&](int a, int b) { return rank[a] < rank[b]; });
  for (int point : order.sources) {
    order.first_task.push_back(order.tasks.size());
    const auto& list = plan.by_source.at(point);
    order.tasks.insert(order.tasks.end(), list.begin(), list.end());
  }
  order.first_task.push_back(order.tasks.size());
  order.row_tasks = order.tasks.size();
  for (const auto& [row, task] : plan.fixed_tasks) order.tasks.push_back(task);
  return order;
}

// What measuring a task reads: the embedding's coordinates (a row per
// point), the point sets and their plan.
struct TaskInputs {
  const RowMajorMatrix& y;
  const std::vector<std::vector<int>>& point_sets;
  const SamplingPlan& plan;
};

// Pairs are measured a chunk of partners at a time: their reference
// distances and coordinates side by side, then each d's embedded distances
// and sums over the whole chunk in vector lanes.
constexpr int kChunk = 256;  // a multiple of the 8 lanes
constexpr int kLanes = 8;

// The calling thread's scratch for MeasureTask.
struct MeasureScratch {
  explicit MeasureScratch(int dmax)
      : x(kChunk), squared(kChunk), coords(static_cast<std::size_t>(dmax) * kChunk), sums(dmax) {}
  std::vector<double> x, squared;
  std::vector<double> coords;  // coords[d * kChunk + c]: partner c's coordinate d
  std::vector<RowSums> sums;
};

// The loop the measurement spends its time in, compiled for the vector
// units the machine has. Sums are formed lane by lane in a fixed order
// (lane l takes pairs c = l mod 8, then the lanes are added in order), and
// the library is built without contracting a * b + c, so every target gives
// the same bytes.
#if defined(__GNUC__) && defined(__x86_64__) && !defined(__clang__)
#define DEMOPLAN_RESIDUAL_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define DEMOPLAN_RESIDUAL_CLONES
#endif

// Adds w pairs (w a multiple of kLanes) to sums[0 .. dmax): x[c] the
// reference distance of pair c, coords its partner's coordinates, yi the
// source's. A padding pair is the source against itself (x = 0, the same
// coordinates): it adds exactly zero. squared is scratch, w long.
DEMOPLAN_RESIDUAL_CLONES void AddChunk(const double* x, const double* coords, const double* yi, int w,
                                       int dmax, double* squared, RowSums* sums) {
  for (int c = 0; c < w; ++c) squared[c] = 0;
  for (int d = 0; d < dmax; ++d) {
    const double* g = coords + static_cast<std::size_t>(d) * kChunk;
    const double y = yi[d];
    double sy[kLanes] = {}, syy[kLanes] = {}, sxy[kLanes] = {};
    for (int c = 0; c < w; c += kLanes) {
      for (int l = 0; l < kLanes; ++l) {
        const double diff = y - g[c + l];
        const double sq = squared[c + l] + diff * diff;
        squared[c + l] = sq;
        const double e = std::sqrt(sq);
        sy[l] += e;
        syy[l] += sq;
        sxy[l] += x[c + l] * e;
      }
    }
    RowSums& r = sums[d];
    for (int l = 0; l < kLanes; ++l) {
      r.sy += sy[l];
      r.syy += syy[l];
      r.sxy += sxy[l];
    }
  }
}

// The moments of one task at every d = 1..dmax into moments[0 .. dmax):
// its source i against the set's members after it (every pair) or against
// its partners (sampled). distance(j, column) gives the reference distance
// to member j (column: the partner's column of the fixed pairs, or -1).
template <typename Distance>
void MeasureTask(const SourceTask& task, int i, const Distance& distance, const TaskInputs& in,
                 MeasureScratch* scratch, Moments* moments) {
  const int dmax = static_cast<int>(in.y.cols());
  const auto& set = in.point_sets[task.set];
  const double* yi = in.y.row(i).data();
  std::vector<RowSums>& acc = scratch->sums;
  std::fill(acc.begin(), acc.end(), RowSums{});
  // The reference distance's sums are the same at every d: kept once and
  // copied to each d at the end.
  double n_x = 0, sx = 0, sxx = 0;
  int filled = 0;
  auto put = [&](double x, const double* y) {
    scratch->x[filled] = x;
    for (int d = 0; d < dmax; ++d) scratch->coords[static_cast<std::size_t>(d) * kChunk + filled] = y[d];
    ++filled;
  };
  auto flush = [&] {
    while (filled % kLanes != 0) put(0.0, yi);
    AddChunk(scratch->x.data(), scratch->coords.data(), yi, filled, dmax, scratch->squared.data(), acc.data());
    filled = 0;
  };
  auto pair_with = [&](int b, int column) {
    const int j = set[b];
    const double x = distance(j, column);
    if (!std::isfinite(x)) {
      throw InputError("residual", "point " + std::to_string(j) + " cannot be reached from point " +
                                       std::to_string(i) + " (disconnected graph)");
    }
    n_x += 1;
    sx += x;
    sxx += x * x;
    put(x, in.y.row(j).data());
    if (filled == kChunk) flush();
  };
  if (in.plan.curves[task.set].sampled) {
    for (const Partner& p : in.plan.partners[task.set]) {
      if (p.position != task.position) pair_with(p.position, p.column);
    }
  } else {
    for (int b = task.position + 1; b < static_cast<int>(set.size()); ++b) pair_with(b, -1);
  }
  if (filled > 0) flush();
  for (int d = 0; d < dmax; ++d) {
    acc[d].n = n_x;
    acc[d].sx = sx;
    acc[d].sxx = sxx;
    moments[d] = acc[d].ToMoments();
  }
}

// Every task's moments, dmax per task in task order: the row tasks as the
// reference hands on their sources' rows, then the fixed-pair tasks.
std::vector<Moments> MeasureTasks(const ReferenceDistances& reference, const TaskOrder& order,
                                  const TaskInputs& in, const FixedPairs* fixed, Reporter& reporter) {
  const int dmax = static_cast<int>(in.y.cols());
  std::vector<Moments> task_moments(order.tasks.size() * dmax);
  tbb::enumerable_thread_specific<MeasureScratch> scratch([dmax] { return MeasureScratch(dmax); });
  if (!order.sources.empty()) {
    reference.Rows(order.sources, [&](int k, const double* row) {
      for (std::size_t t = order.first_task[k]; t < order.first_task[k + 1]; ++t) {
        MeasureTask(order.tasks[t], order.sources[k], [row](int j, int) { return row[j]; }, in,
                    &scratch.local(), &task_moments[t * dmax]);
      }
    }, reporter);
  }
  tbb::parallel_for(std::size_t{0}, in.plan.fixed_tasks.size(), [&](std::size_t f) {
    const int row = in.plan.fixed_tasks[f].first;
    const std::size_t t = order.row_tasks + f;
    MeasureTask(order.tasks[t], fixed->sources[row],
                [&](int, int column) { return static_cast<double>(fixed->distances(row, column)); }, in,
                &scratch.local(), &task_moments[t * dmax]);
  });
  return task_moments;
}

// The tasks' moments merged per set and jackknife group, in task order:
// blocks[s][g * dmax + d].
std::vector<std::vector<Moments>> MergeByGroup(const std::vector<SourceTask>& tasks,
                                               const std::vector<Moments>& task_moments, int sets,
                                               int dmax) {
  std::vector<std::vector<Moments>> blocks(
      sets, std::vector<Moments>(static_cast<std::size_t>(kJackknifeGroups) * dmax));
  for (std::size_t t = 0; t < tasks.size(); ++t) {
    for (int d = 0; d < dmax; ++d) {
      blocks[tasks[t].set][tasks[t].block * dmax + d].Merge(task_moments[t * dmax + d]);
    }
  }
  return blocks;
}

// Delete-a-group jackknife over the source groups of R at dimension d.
double JackknifeStandardError(const std::vector<Moments>& blocks, int d, int dmax) {
  std::vector<double> leave_out(kJackknifeGroups);
  double mean = 0;
  for (int g = 0; g < kJackknifeGroups; ++g) {
    Moments rest;
    for (int h = 0; h < kJackknifeGroups; ++h) {
      if (h != g) rest.Merge(blocks[h * dmax + d]);
    }
    leave_out[g] = rest.Residual();
    mean += leave_out[g] / kJackknifeGroups;
  }
  double ss = 0;
  for (double v : leave_out) ss += (v - mean) * (v - mean);
  return std::sqrt(ss * (kJackknifeGroups - 1) / kJackknifeGroups);
}

// A set's R(d) from all its groups, the standard error when it was
// sampled, and the elbow.
void FinishCurve(const std::vector<Moments>& blocks, int dmax, double elbow_drop, ResidualCurve* curve) {
  curve->r.assign(dmax, 1.0);
  curve->standard_error.assign(dmax, 0.0);
  for (int d = 0; d < dmax; ++d) {
    Moments total;
    for (int g = 0; g < kJackknifeGroups; ++g) total.Merge(blocks[g * dmax + d]);
    curve->r[d] = total.Residual();
    if (curve->sampled) curve->standard_error[d] = JackknifeStandardError(blocks, d, dmax);
  }
  curve->elbow = ElbowDimension(curve->r, elbow_drop);
}

}  // namespace

std::vector<ResidualCurve> ResidualVarianceCurves(const ReferenceDistances& reference,
                                                  const Eigen::MatrixXd& coords,
                                                  const std::vector<std::vector<int>>& point_sets,
                                                  const ResidualOptions& options,
                                                  Reporter& reporter,
                                                  std::vector<std::vector<int>>* sampled_sources,
                                                  const FixedPairs* fixed) {
  const int n = reference.size();
  const int dmax = static_cast<int>(coords.cols());
  if (coords.rows() != n) {
    throw std::logic_error("ResidualVarianceCurves: coordinates and reference disagree in size");
  }
  const RowMajorMatrix y = coords;
  const std::vector<int> rank = RandomRank(n, options.seed);
  const FixedIndex fixed_index = IndexFixedPairs(fixed, n);
  SamplingPlan plan = PlanPointSets(point_sets, n, rank, fixed, fixed_index, options, sampled_sources);
  const TaskOrder order = OrderTasks(plan, rank);
  const std::vector<Moments> task_moments =
      MeasureTasks(reference, order, {y, point_sets, plan}, fixed, reporter);
  const int sets = static_cast<int>(point_sets.size());
  const std::vector<std::vector<Moments>> blocks = MergeByGroup(order.tasks, task_moments, sets, dmax);
  for (int s = 0; s < sets; ++s) FinishCurve(blocks[s], dmax, options.elbow_drop, &plan.curves[s]);
  return plan.curves;
}

ResidualCurve ResidualVariance(const ReferenceDistances& reference, const Eigen::MatrixXd& coords,
                               const ResidualOptions& options, Reporter& reporter) {
  std::vector<int> all(reference.size());
  for (int i = 0; i < reference.size(); ++i) all[i] = i;
  return ResidualVarianceCurves(reference, coords, {all}, options, reporter).front();
}

ResidualCurve GraphResidualVariance(const NeighbourGraph& graph, const MethodEmbedding& embedding,
                                    const ResidualOptions& options, Reporter& reporter) {
  if (embedding.coords.rows() != graph.vertices()) {
    throw InputError("embedding", "has " + std::to_string(embedding.coords.rows()) +
                                      " points but its graph has " +
                                      std::to_string(graph.vertices()) + " vertices");
  }
  RequireConnected(graph, "residual");
  return ResidualVariance(GraphGeodesics(graph), embedding.coords, options, reporter);
}

ResidualCurve SvdResidualVariance(const Eigen::MatrixXd& points, const MethodEmbedding& embedding,
                                  const ResidualOptions& options, Reporter& reporter) {
  if (embedding.coords.rows() != points.rows()) {
    throw InputError("embedding", "svd has " + std::to_string(embedding.coords.rows()) +
                                      " points, the trajectories " +
                                      std::to_string(points.rows()));
  }
  return ResidualVariance(EuclideanDistances(points), embedding.coords, options, reporter);
}

namespace {

// The sessions' skill labels, sorted; a session without one counts only
// overall.
std::set<std::string> SkillLabels(const Trajectories& trajectories) {
  std::set<std::string> labels;
  for (const auto& s : trajectories.sessions) {
    if (!s.skill.empty()) labels.insert(s.skill);
  }
  return labels;
}

// What every method's curves are measured from.
struct ResidualInputs {
  const Trajectories& trajectories;
  const Graphs& graphs;
  const Eigen::MatrixXd stacked;        // the trajectories' rows
  const std::vector<int> session_of;    // per row of stacked
  const std::set<std::string> labels;   // SkillLabels
  const int dmax;
  const ResidualOptions& options;
};

// An embedding of dmax coordinates and at least 3 points, each a row of
// the trajectories.
void CheckEmbedding(const std::string& method, const MethodEmbedding& e, const ResidualInputs& in) {
  if (e.coords.cols() != in.dmax) {
    throw InputError("embedding", "'" + method + "' has " + std::to_string(e.coords.cols()) +
                                      " dimensions, dmax is " + std::to_string(in.dmax));
  }
  if (e.coords.rows() < 3) throw InputError("embedding", "'" + method + "' has fewer than 3 points");
  for (std::int64_t row : e.point_index) {
    if (row < 0 || row >= in.stacked.rows()) {
      throw InputError("embedding", "'" + method + "' refers to trajectory row " +
                                        std::to_string(row) + ", but the trajectories have " +
                                        std::to_string(in.stacked.rows()));
    }
  }
}

// An embedding's point sets: every point, then each skill label's with at
// least 3 points (a label with fewer goes to small_groups).
struct LabelledSets {
  std::vector<std::vector<int>> point_sets;
  std::vector<std::string> labels;  // of point_sets[1 ..]
};

LabelledSets PointSetsByLabel(const MethodEmbedding& e, const ResidualInputs& in,
                              std::vector<std::string>* small_groups) {
  const Eigen::Index n = e.coords.rows();
  LabelledSets sets;
  sets.point_sets.resize(1);
  for (int i = 0; i < n; ++i) sets.point_sets[0].push_back(i);
  for (const auto& label : in.labels) {
    std::vector<int> members;
    for (int i = 0; i < n; ++i) {
      if (in.trajectories.sessions[in.session_of[e.point_index[i]]].skill == label) members.push_back(i);
    }
    if (members.size() < 3) {
      small_groups->push_back(label);
      continue;
    }
    sets.labels.push_back(label);
    sets.point_sets.push_back(std::move(members));
  }
  return sets;
}

// The trajectory rows of the sources whose distances the embed stage kept, sorted.
std::vector<std::int64_t> KeptSourceRows(const MethodEmbedding& e) {
  std::vector<std::int64_t> rows;
  for (std::int64_t k : e.kept_sources) rows.push_back(e.point_index.at(k));
  std::sort(rows.begin(), rows.end());
  return rows;
}

// Where the embed stage's kept distances came from, for `samples`.
std::string KeptPairsOrigin(const MethodEmbedding& e) {
  if (!e.landmarks.empty()) {
    return "the embed stage's random landmarks and their distances to its " +
           std::to_string(e.kept_partners.size()) + " random points";
  }
  return "the embed stage's geodesic rows of " + std::to_string(e.kept_sources.size()) +
         " random points, kept from its exact geodesic matrix";
}

// One method's curves, each sampled set's sources, and whether the
// distances kept by the embed stage served as fixed pairs.
struct MethodCurves {
  std::vector<ResidualCurve> curves;
  std::vector<std::vector<int>> sources;
  bool fixed_used = false;
};

// SVD: the original points, in the embedding's order, by their Euclidean
// distances.
MethodCurves SvdCurves(const MethodEmbedding& e, const LabelledSets& sets, const ResidualInputs& in,
                       Reporter& reporter) {
  const Eigen::Index n = e.coords.rows();
  Eigen::MatrixXd original(n, in.stacked.cols());
  for (int i = 0; i < n; ++i) original.row(i) = in.stacked.row(e.point_index[i]);
  MethodCurves measured;
  measured.curves = ResidualVarianceCurves(EuclideanDistances(original), e.coords, sets.point_sets,
                                           in.options, reporter, &measured.sources);
  return measured;
}

// An Isomap variant: the geodesics of the method's own graph, which must
// be connected and hold the embedding's points.
MethodCurves GraphCurves(const std::string& method, const MethodEmbedding& e, const LabelledSets& sets,
                         const ResidualInputs& in, Reporter& reporter) {
  auto g = in.graphs.methods.find(method);
  if (g == in.graphs.methods.end()) {
    throw InputError("graph", "has no '" + method + "' graph for the '" + method + "' embedding");
  }
  if (g->second.point_index != e.point_index) {
    throw InputError("embedding", "'" + method + "' was not computed from this '" + method +
                                      "' graph (its points differ)");
  }
  RequireConnected(g->second, method);
  // The embed stage kept the geodesic distances from a random sample of
  // sources to a sample of partners: those pairs need no search of the graph.
  FixedPairs kept;
  const bool have_kept = !e.kept_sources.empty();
  if (have_kept) {
    kept.sources.assign(e.kept_sources.begin(), e.kept_sources.end());
    kept.partners.assign(e.kept_partners.begin(), e.kept_partners.end());
    kept.distances = e.kept_distances;
  }
  MethodCurves measured;
  measured.curves = ResidualVarianceCurves(GraphGeodesics(g->second, method), e.coords, sets.point_sets,
                                           in.options, reporter, &measured.sources,
                                           have_kept ? &kept : nullptr);
  measured.fixed_used = have_kept;
  return measured;
}

// Which pairs were sampled: each sampled set's sources (trajectory rows)
// and partners per source, under samples[method][set].
void DescribeSamples(const std::string& method, const MethodEmbedding& e, const LabelledSets& sets,
                     const MethodCurves& measured, const std::vector<std::int64_t>& kept_rows,
                     nlohmann::json* samples) {
  for (std::size_t k = 0; k < measured.curves.size(); ++k) {
    if (!measured.curves[k].sampled) continue;
    std::vector<std::int64_t> rows;
    for (int p : measured.sources[k]) rows.push_back(e.point_index[p]);
    const std::string set = k == 0 ? "overall" : sets.labels[k - 1];
    nlohmann::json& sample = (*samples)[method][set];
    sample = {{"source_rows", rows}, {"sources", rows.size()}, {"pairs", measured.curves[k].pairs}};
    if (measured.fixed_used && !rows.empty() &&
        std::binary_search(kept_rows.begin(), kept_rows.end(), rows.front())) {
      sample["from"] = KeptPairsOrigin(e);
    } else {
      sample["from"] = "graph searches from the sources";
    }
  }
}

// One method: its curve over every point and per label, its samples noted
// in `samples`, its too small labels in small_groups.
MethodResidual MeasureMethod(const std::string& method, const MethodEmbedding& e, const ResidualInputs& in,
                             Reporter& reporter, nlohmann::json* samples,
                             std::vector<std::string>* small_groups) {
  CheckEmbedding(method, e, in);
  const LabelledSets sets = PointSetsByLabel(e, in, small_groups);
  const std::vector<std::int64_t> kept_rows = KeptSourceRows(e);
  const MethodCurves measured =
      method == "svd" ? SvdCurves(e, sets, in, reporter) : GraphCurves(method, e, sets, in, reporter);
  DescribeSamples(method, e, sets, measured, kept_rows, samples);
  MethodResidual res;
  res.overall = measured.curves[0];
  for (std::size_t k = 0; k < sets.labels.size(); ++k) res.by_group[sets.labels[k]] = measured.curves[k + 1];
  return res;
}

// A label with too few points in some method is left out everywhere, so
// that every method has the same groups.
void KeepCommonGroups(const std::set<std::string>& labels, const std::vector<std::string>& small_groups,
                      Residuals* result) {
  for (const auto& label : labels) {
    if (std::find(small_groups.begin(), small_groups.end(), label) == small_groups.end()) {
      result->groups.push_back(label);
    }
  }
  for (auto& [method, res] : result->methods) {
    for (const auto& label : small_groups) res.by_group.erase(label);
  }
}

// How the curves were computed: the rules, the options and the samples.
nlohmann::json DescribeResidual(const ResidualOptions& options, const nlohmann::json& samples,
                                const std::vector<std::string>& small_groups) {
  return {
      {"elbow_rule", "the smallest d with R(d) - R(d+1) < residual.elbow_drop = " +
                         Fixed(options.elbow_drop, 3) + "; dmax when none"},
      {"pairs", "distinct pairs {i, j}, i != j, of the point set"},
      {"svd", "d-dimensional coordinates reprojected into the original space against the "
              "original Euclidean distances"},
      {"isomap_variants", "geodesic distances of the method's graph against Euclidean distances "
                          "of the d-dimensional embedding"},
      {"groups", "points of the sessions with that skill label, within the common embedding"},
      {"sampling", "above residual.pair_limit pairs (or when a set's rows would exceed twice "
                   "that): when the embed stage kept geodesic distances (its random landmarks "
                   "to embed.landmark_partners random points, or embed.residual_sources random "
                   "points to every point) and at least 40 of their sources are in the set, "
                   "those sources are the set's and its kept partners in the set (at most "
                   "residual.partners of them, drawn at random) their partners; otherwise the "
                   "set's first members in one random order of all points "
                   "(residual.seed) are its sources, residual.sources for all points and a "
                   "proportional share (at least 40) for a group, each paired with "
                   "residual.partners members of its set drawn at random (0: every other "
                   "member); standard error by the delete-a-group jackknife over 20 groups of "
                   "sources; `samples` lists each sampled set's sources"},
      {"pair_limit", options.pair_limit},
      {"sources", options.sources},
      {"partners", options.partners},
      {"seed", options.seed},
      {"samples", samples},
      {"groups_left_out", small_groups}};
}

// R at d = 2 (or dmax) and the elbow of each method, and the group count.
std::string ResidualSummary(const Residuals& result) {
  std::ostringstream summary;
  summary << "residual variance at d = " << std::min(2, result.dmax) << ":";
  bool first = true;
  for (const auto& [method, res] : result.methods) {
    summary << (first ? " " : ", ") << method << " "
            << Fixed(res.overall.r[std::min(2, result.dmax) - 1], 3);
    first = false;
  }
  summary << "; elbow";
  first = true;
  for (const auto& [method, res] : result.methods) {
    summary << (first ? " " : ", ") << method << " " << res.overall.elbow;
    first = false;
  }
  summary << "; " << result.groups.size() << (result.groups.size() == 1 ? " group" : " groups");
  return summary.str();
}

}  // namespace

Residuals RunResidual(const Trajectories& trajectories, const Graphs& graphs,
                      const Embeddings& embeddings, const ResidualOptions& options,
                      Reporter& reporter) {
  const ResidualInputs in{trajectories, graphs, trajectories.Stacked(), trajectories.SessionOfSample(),
                          SkillLabels(trajectories), embeddings.dmax, options};
  Residuals result;
  result.dmax = embeddings.dmax;
  std::vector<std::string> small_groups;
  nlohmann::json samples = nlohmann::json::object();
  int method_index = 0;
  for (const auto& [method, e] : embeddings.methods) {
    ++method_index;
    result.methods[method] = MeasureMethod(method, e, in, reporter, &samples, &small_groups);
    reporter.Progress(static_cast<double>(method_index) / embeddings.methods.size(),
                      "residual variance: " + method);
  }
  KeepCommonGroups(in.labels, small_groups, &result);
  result.info = DescribeResidual(options, samples, small_groups);
  result.summary = ResidualSummary(result);
  return result;
}

}  // namespace demoplan
