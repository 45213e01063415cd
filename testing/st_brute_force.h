#ifndef DEMOPLAN_TESTING_ST_BRUTE_FORCE_H_
#define DEMOPLAN_TESTING_ST_BRUTE_FORCE_H_

// What the brute-force readings of the ST-Isomap definition share: each
// row's session and position in it, and the graph they build.
#include <algorithm>
#include <array>
#include <cstdint>
#include <map>
#include <utility>
#include <vector>

namespace demoplan::testing {

// Row r lies at position pos[r] of session session[r] (offsets: session starts, then the end).
struct SessionPositions {
  explicit SessionPositions(const std::vector<int>& offsets) {
    const int n = offsets.empty() ? 0 : offsets.back();
    session.resize(n);
    pos.resize(n);
    for (std::size_t s = 0; s + 1 < offsets.size(); ++s) {
      for (int r = offsets[s]; r < offsets[s + 1]; ++r) {
        session[r] = static_cast<int>(s);
        pos[r] = r - offsets[s];
      }
    }
  }
  std::vector<int> session, pos;
};

// Correspondences in the order chosen; undirected edges keep their shortest length.
struct StBruteForceGraph {
  std::vector<std::array<std::int64_t, 2>> correspondences;
  std::map<std::pair<int, int>, double> edges;
  void Add(int a, int b, double length) {
    const std::pair<int, int> key{std::min(a, b), std::max(a, b)};
    auto it = edges.find(key);
    if (it == edges.end() || length < it->second) edges[key] = length;
  }
};

}  // namespace demoplan::testing

#endif  // DEMOPLAN_TESTING_ST_BRUTE_FORCE_H_
