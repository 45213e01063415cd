#ifndef DEMOPLAN_ROBOT_ROBOT_MODEL_H_
#define DEMOPLAN_ROBOT_ROBOT_MODEL_H_

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <fcl/geometry/collision_geometry.h>

namespace demoplan {

enum class JointType { kRevolute, kContinuous, kPrismatic, kFixed };

// One joint of the URDF tree, with what forward kinematics needs.
struct RobotJoint {
  std::string name;
  JointType type = JointType::kFixed;
  int parent_link = -1;  // index into RobotModel::link_names()
  int child_link = -1;
  Eigen::Isometry3d parent_from_joint = Eigen::Isometry3d::Identity();  // <origin>
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  // unit, in the joint frame
  // Index of the configuration entry that drives this joint, -1 for fixed
  // joints. A mimic joint follows its master's entry:
  // value = mimic_multiplier * q[dof_index] + mimic_offset.
  int dof_index = -1;
  bool mimic = false;
  double mimic_multiplier = 1.0;
  double mimic_offset = 0.0;
};

// One collision body of a link, as an FCL object with its pose in the
// link's frame. Meshes are FCL BVH models (OBBRSS) built from the file's
// triangles (STL, or anything assimp reads).
struct CollisionShape {
  int link = -1;  // index into RobotModel::link_names()
  std::shared_ptr<fcl::CollisionGeometryd> geometry;
  Eigen::Isometry3d link_from_shape = Eigen::Isometry3d::Identity();
  // "sphere r=0.06", "cylinder r=0.05 l=0.30", "mesh meshes/link1.stl (1,234 triangles)".
  std::string description;
};

// How a robot model is read.
struct RobotLoadOptions {
  // Folders the URDF and its meshes must resolve inside (after following
  // symbolic links); empty: anywhere (for models the program itself names).
  std::vector<std::string> roots;
  // false: the kinematic tree and limits only; collision meshes are not
  // opened.
  bool collision = true;
  // The largest URDF and the largest collision mesh file read, bytes.
  std::uint64_t max_file_bytes = std::uint64_t{64} << 20;
  std::uint64_t max_mesh_bytes = std::uint64_t{25} << 20;
  // Named in the message when a mesh is larger ("safeset.max_mesh_mb = 25").
  std::string mesh_limit_name = "the largest mesh demoplan reads (25 MB)";
};

// The folders a dataset's robot model and meshes may be read from: the
// project's own datasets/robots, the dataset folder's parent (the embedded
// datasets name ../robots/...) and the folders the user allowed
// (`--allow-read`).
std::vector<std::string> RobotModelRoots(const std::string& dataset_dir,
                                         const std::vector<std::string>& allow_read);

// A robot model read from a URDF: its kinematic tree (revolute, continuous,
// prismatic and fixed joints; mimic joints follow their master), joint
// limits, forward kinematics and collision geometry.
//
//   RobotModel wam = RobotModel::Load("datasets/robots/wam7/wam7.urdf");
//   std::vector<Eigen::Isometry3d> world_from_link = wam.LinkPoses(q);
//
// The configuration q holds one entry per actuated (non-fixed, non-mimic)
// joint, in chain order: a depth-first walk from the root link, so a serial
// arm's joints come base to tip.
class RobotModel {
 public:
  // Throws InputError naming the file for an unreadable or invalid URDF and
  // for a collision mesh that is missing or unreadable. Visual geometry is
  // not loaded; visual meshes that are absent are listed in warnings().
  static RobotModel Load(const std::string& urdf_path, const RobotLoadOptions& options = {});
  // The same from URDF text; relative mesh paths resolve against base_dir.
  // `source` names the text in error messages.
  static RobotModel FromString(const std::string& urdf_xml, const std::string& base_dir,
                               const std::string& source = "<urdf>",
                               const RobotLoadOptions& options = {});
  // The files Load(urdf_path, options) reads: the URDF and, with
  // options.collision, every collision mesh, resolved and checked against
  // options.roots. For cache keys.
  static std::vector<std::string> ReferencedFiles(const std::string& urdf_path,
                                                  const RobotLoadOptions& options = {});

  const std::string& name() const { return name_; }
  const std::string& source() const { return source_; }

  // Actuated joints, in chain order.
  int dof() const { return static_cast<int>(joint_names_.size()); }
  const std::vector<std::string>& joint_names() const { return joint_names_; }
  // Position limits (rad or m; -inf/+inf for continuous joints) and velocity
  // limits (rad/s or m/s; +inf where the URDF gives none), per actuated joint.
  const Eigen::VectorXd& lower() const { return lower_; }
  const Eigen::VectorXd& upper() const { return upper_; }
  const Eigen::VectorXd& velocity_limit() const { return velocity_limit_; }
  // Index of an actuated joint by name, -1 when there is none.
  int JointIndex(const std::string& name) const;
  // True when every entry lies within its limits widened by tolerance.
  bool WithinLimits(const Eigen::VectorXd& q, double tolerance = 0.0) const;

  // Links in tree order (root first; every link after its parent).
  const std::vector<std::string>& link_names() const { return link_names_; }
  int LinkIndex(const std::string& name) const;  // -1 when there is none
  const std::vector<RobotJoint>& joints() const { return joints_; }

  // world_from_link for every link (indexed like link_names()); the root
  // link is at the world origin. q.size() must equal dof().
  std::vector<Eigen::Isometry3d> LinkPoses(const Eigen::VectorXd& q) const;
  Eigen::Isometry3d LinkPose(const Eigen::VectorXd& q, int link) const;

  // The geometric Jacobian (6 x dof: linear velocity rows first, then
  // angular, both in world coordinates) of the point `point_in_link` fixed
  // to `link`.
  Eigen::MatrixXd Jacobian(const Eigen::VectorXd& q, int link,
                           const Eigen::Vector3d& point_in_link = Eigen::Vector3d::Zero()) const;

  // Every collision body of every link.
  const std::vector<CollisionShape>& collision_shapes() const { return collision_shapes_; }
  // world_from_shape for every collision body, given the link poses.
  std::vector<Eigen::Isometry3d> CollisionPoses(
      const std::vector<Eigen::Isometry3d>& world_from_link) const;

  // What loading skipped (absent visual meshes, ignored elements).
  const std::vector<std::string>& warnings() const { return warnings_; }

 private:
  std::string name_;
  std::string source_;
  std::vector<std::string> joint_names_;
  Eigen::VectorXd lower_, upper_, velocity_limit_;
  std::vector<std::string> link_names_;
  std::vector<int> parent_joint_;  // per link: index into joints_, -1 for the root
  std::vector<RobotJoint> joints_;  // in tree order
  std::vector<CollisionShape> collision_shapes_;
  std::vector<std::string> warnings_;
};

}  // namespace demoplan

#endif  // DEMOPLAN_ROBOT_ROBOT_MODEL_H_
