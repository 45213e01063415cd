#ifndef DEMOPLAN_STAGES_REGIONS_REGIONS_H_
#define DEMOPLAN_STAGES_REGIONS_REGIONS_H_

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "common/params.h"
#include "common/reporter.h"
#include "schemas/regions.h"
#include "schemas/safeset.h"

namespace demoplan {

constexpr int kRegionsStageVersion = 3;

struct RegionsOptions {
  // The planning space (shared with lift, safeset and plan).
  std::string embedding = "stisomap";
  // The waypoint a region's control law aims at on its exit boundary:
  // "centre" (safest), "nearest" (shortest) or "compromise" (narrow
  // boundaries favour the centre).
  std::string waypoint = "compromise";
  // Boundary width (planning units) at which the compromise weighs centre
  // and nearest point equally; 0: ten grid cells.
  double compromise_width = 0.0;
  // The goal region: safe cells within this distance (planning units) of
  // the convex hull of the demonstrations' end points; 0: two grid cells.
  // An end point in an unsafe cell stands in the nearest safe cell within
  // the larger of this plus one cell, eight cells and the ball radius.
  double goal_margin = 0.0;
  // Width of one frontier step, in grid cells (>= 1.5 keeps every level set
  // 8-connected across the free space).
  double band_cells = 2.0;
  // A frontier piece smaller than this (cells) does not split a region
  // around a hole.
  int min_branch_cells = 6;
  // Unsafe islands (not touching the grid's border) of fewer cells than
  // this do not split the frontier; they still block lines of sight.
  int min_hole_cells = 16;
  // Regions with fewer cells than this fraction of the safe area (slivers
  // along jagged boundaries) are merged into a neighbour along the
  // successor graph where every cell still sees the merged region's exit.
  double merge_fraction = 0.01;
  bool Check(std::string* error) const;
};

const ParamTable<RegionsOptions>& RegionsParams();

// The decomposition (the paper, Region Decomposition and Planning;
// docs/design.md §3.4): a frontier swept backwards from the goal along
// level sets of the geodesic distance to the goal through safe cells. A
// region grows while every cell of the frontier sees the region's exit
// boundary along a straight segment through safe cells; when that
// fails, the failing frontier piece opens a new region whose exit boundary
// is the frontier it came from. Where the frontier splits around a hole
// (two pieces that meet again through the cells beyond the frontier), each
// piece goes on as its own region; pieces that part for good (branches,
// corners) stay in their region while they see its exit. Small regions are
// then merged into neighbours where the invariant allows (merge_fraction).
// Throws InputError when no demonstration end point is safe.
Regions DecomposeRegions(const SafeSet& safe_set, const RegionsOptions& options,
                         Reporter& reporter);

// Recomputes the invariants from scratch (for tests and `verify`): every
// safe cell reachable from the goal in exactly one region, every cell of a
// region seeing its exit boundary, exits in regions nearer the goal, no
// cycles, every region reaching the goal. With `safe_set`, also that the
// regions' safe area is the safe set's. Returns the JSON stored as
// Regions::invariants: counts per invariant and their sum, "violations".
nlohmann::json CheckRegionInvariants(const Regions& regions, const SafeSet* safe_set = nullptr);

enum class WaypointPolicy { kCentre, kNearest, kCompromise };
// The policies' parameter names (regions.waypoint), in WaypointPolicy order.
const std::vector<std::string>& WaypointPolicyNames();
WaypointPolicy ParseWaypointPolicy(const std::string& name);  // throws InputError

// Queries on a decomposition, for the plan stage and the tests. Points are
// in the planning space. Build once, query often; queries are const and
// safe to run from several threads.
class RegionMap {
 public:
  explicit RegionMap(Regions regions);

  const Regions& regions() const { return regions_; }
  const PlanningGrid& grid() const { return regions_.grid; }

  // The region containing `x`, or -1 when `x` is in no region.
  int Locate(const Eigen::Vector2d& x) const;
  static constexpr int kGoal = 0;
  bool IsGoal(int region) const { return region == kGoal; }
  bool InGoal(const Eigen::Vector2d& x) const { return Locate(x) == kGoal; }

  // Safe area (the safeset the regions were built on).
  bool IsSafe(const Eigen::Vector2d& x) const;
  // Whether every cell the segment passes through is safe (a segment through
  // a grid corner needs both cells beside the corner).
  bool SegmentSafe(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const;

  std::vector<int> Successors(int region) const;
  const std::vector<Eigen::Vector2d>& ExitBoundary(int region) const { return exits_[region]; }
  double BoundaryWidth(int region) const { return regions_.boundary_width[region]; }

  struct Waypoint {
    Eigen::Vector2d point;  // on the exit boundary of `region`
    int region = -1;        // the region the step starts in
    int next_region = -1;   // the region `point` lies in (a successor)
  };
  // The control law of the region containing `x`: a point of its exit
  // boundary visible from `x`, chosen by `policy` (the artifact's policy when
  // omitted). When no boundary point is visible from `x` itself (possible
  // off a cell centre), the first waypoint is the centre of x's cell, from
  // which the boundary is visible by construction. Empty when `x` is in no
  // region or already in the goal.
  std::optional<Waypoint> NextWaypoint(const Eigen::Vector2d& x) const;
  std::optional<Waypoint> NextWaypoint(const Eigen::Vector2d& x, WaypointPolicy policy) const;

  // Follows the control law from `x` to the goal: the waypoints in order,
  // starting with `x`. Empty when `x` is in no region. At most
  // 2 * count() + 1 points (each step enters a region nearer the goal).
  std::vector<Eigen::Vector2d> PathToGoal(const Eigen::Vector2d& x) const;
  std::vector<Eigen::Vector2d> PathToGoal(const Eigen::Vector2d& x, WaypointPolicy policy) const;

  // Outside every region (docs/design.md §3.5):
  struct Nearest {
    Eigen::Vector2d point;  // the cell centre
    int cell = -1;
    int region = -1;        // its region (-1 for nearest-safe cells in no region)
    double distance = 0.0;
  };
  // The nearest cell centre that belongs to a region (nearest-region).
  std::optional<Nearest> NearestRegionCell(const Eigen::Vector2d& x) const;
  // The nearest safe cell centre (nearest-safe); its action is
  // NextWaypoint(result.point) when it lies in a region.
  std::optional<Nearest> NearestSafeCell(const Eigen::Vector2d& x) const;

 private:
  std::optional<Nearest> NearestOf(const std::vector<int>& cells, const Eigen::Vector2d& x) const;

  Regions regions_;
  WaypointPolicy policy_;
  double compromise_width_;
  std::vector<std::vector<Eigen::Vector2d>> exits_;   // exit boundary cell centres
  std::vector<std::vector<int>> exit_cells_;
  std::vector<int> region_cells_;  // cells in some region
  std::vector<int> safe_cells_;    // safe cells
};

}  // namespace demoplan

#endif  // DEMOPLAN_STAGES_REGIONS_REGIONS_H_
