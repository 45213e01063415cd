#ifndef DEMOPLAN_STAGES_REGIONS_GRID_GEOMETRY_H_
#define DEMOPLAN_STAGES_REGIONS_GRID_GEOMETRY_H_

#include <cstdint>
#include <functional>
#include <vector>

#include <Eigen/Core>

#include "schemas/safeset.h"

namespace demoplan {

// Moves between grid cells, shared by the decomposition, its invariant
// checks and the queries: the 8 neighbours, where a diagonal step needs both
// cells beside the corner to be free (no corner cutting), so that a move is
// possible exactly when the straight segment between the two cell centres
// stays in free cells.
template <class Free, class Visit>
void ForEachMove(const PlanningGrid& grid, int cell, const Free& free, const Visit& visit) {
  static constexpr int kDx[8] = {1, -1, 0, 0, 1, 1, -1, -1};
  static constexpr int kDy[8] = {0, 0, 1, -1, 1, -1, 1, -1};
  static constexpr double kDiagonal = 1.4142135623730951;
  const int x = grid.Column(cell), y = grid.Row(cell);
  for (int k = 0; k < 8; ++k) {
    const int nx = x + kDx[k], ny = y + kDy[k];
    if (!grid.Inside(nx, ny)) continue;
    const int n = grid.Index(nx, ny);
    if (!free(n)) continue;
    if (k >= 4 && (!free(grid.Index(nx, y)) || !free(grid.Index(x, ny)))) continue;
    visit(n, k >= 4 ? kDiagonal : 1.0);
  }
}

// Whether every cell the segment a-b passes through is free. A segment
// through a grid corner needs both cells beside the corner. Points outside
// the grid are not free.
bool SegmentFree(const PlanningGrid& grid, const std::function<bool(int)>& free,
                 const Eigen::Vector2d& a, const Eigen::Vector2d& b);

// The same on a mask (1 = free), without the std::function indirection.
bool SegmentFree(const PlanningGrid& grid, const std::vector<std::uint8_t>& free,
                 const Eigen::Vector2d& a, const Eigen::Vector2d& b);

// Multi-source shortest paths over the free cells with the moves above
// (edge lengths 1 and sqrt 2, times the cell size): distance from the
// nearest source, +inf where not reached; parent[c] is the previous cell on
// a shortest path (-1 at a source or where not reached).
void GridDijkstra(const PlanningGrid& grid, const std::vector<std::uint8_t>& free,
                  const std::vector<int>& sources, std::vector<double>* distance,
                  std::vector<int>* parent);

}  // namespace demoplan

#endif  // DEMOPLAN_STAGES_REGIONS_GRID_GEOMETRY_H_
