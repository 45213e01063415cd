#include "stages/embed/packed_paths.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace demoplan {
namespace {

constexpr float kInfinity = std::numeric_limits<float>::infinity();

// Bucket widths come from this quantile of the positive arc lengths: a
// wider bucket lets more arcs end in the bucket they start from, each a
// possible second expansion of its head; a narrower one leaves more
// buckets empty. On million-point k-NN and ST-Isomap graphs the tenth
// percentile expands 1.03-1.11 times per vertex.
constexpr double kBucketQuantile = 0.1;

// Every `stride`-th positive length: enough for a quantile, at a bounded cost.
std::vector<float> PositiveLengthSample(const std::vector<PackedGraph::Arc>& arcs) {
  constexpr std::size_t kSample = 1 << 20;
  const std::size_t stride = std::max<std::size_t>(1, arcs.size() / kSample);
  std::vector<float> sample;
  sample.reserve(arcs.size() / stride + 1);
  for (std::size_t e = 0; e < arcs.size(); e += stride) {
    if (arcs[e].length > 0) sample.push_back(arcs[e].length);
  }
  return sample;
}

float Quantile(std::vector<float>& values, double q) {
  auto at = values.begin() + static_cast<std::ptrdiff_t>(q * static_cast<double>(values.size() - 1));
  std::nth_element(values.begin(), at, values.end());
  return *at;
}

// The bucket queue's width for these arcs, or 0 for the radix heap.
double BucketWidth(const std::vector<PackedGraph::Arc>& arcs, float longest) {
  std::vector<float> sample = PositiveLengthSample(arcs);
  if (sample.empty()) return 1.0;  // every distance is 0 or infinite: one bucket
  double width = Quantile(sample, kBucketQuantile);
  // The ring must span the longest arc. Widening the buckets for it is
  // harmless while most arcs still leave their bucket; past the median the
  // search would degrade towards Bellman-Ford's repeated passes.
  const double ring = FloatBucketQueue::kMaxBuckets - 3;
  if (longest / width > ring) {
    width = longest / ring;
    if (width > Quantile(sample, 0.5)) return 0.0;
  }
  return width;
}

std::vector<int> IdentityOrder(int n) {
  std::vector<int> order(n);
  for (int i = 0; i < n; ++i) order[i] = i;
  return order;
}

}  // namespace

PackedGraph::PackedGraph(const NeighbourGraph& graph) : PackedGraph(graph, IdentityOrder(graph.vertices())) {}

PackedGraph::PackedGraph(const NeighbourGraph& graph, const std::vector<int>& order) {
  const int n = graph.vertices();
  if (static_cast<int>(order.size()) != n) throw std::logic_error("PackedGraph: order is not a permutation");
  if (graph.edges() >= std::int64_t{std::numeric_limits<std::uint32_t>::max()}) {
    throw std::logic_error("PackedGraph: 2^32 or more arcs");
  }
  std::vector<int> rank(n, -1);
  for (int i = 0; i < n; ++i) {
    if (order[i] < 0 || order[i] >= n || rank[order[i]] >= 0) {
      throw std::logic_error("PackedGraph: order is not a permutation");
    }
    rank[order[i]] = i;
  }
  first_.resize(static_cast<std::size_t>(n) + 1);
  arcs_.resize(static_cast<std::size_t>(graph.edges()));
  std::size_t at = 0;
  first_[0] = 0;
  for (int i = 0; i < n; ++i) {
    const int v = order[i];
    for (std::int64_t e = graph.indptr[v]; e < graph.indptr[v + 1]; ++e) {
      const std::int32_t head = graph.indices[e];
      const double w = graph.weights[e];
      if (head < 0 || head >= n) throw std::logic_error("PackedGraph: vertex index out of range");
      const float length = static_cast<float>(w);
      if (!(w >= 0) || !std::isfinite(length)) {
        throw std::logic_error(
            "PackedGraph: edge weights must be finite, non-negative and within float32's range");
      }
      arcs_[at++] = {rank[head], length};
      longest_ = std::max(longest_, length);
    }
    first_[i + 1] = static_cast<std::uint32_t>(at);
  }
  bucket_width_ = BucketWidth(arcs_, longest_);
}

// ---------------------------------------------------------------------------

// ---------------------------------------------------------------------------

FloatBucketQueue::FloatBucketQueue(double width, double longest) {
  if (!(width > 0) || !(longest >= 0) || longest / width > kMaxBuckets - 3) {
    throw std::logic_error("FloatBucketQueue: the ring would not span the longest arc");
  }
  inverse_width_ = 1.0 / width;
  // Keys held lie in [current_ w, current_ w + longest], that is in at
  // most longest / w + 2 buckets; one more for rounding.
  std::uint64_t size = 64;
  while (static_cast<double>(size) < longest / width + 3) size *= 2;
  mask_ = size - 1;
  ring_.resize(size);
  occupied_.assign(size / 64, 0);
}

void FloatBucketQueue::clear() {
  for (std::size_t w = 0; w < occupied_.size(); ++w) {
    for (std::uint64_t bits = occupied_[w]; bits != 0; bits &= bits - 1) {
      ring_[w * 64 + __builtin_ctzll(bits)].clear();
    }
    occupied_[w] = 0;
  }
  current_ = 0;
  size_ = 0;
}

void FloatBucketQueue::Advance() {
  // Every entry lies within one turn of the ring from current_, so the
  // first occupied slot at or after current_'s (cyclically) is the lowest.
  const std::uint64_t start = current_ & mask_;
  const std::size_t words = occupied_.size();
  std::size_t w = start >> 6;
  std::uint64_t bits = occupied_[w] & (~std::uint64_t{0} << (start & 63));
  while (bits == 0) {
    w = (w + 1) & (words - 1);
    bits = occupied_[w];
  }
  const std::uint64_t slot = w * 64 + __builtin_ctzll(bits);
  current_ += (slot - start) & mask_;
}

// ---------------------------------------------------------------------------

namespace {

float KeyOf(const FloatRadixHeap::Entry& e) { return FloatRadixHeap::KeyValue(e.key); }
float KeyOf(const FloatBucketQueue::Entry& e) { return e.key; }

}  // namespace

PackedShortestPaths::PackedShortestPaths(const PackedGraph& graph) : graph_(graph) {
  if (graph.bucket_width() > 0) buckets_.emplace_back(graph.bucket_width(), graph.longest());
}

void PackedShortestPaths::From(int source, float* dist) {
  const int n = graph_.vertices();
  if (source < 0 || source >= n) throw std::logic_error("PackedShortestPaths: source out of range");
  if (buckets_.empty()) {
    Search(heap_, source, dist);
  } else {
    Search(buckets_.front(), source, dist);
  }
}

template <class Queue>
void PackedShortestPaths::Search(Queue& queue, int source, float* dist) {
  std::fill(dist, dist + graph_.vertices(), kInfinity);
  queue.clear();
  dist[source] = 0.0f;
  queue.push(0.0f, source);
  while (!queue.empty()) {
    const auto top = queue.pop();
    const std::int32_t u = top.vertex;
    const float du = KeyOf(top);
    // Each lowering pushes a strictly smaller key, so only a vertex's last
    // entry carries its distance; earlier ones are skipped.
    if (du != dist[u]) continue;
    for (const PackedGraph::Arc *a = graph_.ArcsBegin(u), *end = graph_.ArcsEnd(u); a != end; ++a) {
      const float candidate = du + a->length;
      if (candidate < dist[a->head]) {
        // Its arcs are read when it is taken from the queue, a while from
        // now: start loading them (a vertex lowered again finds them in
        // cache; testing for that costs more than the prefetch).
        __builtin_prefetch(graph_.ArcsBegin(a->head));
        dist[a->head] = candidate;
        queue.push(candidate, a->head);
      }
    }
  }
}

}  // namespace demoplan
