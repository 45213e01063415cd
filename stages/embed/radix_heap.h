#ifndef DEMOPLAN_STAGES_EMBED_RADIX_HEAP_H_
#define DEMOPLAN_STAGES_EMBED_RADIX_HEAP_H_

// A monotone priority queue of (non-negative floating-point key, vertex): a
// radix heap (Ahuja, Mehlhorn, Orlin & Tarjan 1990) over the keys' IEEE bit
// patterns, which order non-negative numbers as the numbers do. Keys pushed
// must not be below the last key popped, which Dijkstra with non-negative
// lengths guarantees; each entry then moves between buckets at most once
// per bit of its key, and no decrease-key is needed (a stale entry is
// skipped by the caller). A bit mask of the non-empty buckets finds the
// next one in one instruction. Key is double (the exact searches) or float
// (the packed landmark searches).

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <type_traits>
#include <vector>

namespace demoplan {

template <class Key>
class BasicRadixHeap {
  static_assert(std::is_same_v<Key, double> || std::is_same_v<Key, float>);

 public:
  using Bits = std::conditional_t<sizeof(Key) == 8, std::uint64_t, std::uint32_t>;
  struct Entry {
    Bits key;
    std::int32_t vertex;
  };

  bool empty() const { return size_ == 0; }

  void clear() {
    for (std::uint64_t mask = occupied_; mask != 0; mask &= mask - 1) buckets_[__builtin_ctzll(mask)].clear();
    occupied_ = 0;
    last_ = 0;
    size_ = 0;
  }

  // key + 0 turns -0 into +0, whose sign bit the buckets rely on.
  void push(Key key, std::int32_t vertex) { Insert({BitsOf(key + Key(0)), vertex}); }

  // Removes and returns an entry of the smallest key.
  Entry pop() {
    if (buckets_[0].empty()) {
      const int b = __builtin_ctzll(occupied_ & ~std::uint64_t{1});
      std::vector<Entry>& from = buckets_[b];
      Bits least = from[0].key;
      for (const Entry& e : from) least = std::min(least, e.key);
      last_ = least;
      // Every entry of bucket b shares more leading bits with the new last
      // key than with the old one: each moves to a lower bucket.
      occupied_ &= ~(std::uint64_t{1} << b);
      size_ -= from.size();
      for (const Entry& e : from) Insert(e);
      from.clear();
    }
    std::vector<Entry>& least = buckets_[0];
    const Entry top = least.back();
    least.pop_back();
    if (least.empty()) occupied_ &= ~std::uint64_t{1};
    --size_;
    return top;
  }

  static Bits BitsOf(Key key) {
    Bits bits;
    std::memcpy(&bits, &key, sizeof bits);
    return bits;
  }
  static Key KeyValue(Bits bits) {
    Key key;
    std::memcpy(&key, &bits, sizeof key);
    return key;
  }

 private:
  static constexpr int kBits = 8 * sizeof(Bits);
  // One more than the highest bit in which the keys differ. Non-negative
  // keys agree in the sign bit, so the bucket is below kBits.
  static int Bucket(Bits key, Bits last) {
    return key == last ? 0 : 64 - __builtin_clzll(static_cast<std::uint64_t>(key ^ last));
  }
  void Insert(const Entry& e) {
    const int b = Bucket(e.key, last_);
    buckets_[b].push_back(e);
    occupied_ |= std::uint64_t{1} << b;
    ++size_;
  }

  std::vector<Entry> buckets_[kBits];
  std::uint64_t occupied_ = 0;  // bit b: bucket b is not empty
  Bits last_ = 0;
  std::size_t size_ = 0;
};

}  // namespace demoplan

#endif  // DEMOPLAN_STAGES_EMBED_RADIX_HEAP_H_
