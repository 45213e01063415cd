#include "schemas/safeset.h"

#include <cmath>

#include "schemas/error.h"
#include "schemas/schema.h"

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

void WritePlanningGrid(Artifact& a, const PlanningGrid& grid) {
  a.PutDoubles("grid/origin", {grid.origin.x(), grid.origin.y()});
  a.meta()["grid"] = {{"cell", grid.cell}, {"nx", grid.nx}, {"ny", grid.ny}};
}

Artifact SafeSet::ToArtifact() const {
  Artifact a(kType, CurrentSchemaVersion(kType));
  WritePlanningGrid(a, grid);
  a.PutBytes("safe", safe, {grid.ny, grid.nx});
  a.PutBytes("liftable", liftable, {grid.ny, grid.nx});
  // A safe set made by hand (tests, figures) may leave `demonstrated` empty.
  a.PutBytes("demonstrated",
             demonstrated.empty() ? std::vector<std::uint8_t>(safe.size(), 0) : demonstrated,
             {grid.ny, grid.nx});
  a.PutMatrix("demos/points", demos.points);
  a.PutInts("demos/offsets", demos.offsets);
  a.PutStrings("demos/session_id", demos.session_ids);
  a.meta()["embedding"] = embedding;
  a.meta()["model"] = model;
  a.meta()["model_note"] = model_note;
  a.meta()["radius"] = radius;
  a.meta()["cost"] = cost;
  a.meta()["safe_cells"] = SafeCount();
  a.meta()["summary"] = summary;
  return a;
}

PlanningGrid ReadPlanningGrid(const Artifact& a) {
  PlanningGrid grid;
  const auto origin = a.GetDoubles("grid/origin");
  if (origin.size() != 2) throw InputError(a.source(), "grid/origin must hold 2 values");
  grid.origin = Eigen::Vector2d(origin[0], origin[1]);
  const auto& g = a.meta().at("grid");
  grid.cell = g.at("cell").get<double>();
  grid.nx = g.at("nx").get<int>();
  grid.ny = g.at("ny").get<int>();
  if (!(grid.cell > 0.0) || grid.nx < 1 || grid.ny < 1) {
    throw InputError(a.source(), "grid has no cells (cell " + std::to_string(grid.cell) + ", " +
                                     std::to_string(grid.nx) + " x " + std::to_string(grid.ny) +
                                     ")");
  }
  return grid;
}

SafeSet SafeSet::FromArtifact(const Artifact& a) {
  if (a.type() != kType) {
    throw InputError(a.source(), "is a '" + a.type() + "' artifact, expected 'safeset'");
  }
  SafeSet s;
  s.grid = ReadPlanningGrid(a);
  s.safe = a.GetBytes("safe");
  s.liftable = a.GetBytes("liftable");
  s.demonstrated = a.GetBytes("demonstrated");
  if (static_cast<int>(s.safe.size()) != s.grid.cells() ||
      static_cast<int>(s.liftable.size()) != s.grid.cells() ||
      static_cast<int>(s.demonstrated.size()) != s.grid.cells()) {
    throw InputError(a.source(), "safe/liftable do not match the grid's " +
                                     std::to_string(s.grid.cells()) + " cells");
  }
  const Eigen::MatrixXd points = a.GetMatrix("demos/points");
  if (points.cols() != 2) throw InputError(a.source(), "demos/points must have 2 columns");
  s.demos.points = points;
  s.demos.offsets = a.GetInts("demos/offsets");
  s.demos.session_ids = a.GetStrings("demos/session_id");
  if (s.demos.offsets.empty() || s.demos.offsets.front() != 0 ||
      s.demos.offsets.back() != points.rows() ||
      static_cast<int>(s.demos.session_ids.size()) != s.demos.demos()) {
    throw InputError(a.source(), "demos/offsets do not cover demos/points");
  }
  for (int d = 0; d < s.demos.demos(); ++d) {
    if (s.demos.offsets[d + 1] <= s.demos.offsets[d]) {
      throw InputError(a.source(), "demonstration " + std::to_string(d) + " has no points");
    }
  }
  s.embedding = a.meta().at("embedding").get<std::string>();
  s.model = a.meta().at("model").get<std::string>();
  s.model_note = a.meta().value("model_note", "");
  s.radius = a.meta().value("radius", 0.0);
  s.cost = a.meta().value("cost", nlohmann::json::object());
  s.summary = a.meta().value("summary", "");
  return s;
}

}  // namespace demoplan
