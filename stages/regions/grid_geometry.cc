#include "stages/regions/grid_geometry.h"

#include <cmath>
#include <cstdlib>
#include <limits>
#include <queue>

namespace demoplan {

namespace {

template <class Free>
bool SegmentFreeImpl(const PlanningGrid& grid, const Free& free, const Eigen::Vector2d& a,
                     const Eigen::Vector2d& b) {
  const int start = grid.CellOf(a), end = grid.CellOf(b);
  if (start < 0 || end < 0 || !free(start) || !free(end)) return false;
  const Eigen::Vector2d pa = (a - grid.origin) / grid.cell;
  const Eigen::Vector2d pb = (b - grid.origin) / grid.cell;
  int x = grid.Column(start), y = grid.Row(start);
  const int ex = grid.Column(end), ey = grid.Row(end);
  const double dx = pb.x() - pa.x(), dy = pb.y() - pa.y();
  const int step_x = dx > 0 ? 1 : -1, step_y = dy > 0 ? 1 : -1;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  // Parameter t in [0, 1] along the segment at which it crosses the next
  // vertical / horizontal grid line (Amanatides & Woo).
  double t_x = dx == 0 ? kInf : (dx > 0 ? (x + 1 - pa.x()) / dx : (pa.x() - x) / -dx);
  double t_y = dy == 0 ? kInf : (dy > 0 ? (y + 1 - pa.y()) / dy : (pa.y() - y) / -dy);
  const double dt_x = dx == 0 ? kInf : 1.0 / std::abs(dx);
  const double dt_y = dy == 0 ? kInf : 1.0 / std::abs(dy);
  constexpr double kCorner = 1e-9;
  while (x != ex || y != ey) {
    const bool x_done = x == ex, y_done = y == ey;
    if (!x_done && !y_done && std::abs(t_x - t_y) <= kCorner * std::max(1.0, t_x)) {
      // Through a corner: both cells beside it must be free.
      if (!free(grid.Index(x + step_x, y)) || !free(grid.Index(x, y + step_y))) return false;
      x += step_x;
      y += step_y;
      t_x += dt_x;
      t_y += dt_y;
    } else if (!x_done && (y_done || t_x < t_y)) {
      x += step_x;
      t_x += dt_x;
    } else {
      y += step_y;
      t_y += dt_y;
    }
    if (!grid.Inside(x, y) || !free(grid.Index(x, y))) return false;
  }
  return true;
}

}  // namespace

bool SegmentFree(const PlanningGrid& grid, const std::function<bool(int)>& free,
                 const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return SegmentFreeImpl(grid, free, a, b);
}

bool SegmentFree(const PlanningGrid& grid, const std::vector<std::uint8_t>& free,
                 const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return SegmentFreeImpl(grid, [&free](int c) { return free[c] != 0; }, a, b);
}

void GridDijkstra(const PlanningGrid& grid, const std::vector<std::uint8_t>& free,
                  const std::vector<int>& sources, std::vector<double>* distance,
                  std::vector<int>* parent) {
  distance->assign(grid.cells(), std::numeric_limits<double>::infinity());
  parent->assign(grid.cells(), -1);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
  for (int s : sources) {
    if (!free[s] || (*distance)[s] == 0.0) continue;
    (*distance)[s] = 0.0;
    queue.push({0.0, s});
  }
  const auto is_free = [&free](int c) { return free[c] != 0; };
  while (!queue.empty()) {
    const auto [d, c] = queue.top();
    queue.pop();
    if (d > (*distance)[c]) continue;
    ForEachMove(grid, c, is_free, [&](int n, double length) {
      const double nd = d + length * grid.cell;
      if (nd < (*distance)[n]) {
        (*distance)[n] = nd;
        (*parent)[n] = c;
        queue.push({nd, n});
      }
    });
  }
}

}  // namespace demoplan
