#ifndef DEMOPLAN_STAGES_SAFESET_SAFESET_H_
#define DEMOPLAN_STAGES_SAFESET_SAFESET_H_

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "common/params.h"
#include "common/reporter.h"
#include "schemas/embedding.h"
#include "schemas/safeset.h"
#include "schemas/trajectories.h"
#include "stages/lift/lift.h"

namespace demoplan {

constexpr int kSafeSetStageVersion = 3;

struct SafeSetOptions {
  // The planning space (shared with lift, regions and plan).
  std::string embedding = "stisomap";
  // "robot": the configuration lifted from a cell keeps the robot inside
  // the workspace its collision geometry swept during the demonstrations
  // (plus `buffer_m`) and inside its joint limits. "ball": a cell is safe
  // within `radius` of an embedded demonstration point (the paper's
  // simplification). A dataset without a robot model uses the ball model.
  std::string model = "robot";
  // Ball radius, planning units; 0: 4% of the embedding's larger extent.
  double radius = 0.0;
  // Grid cell size, planning units; 0: 1/160 of the embedding's larger
  // extent.
  double resolution = 0.0;
  // Ball model: also safe within `radius` of the segment between
  // consecutive points of one demonstration (not only of the points).
  bool segments = true;
  // Cells whose centre lies outside the lift triangulation are unsafe
  // (they cannot be lifted). Always on for the robot model.
  bool within_triangulation = true;
  // Grid bounds: the embedding's bounding box widened by this much
  // (planning units); 0: the radius plus two cells.
  double margin = 0.0;
  // Refuse grids with more cells than this (a too fine resolution).
  int max_cells = 4000000;
  // Robot model: voxel size of the swept-volume octree (m), the buffer
  // added around the swept volume (m), configurations sampled along each
  // demonstration per voxel of end-effector travel, and the tolerance on
  // joint limits (rad or m).
  double octree_resolution_m = 0.02;
  double buffer_m = 0.02;
  double joint_limit_tolerance = 1e-6;
  // Robot model: the largest collision mesh file read (MB).
  int max_mesh_mb = 25;
  // Robot model: the folders its URDF and meshes may be read from
  // (RobotModelRoots); set by the caller, not a parameter. Empty: anywhere.
  std::vector<std::string> read_roots;

  bool Check(std::string* error) const;
};

// Declares safeset.* and the shared planning.embedding.
const ParamTable<SafeSetOptions>& SafeSetParams();

// The embedded demonstrations of `embedding` as planning-space polylines
// (first two coordinates), one per session, in time order. Throws
// InputError when the embedding is missing, not 2-D or does not match the
// trajectories.
PlanningDemos PlanningDemonstrations(const Embeddings& embeddings, const Trajectories& trajectories,
                                     const std::string& embedding);

// A grid covering the points' bounding box widened by `margin`, with cells
// of size `cell`. Throws InputError (naming `safeset.resolution`) when it
// would exceed `max_cells`.
PlanningGrid GridAround(const Eigen::MatrixX2d& points, double cell, double margin,
                        int max_cells);

// The cells a demonstration's embedded path crosses, and those within one
// cell of it (the path rasterised with cv::polylines, 4-connected at
// sub-cell precision, then dilated by one cell so that every cell the
// continuous path passes through is included).
// `admissible` (one flag per demonstration point, or empty for all): a
// segment with an inadmissible end (a logged configuration beyond the robot
// model's joint limits) is left out.
// `crossed` (optional) receives exactly the cells the paths pass through.
std::vector<std::uint8_t> DemonstratedCells(const PlanningGrid& grid, const PlanningDemos& demos,
                                            const std::vector<std::uint8_t>& admissible = {},
                                            std::vector<std::uint8_t>* crossed = nullptr);

// Ball model: 1 where the cell centre lies within `radius` of a
// demonstration point or, with `segments`, of a segment between consecutive
// points of one demonstration.
std::vector<std::uint8_t> BallSafeCells(const PlanningGrid& grid, const PlanningDemos& demos,
                                        double radius, bool segments);

// The stage: the safe cells of the planning space by the chosen model.
// `lift` is the lift map of the same embedding. For the robot model the
// trajectories' robot_urdf names the robot; without one the ball model is
// used and the result says so.
SafeSet ComputeSafeSet(const Embeddings& embeddings, const LiftMap& lift,
                       const Trajectories& trajectories, const SafeSetOptions& options,
                       Reporter& reporter);

}  // namespace demoplan

#endif  // DEMOPLAN_STAGES_SAFESET_SAFESET_H_
