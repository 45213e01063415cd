#ifndef DEMOPLAN_SCHEMAS_REGIONS_H_
#define DEMOPLAN_SCHEMAS_REGIONS_H_

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "schemas/artifact.h"
#include "schemas/safeset.h"

namespace demoplan {

// The `regions` artifact: the safe area of the planning space decomposed
// into regions for sequential composition (Melchior & Simmons, fig. 2).
// Region 0 is the goal. Every other region r has an exit boundary (cells of
// regions with smaller ids, so the region graph is acyclic), and from every
// cell of r a straight segment through safe cells reaches that boundary.
struct Regions {
  static constexpr const char* kType = "regions";
  static constexpr int kVersion = 1;
  static const char* const kDescription;

  // Labels of cells that belong to no region.
  static constexpr std::int32_t kUnsafe = -1;
  static constexpr std::int32_t kUnreachable = -2;  // safe, but not connected to the goal

  std::string embedding;  // the planning space
  std::string model;      // the safe-set model it was built on
  PlanningGrid grid;
  std::vector<std::int32_t> labels;  // per cell: region id, kUnsafe or kUnreachable
  // Geodesic distance to the goal through safe cells (planning units),
  // NaN for cells that are unsafe or unreachable.
  std::vector<double> distance;

  // Per region (index = region id):
  std::vector<std::int64_t> cell_count;
  // Exit boundary cells (grid indices) of region r:
  // exit_cells[exit_offsets[r] .. exit_offsets[r+1]); empty for the goal.
  std::vector<std::int64_t> exit_offsets{0};
  std::vector<std::int64_t> exit_cells;
  // Successor regions (those the exit boundary lies in), CSR like the exits.
  std::vector<std::int64_t> successor_offsets{0};
  std::vector<std::int64_t> successors;
  std::vector<double> boundary_width;     // extent of the exit boundary, planning units
  Eigen::MatrixX2d boundary_centre;       // the exit boundary's safest point
  std::vector<double> entry_distance;     // geodesic distance where the region starts

  // Region outlines (CGAL polygons with holes): rings of vertices
  // ring_vertices[ring_offsets[k] .. ring_offsets[k+1]) belonging to region
  // ring_region[k]; ring_hole[k] = 1 for a hole (clockwise), 0 for an outer
  // boundary (counter-clockwise).
  Eigen::MatrixX2d ring_vertices;
  std::vector<std::int64_t> ring_offsets{0};
  std::vector<std::int32_t> ring_region;
  std::vector<std::uint8_t> ring_hole;

  Eigen::MatrixX2d goal_points;  // the demonstrations' end points
  std::string goal_construction;  // how the goal region was formed

  // The control law: "centre", "nearest" or "compromise", and the boundary
  // width at which the compromise weighs centre and nearest equally.
  std::string waypoint_policy = "compromise";
  double compromise_width = 0.0;

  // Checked invariants: coverage, cells in no/several regions, visibility
  // failures, exit boundaries not nearer the goal, cycles.
  nlohmann::json invariants = nlohmann::json::object();
  nlohmann::json cost = nlohmann::json::object();
  std::string summary;

  int count() const { return static_cast<int>(cell_count.size()); }

  Artifact ToArtifact() const;
  static Regions FromArtifact(const Artifact& artifact);
  // The field list (schemas/archive.h) and the schema it declares.
  template <class Archive>
  void Serialize(Archive& ar);
  static SchemaSpec Schema();
};

}  // namespace demoplan

#endif  // DEMOPLAN_SCHEMAS_REGIONS_H_
