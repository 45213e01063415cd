#ifndef DEMOPLAN_STAGES_EMBED_PACKED_PATHS_H_
#define DEMOPLAN_STAGES_EMBED_PACKED_PATHS_H_

// Single-source shortest paths in single precision over a packed copy of
// the neighbour graph, for the landmark rows (stored as float32 anyway).
// At a million vertices a search is bound by memory and by its priority
// queue: 32-bit heads, lengths, keys and distances halve the lines it
// touches, and a bucket queue replaces the heap's ordering work by one
// division per push.

#include <cstdint>
#include <vector>

#include "schemas/graph.h"
#include "stages/embed/radix_heap.h"

namespace demoplan {

// The graph with each vertex's arcs as adjacent (head, length) records of
// 32-bit values: relaxing an arc reads 8 bytes, and a vertex's arcs
// usually share one cache line. Lengths are the float32 nearest the
// graph's float64 weights (relative rounding at most 2^-24).
class PackedGraph {
 public:
  struct Arc {
    std::int32_t head;
    float length;
  };

  // Throws std::logic_error for a head out of range, a negative or
  // non-finite weight, a weight beyond float32's range, or 2^32 or more arcs.
  explicit PackedGraph(const NeighbourGraph& graph);
  // The graph renumbered: vertex i here is order[i] there (order a
  // permutation of the graph's vertices, such as LocalityOrder's).
  PackedGraph(const NeighbourGraph& graph, const std::vector<int>& order);

  int vertices() const { return static_cast<int>(first_.size()) - 1; }
  const Arc* ArcsBegin(int v) const { return arcs_.data() + first_[v]; }
  const Arc* ArcsEnd(int v) const { return arcs_.data() + first_[v + 1]; }
  // The longest arc (0 without arcs).
  float longest() const { return longest_; }
  // The bucket width for FloatBucketQueue: the tenth percentile of the
  // positive arc lengths, so that few arcs stay within a bucket, widened
  // where the ring would not span the longest arc; 0 where that would put
  // most arcs within a bucket (searches then use FloatRadixHeap).
  double bucket_width() const { return bucket_width_; }

 private:
  std::vector<std::uint32_t> first_;  // arcs of v: [first_[v], first_[v + 1])
  std::vector<Arc> arcs_;
  float longest_ = 0;
  double bucket_width_ = 0;
};

// The fallback of the packed searches (radix_heap.h), over float keys.
using FloatRadixHeap = BasicRadixHeap<float>;

// A monotone bucket queue (Dial 1969) of (non-negative float key, vertex):
// bucket i holds the keys in [i w, (i + 1) w) for a width w, kept in a
// ring of 2^p buckets that spans the longest arc, so that every key a
// search can hold lies within one turn of the ring. pop() returns an entry
// of the lowest non-empty bucket, the one pushed last: not necessarily the
// smallest key. A search on it is therefore label-correcting within a
// bucket (a vertex taken too early is taken again once lowered); with w
// below most arc lengths that is rare, and every push and pop is O(1).
// Keys pushed must not be below the lowest non-empty bucket's start, as in
// Dijkstra (a key rounded just below it is put in it).
class FloatBucketQueue {
 public:
  struct Entry {
    float key;
    std::int32_t vertex;
  };

  // The largest ring; PackedGraph chooses widths that need no more.
  static constexpr int kMaxBuckets = 1 << 16;

  // Throws std::logic_error unless width > 0 and the ring for
  // longest / width stays within kMaxBuckets.
  FloatBucketQueue(double width, double longest);

  bool empty() const { return size_ == 0; }
  void clear();
  // Inline, as a search's every relaxation calls them.
  void push(float key, std::int32_t vertex) {
    std::uint64_t bucket = static_cast<std::uint64_t>(static_cast<double>(key) * inverse_width_);
    bucket = bucket < current_ ? current_ : bucket;
    const std::uint64_t slot = bucket & mask_;
    ring_[slot].push_back({key, vertex});
    occupied_[slot >> 6] |= std::uint64_t{1} << (slot & 63);
    ++size_;
  }
  // Removes and returns the entry last pushed into the lowest non-empty
  // bucket.
  Entry pop() {
    std::uint64_t slot = current_ & mask_;
    if (ring_[slot].empty()) {
      Advance();
      slot = current_ & mask_;
    }
    std::vector<Entry>& bucket = ring_[slot];
    const Entry top = bucket.back();
    bucket.pop_back();
    if (bucket.empty()) occupied_[slot >> 6] &= ~(std::uint64_t{1} << (slot & 63));
    --size_;
    return top;
  }

 private:
  // Moves current_ to the lowest non-empty bucket (one exists).
  void Advance();

  double inverse_width_;
  std::uint64_t mask_;                  // ring size - 1
  std::vector<std::vector<Entry>> ring_;
  std::vector<std::uint64_t> occupied_;  // bit b of word b / 64: ring_[b] is not empty
  std::uint64_t current_ = 0;           // absolute index of the lowest bucket that may hold entries
  std::size_t size_ = 0;
};

// Shortest paths from one vertex at a time over a packed graph, in float32
// throughout: path lengths are sums of float32 lengths rounded at each
// step, so a path of h arcs carries a relative error of at most about
// h 2^-24 against the float64 sum (in practice near sqrt(h) 2^-25).
// Label-correcting over FloatBucketQueue where the graph has a bucket
// width, Dijkstra over FloatRadixHeap otherwise; both end with every arc
// (u, v) satisfying dist[v] <= dist[u] + length, each dist the length of a
// path. One object per thread: it owns the queue it works in.
class PackedShortestPaths {
 public:
  explicit PackedShortestPaths(const PackedGraph& graph);
  // Path lengths from `source` to every vertex into dist[0 .. V); +inf for a
  // vertex that cannot be reached. Throws std::logic_error for a source out
  // of range.
  void From(int source, float* dist);

 private:
  template <class Queue>
  void Search(Queue& queue, int source, float* dist);

  const PackedGraph& graph_;
  std::vector<FloatBucketQueue> buckets_;  // one, when the graph has a bucket width
  FloatRadixHeap heap_;
};

}  // namespace demoplan

#endif  // DEMOPLAN_STAGES_EMBED_PACKED_PATHS_H_
