#include <cmath>
#include <limits>
#include <stdexcept>

#include "stages/regions/grid_geometry.h"
#include "stages/regions/regions.h"

namespace demoplan {

RegionMap::RegionMap(Regions regions)
    : regions_(std::move(regions)),
      policy_(ParseWaypointPolicy(regions_.waypoint_policy)),
      compromise_width_(regions_.compromise_width) {
  const PlanningGrid& grid = regions_.grid;
  if (static_cast<int>(regions_.labels.size()) != grid.cells()) {
    throw std::logic_error("RegionMap: labels do not match the grid");
  }
  const int count = regions_.count();
  exits_.resize(count);
  exit_cells_.resize(count);
  for (int r = 0; r < count; ++r) {
    for (auto k = regions_.exit_offsets[r]; k < regions_.exit_offsets[r + 1]; ++k) {
      const int e = static_cast<int>(regions_.exit_cells[k]);
      exit_cells_[r].push_back(e);
      exits_[r].push_back(grid.Centre(e));
    }
  }
  for (int c = 0; c < grid.cells(); ++c) {
    if (regions_.labels[c] >= 0) region_cells_.push_back(c);
    if (regions_.labels[c] != Regions::kUnsafe) safe_cells_.push_back(c);
  }
}

int RegionMap::Locate(const Eigen::Vector2d& x) const {
  const int c = regions_.grid.CellOf(x);
  if (c < 0) return -1;
  const int label = regions_.labels[c];
  return label >= 0 ? label : -1;
}

bool RegionMap::IsSafe(const Eigen::Vector2d& x) const {
  const int c = regions_.grid.CellOf(x);
  return c >= 0 && regions_.labels[c] != Regions::kUnsafe;
}

bool RegionMap::SegmentSafe(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const {
  const auto& labels = regions_.labels;
  return SegmentFree(
      regions_.grid, [&labels](int c) { return labels[c] != Regions::kUnsafe; }, a, b);
}

std::vector<int> RegionMap::Successors(int region) const {
  std::vector<int> out;
  for (auto k = regions_.successor_offsets[region]; k < regions_.successor_offsets[region + 1];
       ++k) {
    out.push_back(static_cast<int>(regions_.successors[k]));
  }
  return out;
}

std::optional<RegionMap::Waypoint> RegionMap::NextWaypoint(const Eigen::Vector2d& x) const {
  return NextWaypoint(x, policy_);
}

std::optional<RegionMap::Waypoint> RegionMap::NextWaypoint(const Eigen::Vector2d& x,
                                                           WaypointPolicy policy) const {
  const int r = Locate(x);
  if (r < 0 || IsGoal(r)) return std::nullopt;
  const PlanningGrid& grid = regions_.grid;
  const Eigen::Vector2d centre = regions_.boundary_centre.row(r).transpose();
  // Weight of the centre against the nearest point: 1 at a boundary much
  // narrower than the compromise width, 1/2 at that width, toward 0 wider.
  double w = 0.0;
  if (policy == WaypointPolicy::kCentre) {
    w = 1.0;
  } else if (policy == WaypointPolicy::kCompromise) {
    const double width = regions_.boundary_width[r];
    w = compromise_width_ / (compromise_width_ + width);
  }
  int best = -1;
  double best_cost = std::numeric_limits<double>::infinity();
  const auto& exit = exits_[r];
  for (std::size_t i = 0; i < exit.size(); ++i) {
    const double cost = (1.0 - w) * (exit[i] - x).norm() + w * (exit[i] - centre).norm();
    if (cost >= best_cost) continue;
    if (!SegmentSafe(x, exit[i])) continue;
    best = static_cast<int>(i);
    best_cost = cost;
  }
  Waypoint step;
  step.region = r;
  if (best < 0) {
    // Off a cell centre the boundary may be hidden; the cell's centre sees
    // it by construction, and the way there stays inside the cell.
    const int c = grid.CellOf(x);
    step.point = grid.Centre(c);
    step.next_region = r;
    if ((step.point - x).norm() < 1e-12 * std::max(1.0, grid.cell)) {
      throw std::logic_error("region " + std::to_string(r) +
                             ": no exit boundary point visible from a cell centre");
    }
    return step;
  }
  step.point = exit[best];
  step.next_region = regions_.labels[exit_cells_[r][best]];
  return step;
}

std::vector<Eigen::Vector2d> RegionMap::PathToGoal(const Eigen::Vector2d& x) const {
  return PathToGoal(x, policy_);
}

std::vector<Eigen::Vector2d> RegionMap::PathToGoal(const Eigen::Vector2d& x,
                                                   WaypointPolicy policy) const {
  if (Locate(x) < 0) return {};
  std::vector<Eigen::Vector2d> path{x};
  const int limit = 2 * regions_.count() + 1;
  while (static_cast<int>(path.size()) <= limit) {
    const auto step = NextWaypoint(path.back(), policy);
    if (!step) return path;
    path.push_back(step->point);
  }
  throw std::logic_error("control law did not reach the goal within " + std::to_string(limit) +
                         " waypoints");
}

std::optional<RegionMap::Nearest> RegionMap::NearestOf(const std::vector<int>& cells,
                                                       const Eigen::Vector2d& x) const {
  const PlanningGrid& grid = regions_.grid;
  int best = -1;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (int c : cells) {
    const double d2 = (grid.Centre(c) - x).squaredNorm();
    if (d2 < best_d2) best = c, best_d2 = d2;
  }
  if (best < 0) return std::nullopt;
  Nearest n;
  n.cell = best;
  n.point = grid.Centre(best);
  n.region = regions_.labels[best] >= 0 ? regions_.labels[best] : -1;
  n.distance = std::sqrt(best_d2);
  return n;
}

std::optional<RegionMap::Nearest> RegionMap::NearestRegionCell(const Eigen::Vector2d& x) const {
  return NearestOf(region_cells_, x);
}

std::optional<RegionMap::Nearest> RegionMap::NearestSafeCell(const Eigen::Vector2d& x) const {
  return NearestOf(safe_cells_, x);
}

}  // namespace demoplan
