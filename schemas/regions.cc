#include "schemas/regions.h"

#include <string>

#include "schemas/error.h"
#include "schemas/schema.h"

namespace demoplan {

namespace {

void CheckCsr(const Artifact& a, const std::vector<std::int64_t>& offsets, std::size_t values,
              int count, const std::string& name) {
  if (static_cast<int>(offsets.size()) != count + 1 || offsets.front() != 0 ||
      offsets.back() != static_cast<std::int64_t>(values)) {
    throw InputError(a.source(), name + " offsets do not match the " + std::to_string(count) +
                                     " regions");
  }
  for (std::size_t i = 0; i + 1 < offsets.size(); ++i) {
    if (offsets[i + 1] < offsets[i]) throw InputError(a.source(), name + " offsets decrease");
  }
}

}  // namespace

Artifact Regions::ToArtifact() const {
  Artifact a(kType, CurrentSchemaVersion(kType));
  WritePlanningGrid(a, grid);
  a.PutInt32s("labels", labels, {grid.ny, grid.nx});
  a.Set("distance", Array{{grid.ny, grid.nx}, distance});
  a.PutInts("region/cell_count", cell_count);
  a.PutInts("region/exit_offsets", exit_offsets);
  a.PutInts("region/exit_cells", exit_cells);
  a.PutInts("region/successor_offsets", successor_offsets);
  a.PutInts("region/successors", successors);
  a.PutDoubles("region/boundary_width", boundary_width);
  a.PutMatrix("region/boundary_centre", boundary_centre);
  a.PutDoubles("region/entry_distance", entry_distance);
  a.PutMatrix("rings/vertices", ring_vertices);
  a.PutInts("rings/offsets", ring_offsets);
  a.PutInt32s("rings/region", ring_region);
  a.PutBytes("rings/hole", ring_hole);
  a.PutMatrix("goal/points", goal_points);
  a.meta()["embedding"] = embedding;
  a.meta()["model"] = model;
  a.meta()["count"] = count();
  a.meta()["goal_construction"] = goal_construction;
  a.meta()["waypoint_policy"] = waypoint_policy;
  a.meta()["compromise_width"] = compromise_width;
  a.meta()["invariants"] = invariants;
  a.meta()["cost"] = cost;
  a.meta()["summary"] = summary;
  return a;
}

Regions Regions::FromArtifact(const Artifact& a) {
  if (a.type() != kType) {
    throw InputError(a.source(), "is a '" + a.type() + "' artifact, expected 'regions'");
  }
  Regions r;
  r.grid = ReadPlanningGrid(a);
  r.labels = a.GetInt32s("labels");
  r.distance = a.GetDoubles("distance");
  if (static_cast<int>(r.labels.size()) != r.grid.cells() ||
      static_cast<int>(r.distance.size()) != r.grid.cells()) {
    throw InputError(a.source(), "labels/distance do not match the grid's " +
                                     std::to_string(r.grid.cells()) + " cells");
  }
  r.cell_count = a.GetInts("region/cell_count");
  const int n = r.count();
  if (n < 1) throw InputError(a.source(), "has no regions (not even the goal)");
  r.exit_offsets = a.GetInts("region/exit_offsets");
  r.exit_cells = a.GetInts("region/exit_cells");
  r.successor_offsets = a.GetInts("region/successor_offsets");
  r.successors = a.GetInts("region/successors");
  CheckCsr(a, r.exit_offsets, r.exit_cells.size(), n, "region/exit");
  CheckCsr(a, r.successor_offsets, r.successors.size(), n, "region/successor");
  for (auto c : r.exit_cells) {
    if (c < 0 || c >= r.grid.cells()) throw InputError(a.source(), "exit cell outside the grid");
  }
  for (auto s : r.successors) {
    if (s < 0 || s >= n) throw InputError(a.source(), "successor is not a region");
  }
  for (auto l : r.labels) {
    if (l >= n || l < kUnreachable) throw InputError(a.source(), "label is not a region");
  }
  r.boundary_width = a.GetDoubles("region/boundary_width");
  r.boundary_centre = a.GetMatrix("region/boundary_centre");
  r.entry_distance = a.GetDoubles("region/entry_distance");
  if (static_cast<int>(r.boundary_width.size()) != n || r.boundary_centre.rows() != n ||
      r.boundary_centre.cols() != 2 || static_cast<int>(r.entry_distance.size()) != n) {
    throw InputError(a.source(), "per-region arrays disagree with the region count");
  }
  r.ring_vertices = a.GetMatrix("rings/vertices");
  r.ring_offsets = a.GetInts("rings/offsets");
  r.ring_region = a.GetInt32s("rings/region");
  r.ring_hole = a.GetBytes("rings/hole");
  r.goal_points = a.GetMatrix("goal/points");
  r.embedding = a.meta().at("embedding").get<std::string>();
  r.model = a.meta().value("model", "");
  r.goal_construction = a.meta().value("goal_construction", "");
  r.waypoint_policy = a.meta().at("waypoint_policy").get<std::string>();
  r.compromise_width = a.meta().at("compromise_width").get<double>();
  r.invariants = a.meta().value("invariants", nlohmann::json::object());
  r.cost = a.meta().value("cost", nlohmann::json::object());
  r.summary = a.meta().value("summary", "");
  return r;
}

}  // namespace demoplan
