#ifndef DEMOPLAN_STAGES_SAFESET_ROBOT_SAFE_AREA_H_
#define DEMOPLAN_STAGES_SAFESET_ROBOT_SAFE_AREA_H_

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "common/reporter.h"
#include "robot/robot_model.h"
#include "schemas/safeset.h"
#include "schemas/trajectories.h"
#include "stages/lift/lift.h"

namespace octomap {
class OcTree;
}

namespace demoplan {

struct SafeSetOptions;

// The workspace a robot's collision geometry swept over a set of
// configurations, dilated by a buffer: the known-free space of the full
// safe-area method (Melchior & Simmons; docs/design.md §3.7, the robot model).
// Voxels of size `resolution_m` whose centre lies within
// buffer + half a voxel diagonal of a collision body at some sampled
// configuration are swept (so that the demonstrated configurations
// themselves never touch an unswept voxel). Consecutive configurations of a
// demonstration are interpolated so that no body moves more than a voxel
// between samples. The complement within the workspace bounds (the swept
// box widened by two voxels) is an octomap OcTree of occupied voxels.
class SweptVolume {
 public:
  // `demonstrations`: per demonstration, its configurations in time order
  // (robot joint order, one row per sample). Throws InputError naming
  // `safeset.octree_resolution_m` for a voxel grid that would be too large.
  SweptVolume(const RobotModel& robot, const std::vector<Eigen::MatrixXd>& demonstrations,
              double resolution_m, double buffer_m, Reporter& reporter);
  ~SweptVolume();
  SweptVolume(SweptVolume&&) noexcept;

  // Whether every collision body at configuration q stays inside the swept
  // volume: FCL collision of each body against the complement octree, and
  // each body's bounding box inside the workspace bounds.
  bool BodiesInside(const Eigen::VectorXd& q) const;

  // Whether a workspace point lies in a swept voxel.
  bool Swept(const Eigen::Vector3d& point) const;

  long long swept_voxels() const { return swept_voxels_; }
  long long complement_voxels() const { return complement_voxels_; }
  long long configurations_sampled() const { return sampled_; }
  std::size_t octree_nodes() const;
  long long collision_queries() const { return queries_->load(); }
  Eigen::Vector3d lower() const { return lower_; }
  Eigen::Vector3d upper() const { return upper_; }

 private:
  struct Fcl;
  struct Blocks;
  // The steps of the constructor, in order.
  void SetBounds(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double reach);
  void SweepSamples(const std::vector<Eigen::VectorXd>& samples, double reach, double buffer_m,
                    Reporter& reporter);
  void SweepBody(const CollisionShape& shape, const Eigen::Isometry3d& pose, double reach,
                 const std::shared_ptr<fcl::CollisionGeometryd>& probe, Blocks* blocks);
  void FillEnclosedVoxels();
  void BuildComplementOctree();
  std::size_t VoxelIndex(int x, int y, int z) const;  // x fastest
  Eigen::Vector3d VoxelCentre(int x, int y, int z) const;

  const RobotModel* robot_;
  double resolution_;
  Eigen::Vector3d lower_, upper_;  // workspace bounds (voxel-aligned)
  Eigen::Vector3i dims_;
  std::vector<std::uint8_t> swept_;  // dense voxel grid, x fastest
  long long swept_voxels_ = 0, complement_voxels_ = 0, sampled_ = 0;
  // Counted from several threads; boxed so that the volume stays movable.
  std::unique_ptr<std::atomic<long long>> queries_ = std::make_unique<std::atomic<long long>>(0);
  std::shared_ptr<octomap::OcTree> octree_;
  std::unique_ptr<Fcl> fcl_;
};

// Robot joint index -> trajectory channel: by name, or by position when the
// names differ but the counts agree. Throws InputError otherwise.
std::vector<int> JointChannels(const RobotModel& robot, const Trajectories& trajectories);

struct RobotSafeArea {
  std::vector<std::uint8_t> safe;
  // 1 where the configuration lifted at the cell centre is beyond the joint
  // limits (a cell a demonstration crosses is still unsafe there).
  std::vector<std::uint8_t> beyond_limits;
  nlohmann::json cost = nlohmann::json::object();
  std::string brief;  // "swept 41,230 voxels of 0.02 m over 2,310 configurations; ..."
};

// How the safe-set stage reads the robot model: options.read_roots and
// options.max_mesh_mb.
RobotLoadOptions RobotLoadOptionsOf(const SafeSetOptions& options);

// The robot-model safe cells: a cell is safe when its centre lies in the
// triangulation (`liftable`) and the configuration lifted from it is inside
// the joint limits and keeps every collision body inside the swept volume
// of the demonstrated configurations. Loads trajectories.robot_urdf.
RobotSafeArea RobotSafeCells(const PlanningGrid& grid, const std::vector<std::uint8_t>& liftable,
                             const LiftMap& lift, const Trajectories& trajectories,
                             const SafeSetOptions& options, Reporter& reporter);

// The same with a loaded robot model (tests build their own).
RobotSafeArea RobotSafeCells(const PlanningGrid& grid, const std::vector<std::uint8_t>& liftable,
                             const LiftMap& lift, const Trajectories& trajectories,
                             const RobotModel& robot, const SafeSetOptions& options,
                             Reporter& reporter);

}  // namespace demoplan

#endif  // DEMOPLAN_STAGES_SAFESET_ROBOT_SAFE_AREA_H_
