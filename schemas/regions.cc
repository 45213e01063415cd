#include "schemas/regions.h"

#include <string>

#include "schemas/archive.h"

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

const char* const Regions::kDescription =
    "The safe area of the planning space decomposed into R regions for sequential composition; "
    "region 0 is the goal. Grid of NY x NX cells (as the safeset's); K rings of V vertices "
    "outline the regions; S demonstration end points.";

template <class Archive>
void Regions::Serialize(Archive& ar) {
  grid.Serialize(ar);
  const std::vector<std::int64_t> cells{grid.ny, grid.nx};
  ar.Data("labels", WithShape(labels, cells), {"NY", "NX"},
          "region of each cell; -1 unsafe, -2 safe but not connected to the goal");
  ar.Data("distance", WithShape(distance, cells), {"NY", "NX"},
          "geodesic distance to the goal through safe cells, planning units; NaN where unsafe or "
          "unreachable");
  ar.Data("region/cell_count", cell_count, {"R"}, "cells per region");
  ar.Data("region/exit_offsets", exit_offsets, {"R+1"},
          "region r's exit boundary is exit_cells[offsets[r] .. offsets[r+1])");
  ar.Data("region/exit_cells", exit_cells, {"E"},
          "exit boundary cells (grid index iy * NX + ix), in regions nearer the goal");
  ar.Data("region/successor_offsets", successor_offsets, {"R+1"},
          "region r's successors are successors[offsets[r] .. offsets[r+1])");
  ar.Data("region/successors", successors, {"G"}, "regions the exit boundary lies in (smaller ids)");
  ar.Data("region/boundary_width", boundary_width, {"R"},
          "extent of the exit boundary, planning units (0 for the goal)");
  ar.Data("region/boundary_centre", boundary_centre, {"R", 2},
          "the safest point of the exit boundary (largest clearance)");
  ar.Data("region/entry_distance", entry_distance, {"R"},
          "smallest geodesic distance to the goal in the region");
  ar.Data("rings/vertices", ring_vertices, {"V", 2}, "polygon ring vertices, planning units");
  ar.Data("rings/offsets", ring_offsets, {"K+1"}, "ring k is vertices[offsets[k] .. offsets[k+1])");
  ar.Data("rings/region", ring_region, {"K"}, "the region a ring outlines");
  ar.Data("rings/hole", ring_hole, {"K"},
          "1: a hole (clockwise); 0: an outer boundary (counter-clockwise)");
  ar.Data("goal/points", goal_points, {"S", 2}, "the demonstrations' end points");
  ar.Meta("embedding", embedding, "the planning space");
  ar.Meta("model", model, "the safe-set model the regions were built on");
  ar.Meta("count", WriteOnly([this] { return count(); }), "number of regions, the goal included");
  ar.Meta("goal_construction", goal_construction, "how the goal region was formed");
  ar.Meta("waypoint_policy", waypoint_policy, "centre, nearest or compromise");
  ar.Meta("compromise_width", compromise_width,
          "boundary width at which the compromise weighs centre and nearest equally");
  ar.Meta("invariants", invariants, "coverage and the counted violations of each invariant");
  ar.Meta("cost", cost, "seconds and visibility tests");
  ar.Meta("summary", summary, "one line on what the stage did");
}

SchemaSpec Regions::Schema() { return DescribeFields<Regions>(); }

Artifact Regions::ToArtifact() const { return WriteFields(*this); }

Regions Regions::FromArtifact(const Artifact& a) {
  Regions r = ReadFields<Regions>(a);
  r.grid.CheckCells(a);
  if (static_cast<int>(r.labels.size()) != r.grid.cells() ||
      static_cast<int>(r.distance.size()) != r.grid.cells()) {
    throw InputError(a.source(), "labels/distance do not match the grid's " +
                                     std::to_string(r.grid.cells()) + " cells");
  }
  const int n = r.count();
  if (n < 1) throw InputError(a.source(), "has no regions (not even the goal)");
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
  if (static_cast<int>(r.boundary_width.size()) != n || r.boundary_centre.rows() != n ||
      static_cast<int>(r.entry_distance.size()) != n) {
    throw InputError(a.source(), "per-region arrays disagree with the region count");
  }
  return r;
}

}  // namespace demoplan
