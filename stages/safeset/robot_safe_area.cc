#include "stages/safeset/robot_safe_area.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <sstream>
#include <unordered_set>

#include <fcl/geometry/octree/octree.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>
#include <octomap/OcTree.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include "common/error.h"
#include "common/format.h"
#include "stages/safeset/safeset.h"

namespace demoplan {

namespace {

// Distance from a point (in the body's own frame) to a primitive body,
// negative or zero inside. NaN for geometry without a closed form.
double PrimitiveDistance(const fcl::CollisionGeometryd& g, const Eigen::Vector3d& p) {
  switch (g.getNodeType()) {
    case fcl::GEOM_SPHERE:
      return p.norm() - static_cast<const fcl::Sphered&>(g).radius;
    case fcl::GEOM_BOX: {
      const Eigen::Vector3d half = 0.5 * static_cast<const fcl::Boxd&>(g).side;
      const Eigen::Vector3d q = p.cwiseAbs() - half;
      return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
    }
    case fcl::GEOM_CAPSULE: {
      const auto& c = static_cast<const fcl::Capsuled&>(g);
      const double z = std::clamp(p.z(), -0.5 * c.lz, 0.5 * c.lz);
      return (p - Eigen::Vector3d(0, 0, z)).norm() - c.radius;
    }
    case fcl::GEOM_CYLINDER: {
      const auto& c = static_cast<const fcl::Cylinderd&>(g);
      const double radial = std::hypot(p.x(), p.y()) - c.radius;
      const double axial = std::abs(p.z()) - 0.5 * c.lz;
      return std::hypot(std::max(radial, 0.0), std::max(axial, 0.0)) +
             std::min(std::max(radial, axial), 0.0);
    }
    default:
      return std::numeric_limits<double>::quiet_NaN();
  }
}

// The body's world-frame bounding box.
void WorldBox(const fcl::CollisionGeometryd& g, const Eigen::Isometry3d& pose, Eigen::Vector3d* lo,
              Eigen::Vector3d* hi) {
  const Eigen::Vector3d centre = pose * g.aabb_local.center();
  const Eigen::Vector3d half = 0.5 * (g.aabb_local.max_ - g.aabb_local.min_);
  const Eigen::Vector3d reach = pose.linear().cwiseAbs() * half;
  *lo = centre - reach;
  *hi = centre + reach;
}

// The rotation angle between two orientations, rad.
double Angle(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  const double c = std::clamp(0.5 * ((a.transpose() * b).trace() - 1.0), -1.0, 1.0);
  return std::acos(c);
}

// How far any collision body moved between two sets of body poses: its
// box centre's distance plus its radius times the rotation angle.
double BodyTravel(const std::vector<CollisionShape>& shapes, const std::vector<Eigen::Isometry3d>& a,
                  const std::vector<Eigen::Isometry3d>& b) {
  double moved = 0.0;
  for (std::size_t s = 0; s < shapes.size(); ++s) {
    const auto& g = *shapes[s].geometry;
    moved = std::max(moved, (a[s] * g.aabb_local.center() - b[s] * g.aabb_local.center()).norm() +
                                g.aabb_radius * Angle(a[s].linear(), b[s].linear()));
  }
  return moved;
}

// Dense samples: consecutive configurations interpolated so that no body
// moves more than one voxel between samples. A configuration whose bodies
// moved less than half a voxel since the last one kept (at rest, or
// barely moving) sweeps nothing new and is skipped.
std::vector<Eigen::VectorXd> DenseSamples(const RobotModel& robot, const Eigen::MatrixXd& demo,
                                          double resolution_m) {
  std::vector<Eigen::VectorXd> out;
  std::vector<Eigen::Isometry3d> kept_poses;
  Eigen::VectorXd kept;
  for (Eigen::Index i = 0; i < demo.rows(); ++i) {
    const Eigen::VectorXd q = demo.row(i).transpose();
    const auto poses = robot.CollisionPoses(robot.LinkPoses(q));
    const bool last = i + 1 == demo.rows();
    if (i > 0) {
      const double moved = BodyTravel(robot.collision_shapes(), poses, kept_poses);
      if (moved < 0.5 * resolution_m && !last) continue;
      const int steps = static_cast<int>(std::ceil(moved / resolution_m));
      for (int k = 1; k < steps; ++k) {
        out.push_back(kept + (q - kept) * (static_cast<double>(k) / steps));
      }
    }
    out.push_back(q);
    kept = q;
    kept_poses = poses;
  }
  return out;
}

// Each demonstration's samples depend on it alone: found side by side,
// joined in demonstration order.
std::vector<Eigen::VectorXd> DenseSamples(const RobotModel& robot, const std::vector<Eigen::MatrixXd>& demonstrations,
                                          double resolution_m) {
  std::vector<std::vector<Eigen::VectorXd>> per_demo(demonstrations.size());
  tbb::parallel_for(std::size_t{0}, demonstrations.size(), [&](std::size_t d) {
    per_demo[d] = DenseSamples(robot, demonstrations[d], resolution_m);
  });
  std::vector<Eigen::VectorXd> samples;
  for (auto& demo : per_demo) {
    for (auto& q : demo) samples.push_back(std::move(q));
    std::vector<Eigen::VectorXd>().swap(demo);
  }
  return samples;
}

struct Box {
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi = Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity());
};

// The world-frame box around every body at every sample.
Box BodiesBox(const RobotModel& robot, const std::vector<Eigen::VectorXd>& samples) {
  const auto& shapes = robot.collision_shapes();
  return tbb::parallel_reduce(
      tbb::blocked_range<std::size_t>(0, samples.size(), 256), Box(),
      [&](const tbb::blocked_range<std::size_t>& r, Box b) {
        for (std::size_t k = r.begin(); k != r.end(); ++k) {
          const auto poses = robot.CollisionPoses(robot.LinkPoses(samples[k]));
          for (std::size_t s = 0; s < shapes.size(); ++s) {
            Eigen::Vector3d a, c;
            WorldBox(*shapes[s].geometry, poses[s], &a, &c);
            b.lo = b.lo.cwiseMin(a);
            b.hi = b.hi.cwiseMax(c);
          }
        }
        return b;
      },
      [](Box a, const Box& b) {
        a.lo = a.lo.cwiseMin(b.lo);
        a.hi = a.hi.cwiseMax(b.hi);
        return a;
      });
}

// A body at a pose within a small bucket of one already swept sweeps
// nothing the buffer does not cover: buckets of buffer / (2 sqrt 3) in
// position and in rotation (times the body's radius) keep the body within
// the buffer of the swept pose. Links near the base take few distinct
// poses over many demonstrations.
std::uint64_t PoseBucket(const fcl::CollisionGeometryd& g, std::size_t shape, const Eigen::Isometry3d& pose,
                         double bucket) {
  const Eigen::Vector3d centre = pose * g.aabb_local.center();
  const Eigen::AngleAxisd turn(pose.linear());
  const Eigen::Vector3d rotation = turn.angle() * turn.axis() * std::max(g.aabb_radius, 1e-9);
  std::uint64_t key = 1469598103934665603ULL ^ shape;
  for (int i = 0; i < 3; ++i) {
    for (const double v : {centre[i], rotation[i]}) {
      key = (key ^ static_cast<std::uint64_t>(std::llround(v / bucket))) * 1099511628211ULL;
    }
  }
  return key;
}

// Per (sample, body), sample-major: 1 where it is the first of its pose
// bucket in sample order (every one where bucket is 0). The buckets are
// found side by side, the firsts in order, so that the poses swept (and so
// the voxels) do not depend on thread timing.
std::vector<std::uint8_t> FirstOfBuckets(const RobotModel& robot, const std::vector<Eigen::VectorXd>& samples,
                                         double bucket) {
  const auto& shapes = robot.collision_shapes();
  const std::size_t bodies = shapes.size();
  std::vector<std::uint8_t> first(samples.size() * bodies, 1);
  if (!(bucket > 0.0)) return first;
  std::vector<std::uint64_t> keys(samples.size() * bodies);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, samples.size(), 256),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t k = r.begin(); k != r.end(); ++k) {
                        const auto poses = robot.CollisionPoses(robot.LinkPoses(samples[k]));
                        for (std::size_t s = 0; s < bodies; ++s) {
                          keys[k * bodies + s] = PoseBucket(*shapes[s].geometry, s, poses[s], bucket);
                        }
                      }
                    });
  std::unordered_set<std::uint64_t> seen;
  seen.reserve(keys.size() / 4);
  for (std::size_t i = 0; i < keys.size(); ++i) first[i] = seen.insert(keys[i]).second ? 1 : 0;
  return first;
}

}  // namespace

struct SweptVolume::Fcl {
  std::shared_ptr<fcl::OcTreed> tree;
  std::unique_ptr<fcl::CollisionObjectd> tree_object;
};

// The voxel grid in blocks of kBlock^3 voxels, with the count of swept
// voxels of each, so that a sweep skips blocks already swept through
// (with many overlapping demonstrations most are).
struct SweptVolume::Blocks {
  static constexpr int kBlock = 4;
  Eigen::Vector3i dims;  // of the voxel grid
  Eigen::Vector3i blocks;
  std::vector<std::uint16_t> swept;

  explicit Blocks(const Eigen::Vector3i& voxel_dims)
      : dims(voxel_dims),
        blocks((voxel_dims.array() + kBlock - 1) / kBlock),
        swept(static_cast<std::size_t>(blocks.x()) * blocks.y() * blocks.z(), 0) {}
  std::size_t Index(int bx, int by, int bz) const {
    return (static_cast<std::size_t>(bz) * blocks.y() + by) * blocks.x() + bx;
  }
  std::uint16_t Size(int bx, int by, int bz) const {
    return static_cast<std::uint16_t>(std::min(kBlock, dims.x() - bx * kBlock) *
                                      std::min(kBlock, dims.y() - by * kBlock) *
                                      std::min(kBlock, dims.z() - bz * kBlock));
  }
  bool Full(int bx, int by, int bz) {
    return std::atomic_ref<std::uint16_t>(swept[Index(bx, by, bz)]).load(std::memory_order_relaxed) >=
           Size(bx, by, bz);
  }
};

SweptVolume::~SweptVolume() = default;
SweptVolume::SweptVolume(SweptVolume&&) noexcept = default;

SweptVolume::SweptVolume(const RobotModel& robot,
                         const std::vector<Eigen::MatrixXd>& demonstrations, double resolution_m,
                         double buffer_m, Reporter& reporter)
    : robot_(&robot), resolution_(resolution_m) {
  const auto& shapes = robot.collision_shapes();
  if (shapes.empty()) {
    throw InputError(robot.source(), "the robot model has no collision geometry, so it sweeps no "
                                     "known-free space (use safeset.model = ball)");
  }
  const std::vector<Eigen::VectorXd> samples = DenseSamples(robot, demonstrations, resolution_m);
  sampled_ = static_cast<long long>(samples.size());
  if (samples.empty()) throw InputError("safeset", "no demonstrated configurations to sweep");
  const double reach = buffer_m + 0.5 * std::sqrt(3.0) * resolution_m;
  const Box box = BodiesBox(robot, samples);
  SetBounds(box.lo, box.hi, reach);
  SweepSamples(samples, reach, buffer_m, reporter);
  bool has_mesh = false;
  for (const auto& shape : shapes) {
    has_mesh = has_mesh || std::isnan(PrimitiveDistance(*shape.geometry, Eigen::Vector3d::Zero()));
  }
  // Mesh bodies were swept by their surfaces: their interiors are filled.
  if (has_mesh) FillEnclosedVoxels();
  reporter.Progress(0.3, "building the octree of the unswept workspace");
  BuildComplementOctree();
}

std::size_t SweptVolume::VoxelIndex(int x, int y, int z) const {
  return (static_cast<std::size_t>(z) * dims_.y() + y) * dims_.x() + x;
}

Eigen::Vector3d SweptVolume::VoxelCentre(int x, int y, int z) const {
  return Eigen::Vector3d(lower_ + resolution_ * Eigen::Vector3d(x + 0.5, y + 0.5, z + 0.5));
}

// Workspace bounds: the bodies' box widened by the buffer and two voxels,
// aligned to the octree's voxel grid.
void SweptVolume::SetBounds(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double reach) {
  const Eigen::Vector3d pad = Eigen::Vector3d::Constant(reach + 2.0 * resolution_);
  lower_ = ((lo - pad) / resolution_).array().floor().matrix() * resolution_;
  upper_ = ((hi + pad) / resolution_).array().ceil().matrix() * resolution_;
  dims_ = ((upper_ - lower_) / resolution_).array().round().cast<int>().matrix();
  const double voxels = static_cast<double>(dims_.x()) * dims_.y() * dims_.z();
  if (voxels > 4e8) {
    std::ostringstream text;
    text << "a voxel size of " << resolution_ << " m gives " << dims_.x() << " x " << dims_.y()
         << " x " << dims_.z() << " voxels over the workspace; choose a larger "
         << "safeset.octree_resolution_m";
    throw InputError("safeset.octree_resolution_m", text.str());
  }
  swept_.assign(static_cast<std::size_t>(voxels), 0);
}

void SweptVolume::SweepSamples(const std::vector<Eigen::VectorXd>& samples, double reach, double buffer_m,
                               Reporter& reporter) {
  const auto& shapes = robot_->collision_shapes();
  const std::size_t bodies = shapes.size();
  const std::vector<std::uint8_t> first = FirstOfBuckets(*robot_, samples, buffer_m / (2.0 * std::sqrt(3.0)));
  Blocks blocks(dims_);
  const auto sweep = [&](std::size_t k) {
    const auto poses = robot_->CollisionPoses(robot_->LinkPoses(samples[k]));
    const std::shared_ptr<fcl::CollisionGeometryd> probe = std::make_shared<fcl::Sphered>(reach);
    for (std::size_t s = 0; s < bodies; ++s) {
      if (first[k * bodies + s]) SweepBody(shapes[s], poses[s], reach, probe, &blocks);
    }
  };
  const std::size_t block = 4096;
  for (std::size_t begin = 0; begin < samples.size(); begin += block) {
    if (reporter.Cancelled()) throw Cancelled();
    reporter.Progress(0.05 + 0.25 * begin / samples.size(), "sweeping the robot's collision bodies");
    // Side by side: a voxel is swept when any chosen pose reaches it, and
    // the checks that are skipped (voxel or block already swept) would
    // only have set it again, so the voxels do not depend on the order.
    tbb::parallel_for(begin, std::min(samples.size(), begin + block), sweep);
  }
}

// Sets the voxels within `reach` of one body at `pose`, block by block. A
// voxel only ever turns from 0 to 1 (relaxed atomic stores, which the cell
// checks may read from other threads).
void SweptVolume::SweepBody(const CollisionShape& shape, const Eigen::Isometry3d& pose, double reach,
                            const std::shared_ptr<fcl::CollisionGeometryd>& probe, Blocks* blocks) {
  const auto& g = *shape.geometry;
  const Eigen::Isometry3d inverse = pose.inverse();
  Eigen::Vector3d a, b;
  WorldBox(g, pose, &a, &b);
  a -= Eigen::Vector3d::Constant(reach);
  b += Eigen::Vector3d::Constant(reach);
  const Eigen::Vector3i i0 = ((a - lower_) / resolution_).array().floor().cast<int>().max(0).matrix();
  const Eigen::Vector3i i1 =
      ((b - lower_) / resolution_).array().floor().cast<int>().min(dims_.array() - 1).matrix();
  const bool primitive = !std::isnan(PrimitiveDistance(g, Eigen::Vector3d::Zero()));
  // Meshes: a sphere of the reach at the voxel centre touching the
  // surface (interiors are filled afterwards).
  const fcl::CollisionRequestd request;
  fcl::CollisionObjectd body(shape.geometry, pose);
  const auto reaches = [&](const Eigen::Vector3d& c) {
    if (primitive) return PrimitiveDistance(g, inverse * c) <= reach;
    fcl::Transform3d at = fcl::Transform3d::Identity();
    at.translation() = c;
    fcl::CollisionObjectd sphere(probe, at);
    fcl::CollisionResultd result;
    return fcl::collide(&sphere, &body, request, result) > 0;
  };
  constexpr int kBlock = Blocks::kBlock;
  for (int bz = i0.z() / kBlock; bz <= i1.z() / kBlock; ++bz) {
    for (int by = i0.y() / kBlock; by <= i1.y() / kBlock; ++by) {
      for (int bx = i0.x() / kBlock; bx <= i1.x() / kBlock; ++bx) {
        if (blocks->Full(bx, by, bz)) continue;
        std::atomic_ref<std::uint16_t> block_count(blocks->swept[blocks->Index(bx, by, bz)]);
        const int z1 = std::min(i1.z(), bz * kBlock + kBlock - 1);
        const int y1 = std::min(i1.y(), by * kBlock + kBlock - 1);
        const int x1 = std::min(i1.x(), bx * kBlock + kBlock - 1);
        for (int z = std::max(i0.z(), bz * kBlock); z <= z1; ++z) {
          for (int y = std::max(i0.y(), by * kBlock); y <= y1; ++y) {
            for (int x = std::max(i0.x(), bx * kBlock); x <= x1; ++x) {
              std::atomic_ref<std::uint8_t> voxel(swept_[VoxelIndex(x, y, z)]);
              if (voxel.load(std::memory_order_relaxed)) continue;
              std::uint8_t unswept = 0;
              // Only the thread that sweeps the voxel counts it.
              if (reaches(VoxelCentre(x, y, z)) &&
                  voxel.compare_exchange_strong(unswept, 1, std::memory_order_relaxed)) {
                block_count.fetch_add(1, std::memory_order_relaxed);
              }
            }
          }
        }
      }
    }
  }
}

// Unswept pockets that the workspace boundary cannot reach (a flood fill
// from the boundary over unswept voxels) become swept.
void SweptVolume::FillEnclosedVoxels() {
  std::vector<std::uint8_t> outside(swept_.size(), 0);
  std::vector<std::size_t> stack;
  const auto push = [&](int x, int y, int z) {
    const std::size_t v = VoxelIndex(x, y, z);
    if (!swept_[v] && !outside[v]) {
      outside[v] = 1;
      stack.push_back(v);
    }
  };
  for (int z = 0; z < dims_.z(); ++z) {
    for (int y = 0; y < dims_.y(); ++y) {
      for (int x = 0; x < dims_.x(); ++x) {
        if (x == 0 || y == 0 || z == 0 || x == dims_.x() - 1 || y == dims_.y() - 1 || z == dims_.z() - 1) {
          push(x, y, z);
        }
      }
    }
  }
  while (!stack.empty()) {
    const std::size_t v = stack.back();
    stack.pop_back();
    const int x = static_cast<int>(v % dims_.x());
    const int y = static_cast<int>((v / dims_.x()) % dims_.y());
    const int z = static_cast<int>(v / (static_cast<std::size_t>(dims_.x()) * dims_.y()));
    if (x > 0) push(x - 1, y, z);
    if (x + 1 < dims_.x()) push(x + 1, y, z);
    if (y > 0) push(x, y - 1, z);
    if (y + 1 < dims_.y()) push(x, y + 1, z);
    if (z > 0) push(x, y, z - 1);
    if (z + 1 < dims_.z()) push(x, y, z + 1);
  }
  for (std::size_t v = 0; v < swept_.size(); ++v) {
    if (!outside[v]) swept_[v] = 1;
  }
}

// The unswept voxels as occupied leaves of an octree, and FCL's view of it.
void SweptVolume::BuildComplementOctree() {
  octree_ = std::make_shared<octomap::OcTree>(resolution_);
  for (int z = 0; z < dims_.z(); ++z) {
    for (int y = 0; y < dims_.y(); ++y) {
      for (int x = 0; x < dims_.x(); ++x) {
        if (swept_[VoxelIndex(x, y, z)]) {
          ++swept_voxels_;
          continue;
        }
        ++complement_voxels_;
        const Eigen::Vector3d c = VoxelCentre(x, y, z);
        octree_->updateNode(octomap::point3d(c.x(), c.y(), c.z()), true, true);
      }
    }
  }
  octree_->updateInnerOccupancy();
  octree_->prune();
  fcl_ = std::make_unique<Fcl>();
  fcl_->tree = std::make_shared<fcl::OcTreed>(std::static_pointer_cast<const octomap::OcTree>(octree_));
  fcl_->tree_object = std::make_unique<fcl::CollisionObjectd>(fcl_->tree);
  fcl_->tree_object->computeAABB();
}

std::size_t SweptVolume::octree_nodes() const { return octree_->size(); }

bool SweptVolume::Swept(const Eigen::Vector3d& point) const {
  const Eigen::Vector3d v = (point - lower_) / resolution_;
  if ((v.array() < 0).any()) return false;
  const Eigen::Vector3i i = v.array().floor().cast<int>().matrix();
  if ((i.array() >= dims_.array()).any()) return false;
  return swept_[(static_cast<std::size_t>(i.z()) * dims_.y() + i.y()) * dims_.x() + i.x()] != 0;
}

bool SweptVolume::BodiesInside(const Eigen::VectorXd& q) const {
  const auto& shapes = robot_->collision_shapes();
  const auto poses = robot_->CollisionPoses(robot_->LinkPoses(q));
  fcl::CollisionRequestd request;
  for (std::size_t s = 0; s < shapes.size(); ++s) {
    Eigen::Vector3d a, b;
    WorldBox(*shapes[s].geometry, poses[s], &a, &b);
    // Beyond the workspace bounds nothing is known to be free.
    if ((a.array() < lower_.array()).any() || (b.array() > upper_.array()).any()) return false;
    fcl::CollisionObjectd body(shapes[s].geometry, poses[s]);
    fcl::CollisionResultd result;
    queries_->fetch_add(1, std::memory_order_relaxed);
    if (fcl::collide(&body, fcl_->tree_object.get(), request, result) > 0) return false;
  }
  return true;
}

std::vector<int> JointChannels(const RobotModel& robot, const Trajectories& trajectories) {
  std::vector<int> channel(robot.dof(), -1);
  bool by_name = true;
  for (int j = 0; j < robot.dof(); ++j) {
    const auto& names = trajectories.channel_names;
    const auto it = std::find(names.begin(), names.end(), robot.joint_names()[j]);
    if (it == names.end()) {
      by_name = false;
      break;
    }
    channel[j] = static_cast<int>(it - names.begin());
  }
  if (by_name) return channel;
  if (trajectories.channels() == robot.dof()) {
    for (int j = 0; j < robot.dof(); ++j) channel[j] = j;
    return channel;
  }
  throw InputError(robot.source(), "the robot has " + std::to_string(robot.dof()) +
                                       " joints and the dataset " +
                                       std::to_string(trajectories.channels()) +
                                       " channels, and not every joint name is a channel name");
}

RobotLoadOptions RobotLoadOptionsOf(const SafeSetOptions& options) {
  RobotLoadOptions load;
  load.roots = options.read_roots;
  load.max_mesh_bytes = static_cast<std::uint64_t>(options.max_mesh_mb) << 20;
  load.mesh_limit_name = "safeset.max_mesh_mb = " + std::to_string(options.max_mesh_mb);
  return load;
}

RobotSafeArea RobotSafeCells(const PlanningGrid& grid, const std::vector<std::uint8_t>& liftable,
                             const LiftMap& lift, const Trajectories& trajectories,
                             const SafeSetOptions& options, Reporter& reporter) {
  const RobotModel robot = RobotModel::Load(trajectories.robot_urdf, RobotLoadOptionsOf(options));
  return RobotSafeCells(grid, liftable, lift, trajectories, robot, options, reporter);
}

namespace {

// Each demonstration's configurations in the robot's joint order.
std::vector<Eigen::MatrixXd> RobotDemonstrations(const Trajectories& trajectories, const RobotModel& robot,
                                                 const std::vector<int>& channel) {
  std::vector<Eigen::MatrixXd> demos;
  for (const auto& session : trajectories.sessions) {
    Eigen::MatrixXd q(session.q.rows(), robot.dof());
    for (Eigen::Index i = 0; i < session.q.rows(); ++i) {
      for (int j = 0; j < robot.dof(); ++j) q(i, j) = session.q(i, channel[j]);
    }
    demos.push_back(std::move(q));
  }
  return demos;
}

// Per cell: 0 outside, 1 safe, 2 beyond the joint limits, 3 leaving the
// swept volume. The configuration checked is the branch lift at the
// centre by local linear regression over its planning-space neighbours.
std::vector<std::uint8_t> CellVerdicts(const PlanningGrid& grid, const std::vector<std::uint8_t>& liftable,
                                       const LiftMap& lift, const RobotModel& robot, const std::vector<int>& channel,
                                       const SweptVolume& volume, const SafeSetOptions& options, Reporter& reporter) {
  std::vector<std::uint8_t> verdict(grid.cells(), 0);
  const int chunk = 4096;
  for (int begin = 0; begin < grid.cells(); begin += chunk) {
    if (reporter.Cancelled()) throw Cancelled();
    reporter.Progress(0.35 + 0.65 * begin / grid.cells(), "checking lifted configurations");
    const int end = std::min(grid.cells(), begin + chunk);
    tbb::parallel_for(begin, end, [&](int c) {
      if (!liftable[c]) return;
      const Eigen::VectorXd values = lift.LiftLocally(grid.Centre(c));
      Eigen::VectorXd q(robot.dof());
      for (int j = 0; j < robot.dof(); ++j) q[j] = values[channel[j]];
      if (!robot.WithinLimits(q, options.joint_limit_tolerance)) {
        verdict[c] = 2;
      } else {
        verdict[c] = volume.BodiesInside(q) ? 1 : 3;
      }
    });
  }
  return verdict;
}

// The cells rejected for each reason, and those checked.
struct Rejections {
  long long outside = 0, beyond_limits = 0, collides = 0, checked = 0;
};

Rejections TallyVerdicts(const std::vector<std::uint8_t>& verdict, const std::vector<std::uint8_t>& liftable,
                         RobotSafeArea* area) {
  const std::size_t cells = verdict.size();
  Rejections r;
  area->safe.assign(cells, 0);
  area->beyond_limits.assign(cells, 0);
  for (std::size_t c = 0; c < cells; ++c) {
    area->beyond_limits[c] = verdict[c] == 2;
    if (!liftable[c]) {
      ++r.outside;
      continue;
    }
    ++r.checked;
    r.beyond_limits += verdict[c] == 2;
    r.collides += verdict[c] == 3;
    area->safe[c] = verdict[c] == 1;
  }
  return r;
}

// "swept 41,230 voxels of 0.02 m over 2,310 configurations; rejected ..."
std::string RobotBrief(const SweptVolume& volume, const Rejections& r, const SafeSetOptions& options) {
  std::ostringstream brief;
  brief << "swept " << WithThousands(volume.swept_voxels()) << " voxels of " << options.octree_resolution_m
        << " m over " << WithThousands(volume.configurations_sampled()) << " configurations; rejected "
        << WithThousands(r.outside) << " outside the triangulation, " << WithThousands(r.beyond_limits)
        << " beyond joint limits, " << WithThousands(r.collides) << " leaving the swept volume ("
        << WithThousands(volume.collision_queries()) << " collision queries)";
  return brief.str();
}

}  // namespace

RobotSafeArea RobotSafeCells(const PlanningGrid& grid, const std::vector<std::uint8_t>& liftable,
                             const LiftMap& lift, const Trajectories& trajectories,
                             const RobotModel& robot, const SafeSetOptions& options,
                             Reporter& reporter) {
  const auto t0 = std::chrono::steady_clock::now();
  const std::vector<int> channel = JointChannels(robot, trajectories);
  const std::vector<Eigen::MatrixXd> demos = RobotDemonstrations(trajectories, robot, channel);
  reporter.Progress(0.05, "sweeping the robot's collision bodies");
  const SweptVolume volume(robot, demos, options.octree_resolution_m, options.buffer_m, reporter);
  const double sweep_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  const std::vector<std::uint8_t> verdict =
      CellVerdicts(grid, liftable, lift, robot, channel, volume, options, reporter);
  RobotSafeArea area;
  const Rejections r = TallyVerdicts(verdict, liftable, &area);
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // Timings go to the run output and record, not into the artifact: its
  // content must depend on its inputs alone.
  std::ostringstream timing;
  timing << "swept volume in " << Significant(sweep_seconds, 3) << " s, cell checks in "
         << Significant(seconds - sweep_seconds, 3) << " s";
  reporter.Info(timing.str());
  area.cost = {{"configurations_swept", volume.configurations_sampled()},
               {"voxel_m", options.octree_resolution_m},
               {"buffer_m", options.buffer_m},
               {"swept_voxels", volume.swept_voxels()},
               {"unswept_voxels", volume.complement_voxels()},
               {"octree_nodes", volume.octree_nodes()},
               {"cells_checked", r.checked},
               {"collision_queries", volume.collision_queries()},
               {"rejected_outside_triangulation", r.outside},
               {"rejected_joint_limits", r.beyond_limits},
               {"rejected_leaves_swept_volume", r.collides}};
  area.brief = RobotBrief(volume, r, options);
  return area;
}

}  // namespace demoplan
