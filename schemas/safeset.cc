#include "schemas/safeset.h"

#include <cmath>

#include "schemas/archive.h"

namespace demoplan {

int PlanningGrid::CellOf(const Eigen::Vector2d& p) const {
  if (!(cell > 0.0)) return -1;
  const double fx = std::floor((p.x() - origin.x()) / cell);
  const double fy = std::floor((p.y() - origin.y()) / cell);
  if (!(fx >= 0.0 && fy >= 0.0 && fx < nx && fy < ny)) return -1;
  return Index(static_cast<int>(fx), static_cast<int>(fy));
}

int SafeSet::SafeCount() const {
  int n = 0;
  for (auto s : safe) n += s != 0;
  return n;
}

template <class Archive>
void PlanningGrid::Serialize(Archive& ar) {
  ar.Data("grid/origin", origin, {2}, "lower-left corner of cell (0, 0), planning units");
  ar.Meta("grid", Convert([this] { return nlohmann::json{{"cell", cell}, {"nx", nx}, {"ny", ny}}; },
                          [this](const nlohmann::json& g) {
                            cell = g.at("cell").get<double>();
                            nx = g.at("nx").get<int>();
                            ny = g.at("ny").get<int>();
                          }),
          "cell (cell size, planning units), nx, ny");
}
template void PlanningGrid::Serialize(WriteArchive&);
template void PlanningGrid::Serialize(ReadArchive&);
template void PlanningGrid::Serialize(SchemaArchive&);

void PlanningGrid::CheckCells(const Artifact& a) const {
  if (!(cell > 0.0) || nx < 1 || ny < 1) {
    throw InputError(a.source(), "grid has no cells (cell " + std::to_string(cell) + ", " +
                                     std::to_string(nx) + " x " + std::to_string(ny) + ")");
  }
}

const char* const SafeSet::kDescription =
    "Which cells of a regular grid over the 2-D planning space are safe to occupy (ball model or "
    "robot model). NY x NX cells, row iy holds cells with y in [origin_y + iy*cell, origin_y + "
    "(iy+1)*cell). P embedded demonstration points in S demonstrations.";

template <class Archive>
void SafeSet::Serialize(Archive& ar) {
  grid.Serialize(ar);
  const std::vector<std::int64_t> cells{grid.ny, grid.nx};
  ar.Data("safe", WithShape(safe, cells), {"NY", "NX"}, "1 where the cell is safe");
  ar.Data("liftable", WithShape(liftable, cells), {"NY", "NX"},
          "1 where the cell centre lies inside the lift triangulation or the cell is "
          "demonstrated");
  // A safe set made by hand (tests, figures) may leave `demonstrated` empty.
  ar.Data("demonstrated",
          WriteAs(demonstrated,
                  [&] {
                    return Array{cells, demonstrated.empty()
                                            ? std::vector<std::uint8_t>(safe.size(), 0)
                                            : demonstrated};
                  }),
          {"NY", "NX"},
          "1 where a demonstration's embedded path crosses the cell or passes within one cell of "
          "it (safe under every model: demonstrated configurations are known free)");
  ar.Data("demos/points", demos.points, {"P", 2},
          "embedded demonstration points, demonstration by demonstration, in time order");
  ar.Data("demos/offsets", demos.offsets, {"S+1"},
          "demonstration s holds points offsets[s] .. offsets[s+1]-1");
  ar.Data("demos/session_id", demos.session_ids, {"S"},
          "the session each demonstration came from");
  ar.Meta("embedding", embedding, "the planning space: svd, isomap or stisomap");
  ar.Meta("model", model, "the model used: ball or robot");
  ar.Meta("model_note", model_note,
          "why the model used differs from the one asked for; empty when it does not");
  ar.Meta("radius", radius, "ball radius used (ball model), planning units");
  ar.Meta("cost", cost, "seconds, cells checked, collision queries, cells rejected per reason");
  ar.Meta("safe_cells", WriteOnly([this] { return SafeCount(); }), "number of safe cells");
  ar.Meta("summary", summary, "one line on what the stage did");
}

SchemaSpec SafeSet::Schema() { return DescribeFields<SafeSet>(); }

Artifact SafeSet::ToArtifact() const { return WriteFields(*this); }

SafeSet SafeSet::FromArtifact(const Artifact& a) {
  SafeSet s = ReadFields<SafeSet>(a);
  s.grid.CheckCells(a);
  if (static_cast<int>(s.safe.size()) != s.grid.cells() ||
      static_cast<int>(s.liftable.size()) != s.grid.cells() ||
      static_cast<int>(s.demonstrated.size()) != s.grid.cells()) {
    throw InputError(a.source(), "safe/liftable do not match the grid's " +
                                     std::to_string(s.grid.cells()) + " cells");
  }
  if (s.demos.offsets.empty() || s.demos.offsets.front() != 0 ||
      s.demos.offsets.back() != s.demos.points.rows() ||
      static_cast<int>(s.demos.session_ids.size()) != s.demos.demos()) {
    throw InputError(a.source(), "demos/offsets do not cover demos/points");
  }
  for (int d = 0; d < s.demos.demos(); ++d) {
    if (s.demos.offsets[d + 1] <= s.demos.offsets[d]) {
      throw InputError(a.source(), "demonstration " + std::to_string(d) + " has no points");
    }
  }
  return s;
}

}  // namespace demoplan
