#ifndef DEMOPLAN_SCHEMAS_SAFESET_H_
#define DEMOPLAN_SCHEMAS_SAFESET_H_

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "schemas/artifact.h"

namespace demoplan {

// A regular grid over the 2-D planning space. Cell (ix, iy) covers
// [origin + (ix, iy) * cell, origin + (ix + 1, iy + 1) * cell); cells are
// numbered row by row: index = iy * nx + ix.
struct PlanningGrid {
  Eigen::Vector2d origin = Eigen::Vector2d::Zero();  // lower-left corner of cell 0
  double cell = 0.0;                                 // cell size, planning-space units
  int nx = 0;
  int ny = 0;

  int cells() const { return nx * ny; }
  int Index(int ix, int iy) const { return iy * nx + ix; }
  int Column(int index) const { return index % nx; }
  int Row(int index) const { return index / nx; }
  bool Inside(int ix, int iy) const { return ix >= 0 && iy >= 0 && ix < nx && iy < ny; }
  Eigen::Vector2d Centre(int index) const {
    return origin + cell * Eigen::Vector2d(Column(index) + 0.5, Row(index) + 0.5);
  }
  // The cell containing `p`, or -1 when `p` is outside the grid.
  int CellOf(const Eigen::Vector2d& p) const;
  Eigen::Vector2d upper() const { return origin + cell * Eigen::Vector2d(nx, ny); }

  // A grid as artifact content: dataset `grid/origin` and meta `grid`
  // ({cell, nx, ny}), in the field lists of safeset and regions.
  template <class Archive>
  void Serialize(Archive& ar);
  // Throws InputError naming `artifact` for a grid without cells.
  void CheckCells(const Artifact& artifact) const;
};

// The embedded demonstrations as polylines in the planning space: points
// [offsets[s], offsets[s+1]) belong to demonstration s, in time order.
struct PlanningDemos {
  Eigen::MatrixX2d points;
  std::vector<std::int64_t> offsets{0};
  std::vector<std::string> session_ids;

  int demos() const { return static_cast<int>(offsets.size()) - 1; }
  Eigen::Vector2d Start(int s) const { return points.row(offsets[s]).transpose(); }
  Eigen::Vector2d End(int s) const { return points.row(offsets[s + 1] - 1).transpose(); }
};

// The `safeset` artifact: which cells of the planning space are safe to
// occupy, by the ball model (the paper's simplification) or the robot model
// (the configuration lifted from the cell keeps the robot inside the swept,
// known-free workspace and inside its joint limits).
struct SafeSet {
  static constexpr const char* kType = "safeset";
  static constexpr int kVersion = 1;
  static const char* const kDescription;

  std::string embedding;  // the planning space: "svd", "isomap" or "stisomap"
  std::string model;      // "ball" or "robot": the model actually used
  // Why the model used differs from the one asked for, "" when it does not
  // ("the dataset has no robot model: ball model used").
  std::string model_note;
  PlanningGrid grid;
  std::vector<std::uint8_t> safe;        // per cell, 1 = safe
  std::vector<std::uint8_t> liftable;    // per cell, 1 = centre inside the triangulation
                                         // or the cell demonstrated
  // Per cell, 1 = a demonstration's embedded path crosses the cell or passes
  // within one cell of it: safe under every model (the demonstrated
  // configurations there are known free), so the safe area contains the
  // demonstrations and each connects its start to its end.
  std::vector<std::uint8_t> demonstrated;
  PlanningDemos demos;                   // the embedded demonstrations
  double radius = 0.0;                   // ball radius used (ball model), planning units
  // What it cost and what it found: seconds, cells checked, collision
  // queries, cells rejected per reason.
  nlohmann::json cost = nlohmann::json::object();
  std::string summary;

  bool Safe(int index) const { return index >= 0 && safe[index] != 0; }
  int SafeCount() const;

  Artifact ToArtifact() const;
  static SafeSet FromArtifact(const Artifact& artifact);
  // The field list (schemas/archive.h) and the schema it declares.
  template <class Archive>
  void Serialize(Archive& ar);
  static SchemaSpec Schema();
};

}  // namespace demoplan

#endif  // DEMOPLAN_SCHEMAS_SAFESET_H_
