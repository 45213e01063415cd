#include "robot/robot_model.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/math/bv/OBBRSS.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/error.h"

namespace demoplan {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::Property;
using ::testing::Throws;
using ::testing::ThrowsMessage;

const std::string kSource = DEMOPLAN_SOURCE_DIR;
const std::string kWam = kSource + "/datasets/robots/wam7/wam7.urdf";
const std::string kPanda = kSource + "/datasets/robots/panda/panda.urdf";
const std::string kIiwa = kSource + "/datasets/robots/iiwa14/iiwa14.urdf";
constexpr double kPi = 3.14159265358979323846;

Eigen::Vector3d ToolPosition(const RobotModel& model, const Eigen::VectorXd& q,
                             const std::string& link) {
  return model.LinkPose(q, model.LinkIndex(link)).translation();
}

// One row of a Denavit-Hartenberg table. In the standard convention row i
// holds (a_i, alpha_i, d_i); in the modified (Craig) one it holds
// (a_(i-1), alpha_(i-1), d_i), as Franka publishes it.
struct DhRow {
  double a, alpha, d;
};

Eigen::Matrix4d RotX(double angle) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.block<3, 3>(0, 0) = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitX()).toRotationMatrix();
  return m;
}

Eigen::Matrix4d RotZ(double angle) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.block<3, 3>(0, 0) = Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return m;
}

Eigen::Matrix4d Shift(double x, double y, double z) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.block<3, 1>(0, 3) = Eigen::Vector3d(x, y, z);
  return m;
}

enum class Dh { kStandard, kModified };

// The frames T_0 = base, T_1, ..., T_n of a DH chain at joint angles q, with
// T_i = T_(i-1) A_i; rows past q.size() (a flange) have theta = 0.
//   standard: A_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i)
//   modified: A_i = Rx(alpha_(i-1)) Tx(a_(i-1)) Rz(theta_i) Tz(d_i)
// Along the way `path` (when given) collects the chain's skeleton: each
// frame's origin and the corner between two, the segments on which the
// arm's links lie.
std::vector<Eigen::Matrix4d> DhFrames(const std::vector<DhRow>& rows, Dh convention,
                                      const Eigen::VectorXd& q,
                                      const Eigen::Matrix4d& base = Eigen::Matrix4d::Identity(),
                                      std::vector<Eigen::Vector3d>* path = nullptr) {
  std::vector<Eigen::Matrix4d> frames = {base};
  if (path) path->push_back(base.block<3, 1>(0, 3));
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const DhRow& r = rows[i];
    const double theta = i < static_cast<std::size_t>(q.size()) ? q[i] : 0.0;
    const Eigen::Matrix4d& t = frames.back();
    Eigen::Matrix4d corner;
    if (convention == Dh::kStandard) {
      corner = t * RotZ(theta) * Shift(0, 0, r.d);
      frames.push_back(corner * Shift(r.a, 0, 0) * RotX(r.alpha));
    } else {
      corner = t * RotX(r.alpha) * Shift(r.a, 0, 0);
      frames.push_back(corner * RotZ(theta) * Shift(0, 0, r.d));
    }
    if (path) {
      path->push_back(corner.block<3, 1>(0, 3));
      path->push_back(frames.back().block<3, 1>(0, 3));
    }
  }
  return frames;
}

// Barrett's table for the WAM; its shoulder is 0.346 m above the base.
const std::vector<DhRow> kWamDh = {{0, -kPi / 2, 0},     {0, kPi / 2, 0}, {0.045, -kPi / 2, 0.55},
                                   {-0.045, kPi / 2, 0}, {0, -kPi / 2, 0.3}, {0, kPi / 2, 0},
                                   {0, 0, 0.06}};

Eigen::Matrix4d DhWam(const Eigen::VectorXd& q) {
  return DhFrames(kWamDh, Dh::kStandard, q, Shift(0, 0, 0.346)).back();
}

TEST(RobotModel, WamHasSevenJointsWithPublishedLimits) {
  const RobotModel wam = RobotModel::Load(kWam);
  ASSERT_EQ(wam.dof(), 7);
  EXPECT_EQ(wam.joint_names().front(), "wam_j1");
  EXPECT_EQ(wam.joint_names().back(), "wam_j7");
  EXPECT_DOUBLE_EQ(wam.lower()[3], -0.9);
  EXPECT_DOUBLE_EQ(wam.upper()[3], 3.1);
  EXPECT_DOUBLE_EQ(wam.lower()[4], -4.76);
  EXPECT_DOUBLE_EQ(wam.upper()[0], 2.6);
  EXPECT_TRUE(wam.WithinLimits(Eigen::VectorXd::Zero(7)));
  Eigen::VectorXd beyond = Eigen::VectorXd::Zero(7);
  beyond[3] = 3.2;
  EXPECT_FALSE(wam.WithinLimits(beyond));
  EXPECT_TRUE(wam.WithinLimits(beyond, 0.2));
}

TEST(RobotModel, WamStandsStraightUpAtZero) {
  const RobotModel wam = RobotModel::Load(kWam);
  const Eigen::Vector3d tool = ToolPosition(wam, Eigen::VectorXd::Zero(7), "wam_tool");
  // Shoulder height 0.346 + upper arm 0.55 + forearm 0.3 + flange 0.06.
  EXPECT_NEAR(tool.x(), 0.0, 1e-12);
  EXPECT_NEAR(tool.y(), 0.0, 1e-12);
  EXPECT_NEAR(tool.z(), 1.256, 1e-12);
}

TEST(RobotModel, WamElbowAtRightAngleReachesForward) {
  const RobotModel wam = RobotModel::Load(kWam);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(7);
  q[3] = kPi / 2;
  // Elbow axis is world +y at 0.045 in front of the shoulder axis; the
  // forearm then points along +x from 0.045 above the elbow.
  const Eigen::Vector3d wrist = ToolPosition(wam, q, "wam_link6");
  EXPECT_NEAR(wrist.x(), 0.345, 1e-12);
  EXPECT_NEAR(wrist.z(), 0.941, 1e-12);
  const Eigen::Vector3d tool = ToolPosition(wam, q, "wam_tool");
  EXPECT_NEAR(tool.x(), 0.405, 1e-12);
  EXPECT_NEAR(tool.y(), 0.0, 1e-12);
  EXPECT_NEAR(tool.z(), 0.941, 1e-12);
}

TEST(RobotModel, WamPosesMatchTheDenavitHartenbergProduct) {
  const RobotModel wam = RobotModel::Load(kWam);
  const int tool = wam.LinkIndex("wam_tool");
  std::srand(7);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::VectorXd q(7);
    for (int i = 0; i < 7; ++i) {
      const double u = std::rand() / static_cast<double>(RAND_MAX);
      q[i] = wam.lower()[i] + u * (wam.upper()[i] - wam.lower()[i]);
    }
    const Eigen::Matrix4d expected = DhWam(q);
    const Eigen::Matrix4d actual = wam.LinkPose(q, tool).matrix();
    EXPECT_LT((expected - actual).cwiseAbs().maxCoeff(), 1e-12) << "trial " << trial;
  }
}

TEST(RobotModel, JacobianMatchesFiniteDifferences) {
  const RobotModel wam = RobotModel::Load(kWam);
  const int tool = wam.LinkIndex("wam_tool");
  Eigen::VectorXd q(7);
  q << 0.3, -0.4, 0.2, 1.2, -0.5, 0.6, 0.1;
  const Eigen::Vector3d point(0, 0, 0.1);
  const Eigen::MatrixXd jacobian = wam.Jacobian(q, tool, point);
  const double h = 1e-6;
  for (int i = 0; i < 7; ++i) {
    Eigen::VectorXd plus = q, minus = q;
    plus[i] += h;
    minus[i] -= h;
    const Eigen::Vector3d dp =
        (wam.LinkPose(plus, tool) * point - wam.LinkPose(minus, tool) * point) / (2 * h);
    EXPECT_LT((dp - jacobian.block<3, 1>(0, i)).norm(), 1e-6) << "joint " << i;
    const Eigen::Matrix3d dr = (wam.LinkPose(plus, tool).linear() -
                                wam.LinkPose(minus, tool).linear()) /
                               (2 * h) * wam.LinkPose(q, tool).linear().transpose();
    const Eigen::Vector3d omega(dr(2, 1), dr(0, 2), dr(1, 0));
    EXPECT_LT((omega - jacobian.block<3, 1>(3, i)).norm(), 1e-6) << "joint " << i;
  }
}

TEST(RobotModel, WamCollisionGeometryIsPrimitives) {
  const RobotModel wam = RobotModel::Load(kWam);
  ASSERT_GE(wam.collision_shapes().size(), 8u);
  int capsules = 0;
  for (const auto& shape : wam.collision_shapes()) {
    ASSERT_NE(shape.geometry, nullptr);
    EXPECT_NE(shape.geometry->getNodeType(), fcl::BV_OBBRSS);
    if (shape.geometry->getNodeType() == fcl::GEOM_CAPSULE) ++capsules;
  }
  EXPECT_EQ(capsules, 2);
  // The forearm capsule follows the forearm: at the elbow bent forward its
  // centre lies 0.15 m in front of the elbow.
  Eigen::VectorXd q = Eigen::VectorXd::Zero(7);
  q[3] = kPi / 2;
  const auto poses = wam.CollisionPoses(wam.LinkPoses(q));
  bool found = false;
  for (std::size_t s = 0; s < poses.size(); ++s) {
    if (wam.collision_shapes()[s].description.rfind("capsule r=0.050", 0) == 0) {
      EXPECT_LT((poses[s].translation() - Eigen::Vector3d(0.195, 0, 0.941)).norm(), 1e-12);
      // Its axis is the forearm's, world +x.
      EXPECT_NEAR(std::abs(poses[s].linear().col(2).x()), 1.0, 1e-12);
      found = true;
    }
  }
  EXPECT_TRUE(found);
}

// --- The Panda and the iiwa 14 against their manufacturers' published
// tables (datasets/robots/README.md names the sources).

// Franka's modified-DH table: the arm's seven rows and the flange.
const std::vector<DhRow> kPandaDh = {{0, 0, 0.333},         {0, -kPi / 2, 0},
                                     {0, kPi / 2, 0.316},    {0.0825, kPi / 2, 0},
                                     {-0.0825, -kPi / 2, 0.384}, {0, kPi / 2, 0},
                                     {0.088, kPi / 2, 0},    {0, 0, 0.107}};
constexpr double kPandaHandTcp = 0.1034;  // flange to the tool centre point, m

// The iiwa 14 R820's axis distances (0.36, 0.42, 0.40, 0.126 m) as a
// standard DH table.
const std::vector<DhRow> kIiwaDh = {{0, -kPi / 2, 0.36}, {0, kPi / 2, 0}, {0, kPi / 2, 0.42},
                                    {0, -kPi / 2, 0},    {0, -kPi / 2, 0.4}, {0, kPi / 2, 0},
                                    {0, 0, 0.126}};

double Degrees(double deg) { return deg * kPi / 180.0; }

Eigen::VectorXd RandomWithinLimits(const RobotModel& model, std::mt19937& rng) {
  Eigen::VectorXd q(model.dof());
  for (int i = 0; i < model.dof(); ++i) {
    q[i] = std::uniform_real_distribution<double>(model.lower()[i], model.upper()[i])(rng);
  }
  return q;
}

// The zero configuration, then count - 1 drawn within the limits.
std::vector<Eigen::VectorXd> Configurations(const RobotModel& model, int count, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<Eigen::VectorXd> configurations = {Eigen::VectorXd::Zero(model.dof())};
  while (static_cast<int>(configurations.size()) < count) {
    configurations.push_back(RandomWithinLimits(model, rng));
  }
  return configurations;
}

Eigen::VectorXd Vector7(double q1, double q2, double q3, double q4, double q5, double q6,
                        double q7) {
  Eigen::VectorXd q(7);
  q << q1, q2, q3, q4, q5, q6, q7;
  return q;
}

double MaxDifference(const Eigen::Isometry3d& actual, const Eigen::Matrix4d& expected) {
  return (actual.matrix() - expected).cwiseAbs().maxCoeff();
}

TEST(RobotModel, PandaHasFrankasJointsAndLimits) {
  const RobotModel panda = RobotModel::Load(kPanda);
  ASSERT_EQ(panda.dof(), 7);
  const double lower[7] = {-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973};
  const double upper[7] = {2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973};
  const double velocity[7] = {2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61};
  for (int i = 0; i < 7; ++i) {
    EXPECT_EQ(panda.joint_names()[i], "panda_joint" + std::to_string(i + 1));
    EXPECT_DOUBLE_EQ(panda.lower()[i], lower[i]) << i;
    EXPECT_DOUBLE_EQ(panda.upper()[i], upper[i]) << i;
    EXPECT_DOUBLE_EQ(panda.velocity_limit()[i], velocity[i]) << i;
  }
  // The elbow cannot straighten: q4 = 0 lies beyond its upper limit.
  EXPECT_FALSE(panda.WithinLimits(Eigen::VectorXd::Zero(7)));
  EXPECT_TRUE(panda.WithinLimits(Vector7(0, -kPi / 4, 0, -3 * kPi / 4, 0, kPi / 2, kPi / 4)));
  EXPECT_TRUE(panda.warnings().empty());
}

TEST(RobotModel, PandaLinkFramesAreTheModifiedDhFrames) {
  const RobotModel panda = RobotModel::Load(kPanda);
  const int tcp = panda.LinkIndex("panda_hand_tcp");
  ASSERT_GE(tcp, 0);
  for (const Eigen::VectorXd& q : Configurations(panda, 40, 21)) {
    const auto frames = DhFrames(kPandaDh, Dh::kModified, q);
    const auto poses = panda.LinkPoses(q);
    for (int i = 1; i <= 8; ++i) {
      const int link = panda.LinkIndex("panda_link" + std::to_string(i));
      ASSERT_GE(link, 0) << i;
      EXPECT_LT(MaxDifference(poses[link], frames[i]), 1e-12) << "link " << i << " at " << q.transpose();
    }
    // The hand is turned -pi/4 about the flange's z axis.
    const Eigen::Matrix4d expected_tcp = frames[8] * RotZ(-kPi / 4) * Shift(0, 0, kPandaHandTcp);
    EXPECT_LT(MaxDifference(poses[tcp], expected_tcp), 1e-12) << q.transpose();
  }
}

// With q1 = q3 = q5 = q7 = 0 the Panda moves in the xz plane: joint 2 turns
// about +y, joints 4 and 6 about -y. Written out by hand from the table.
Eigen::Vector3d PandaPlanarTcp(double q2, double q4, double q6) {
  const auto along = [](double phi) { return Eigen::Vector3d(std::sin(phi), 0, std::cos(phi)); };
  const auto across = [](double phi) { return Eigen::Vector3d(std::cos(phi), 0, -std::sin(phi)); };
  const double upper_arm = q2, forearm = q2 - q4, hand = q2 - q4 - q6;
  Eigen::Vector3d p(0, 0, 0.333);
  p += 0.316 * along(upper_arm) + 0.0825 * across(upper_arm);  // to the elbow axis
  p += -0.0825 * across(forearm) + 0.384 * along(forearm);     // to the wrist
  p += 0.088 * across(hand) - (0.107 + kPandaHandTcp) * along(hand);
  return p;
}

TEST(RobotModel, PandaPlanarPosesMatchAHandComputation) {
  const RobotModel panda = RobotModel::Load(kPanda);
  const int tcp = panda.LinkIndex("panda_hand_tcp");
  // All zero: the flange hangs 0.088 m in front of the column, 0.926 m up.
  EXPECT_LT((panda.LinkPose(Eigen::VectorXd::Zero(7), tcp).translation() -
             Eigen::Vector3d(0.088, 0, 0.926 - kPandaHandTcp))
                .norm(),
            1e-12);
  // Franka's "ready" posture puts the tool centre point at (0.30689, 0, 0.48689).
  const Eigen::VectorXd ready = Vector7(0, -kPi / 4, 0, -3 * kPi / 4, 0, kPi / 2, kPi / 4);
  const Eigen::Vector3d at_ready = panda.LinkPose(ready, tcp).translation();
  EXPECT_LT((at_ready - Eigen::Vector3d(0.30689, 0, 0.48689)).norm(), 1e-5) << at_ready.transpose();
  // Its hand then points straight down.
  EXPECT_LT((panda.LinkPose(ready, tcp).linear().col(2) - Eigen::Vector3d(0, 0, -1)).norm(), 1e-12);
  std::mt19937 rng(4);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::VectorXd q = RandomWithinLimits(panda, rng);
    q[0] = q[2] = q[4] = q[6] = 0;
    EXPECT_LT((panda.LinkPose(q, tcp).translation() - PandaPlanarTcp(q[1], q[3], q[5])).norm(),
              1e-12)
        << q.transpose();
  }
}

TEST(RobotModel, IiwaHasKukasJointsAndLimits) {
  const RobotModel iiwa = RobotModel::Load(kIiwa);
  ASSERT_EQ(iiwa.dof(), 7);
  const double range_deg[7] = {170, 120, 170, 120, 170, 120, 175};
  const double speed_deg_s[7] = {85, 85, 100, 75, 130, 135, 135};
  for (int i = 0; i < 7; ++i) {
    EXPECT_EQ(iiwa.joint_names()[i], "iiwa_joint_" + std::to_string(i + 1));
    EXPECT_NEAR(iiwa.lower()[i], -Degrees(range_deg[i]), 1e-12) << i;
    EXPECT_NEAR(iiwa.upper()[i], Degrees(range_deg[i]), 1e-12) << i;
    EXPECT_NEAR(iiwa.velocity_limit()[i], Degrees(speed_deg_s[i]), 1e-12) << i;
  }
  EXPECT_TRUE(iiwa.WithinLimits(Eigen::VectorXd::Zero(7)));
  EXPECT_FALSE(iiwa.WithinLimits(Vector7(0, Degrees(121), 0, 0, 0, 0, 0)));
  EXPECT_TRUE(iiwa.WithinLimits(Vector7(0, 0, 0, 0, 0, 0, Degrees(174))));
  EXPECT_TRUE(iiwa.warnings().empty());
}

TEST(RobotModel, IiwaLinkFramesAreTheDhFrames) {
  const RobotModel iiwa = RobotModel::Load(kIiwa);
  const int flange = iiwa.LinkIndex("iiwa_link_ee");
  ASSERT_GE(flange, 0);
  for (const Eigen::VectorXd& q : Configurations(iiwa, 40, 22)) {
    const auto frames = DhFrames(kIiwaDh, Dh::kStandard, q);
    const auto poses = iiwa.LinkPoses(q);
    // Link i carries DH frame i-1 turned by joint i.
    for (int i = 1; i <= 7; ++i) {
      const int link = iiwa.LinkIndex("iiwa_link_" + std::to_string(i));
      ASSERT_GE(link, 0) << i;
      EXPECT_LT(MaxDifference(poses[link], frames[i - 1] * RotZ(q[i - 1])), 1e-12)
          << "link " << i << " at " << q.transpose();
    }
    EXPECT_LT(MaxDifference(poses[flange], frames[7]), 1e-12) << q.transpose();
  }
}

TEST(RobotModel, IiwaPlanarPosesMatchAHandComputation) {
  const RobotModel iiwa = RobotModel::Load(kIiwa);
  const int flange = iiwa.LinkIndex("iiwa_link_ee");
  const auto at = [&](const Eigen::VectorXd& q) -> Eigen::Vector3d {
    return iiwa.LinkPose(q, flange).translation();
  };
  // Straight up: 0.36 + 0.42 + 0.40 + 0.126.
  EXPECT_LT((at(Eigen::VectorXd::Zero(7)) - Eigen::Vector3d(0, 0, 1.306)).norm(), 1e-12);
  // A2 at +90 deg (about +y) lays the arm along +x at shoulder height.
  EXPECT_LT((at(Vector7(0, kPi / 2, 0, 0, 0, 0, 0)) - Eigen::Vector3d(0.946, 0, 0.36)).norm(), 1e-12);
  // A4 at +90 deg (about -y) folds the forearm back along -x at the elbow.
  EXPECT_LT((at(Vector7(0, 0, 0, kPi / 2, 0, 0, 0)) - Eigen::Vector3d(-0.526, 0, 0.78)).norm(), 1e-12);
  // A1 turns the bent arm about the vertical: from +x to +y.
  EXPECT_LT((at(Vector7(kPi / 2, kPi / 2, 0, 0, 0, 0, 0)) - Eigen::Vector3d(0, 0.946, 0.36)).norm(),
            1e-12);
  // In the xz plane (A1 = A3 = A5 = A7 = 0): A2 and A6 turn about +y, A4 about -y.
  const auto along = [](double phi) { return Eigen::Vector3d(std::sin(phi), 0, std::cos(phi)); };
  std::mt19937 rng(5);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::VectorXd q = RandomWithinLimits(iiwa, rng);
    q[0] = q[2] = q[4] = q[6] = 0;
    const double upper_arm = q[1], forearm = q[1] - q[3], last = q[1] - q[3] + q[5];
    const Eigen::Vector3d expected = Eigen::Vector3d(0, 0, 0.36) + 0.42 * along(upper_arm) +
                                     0.4 * along(forearm) + 0.126 * along(last);
    EXPECT_LT((at(q) - expected).norm(), 1e-12) << q.transpose();
  }
}

// Whether `point` lies inside the primitive at world_from_shape.
bool Inside(const fcl::CollisionGeometryd& geometry, const Eigen::Isometry3d& world_from_shape,
            const Eigen::Vector3d& point) {
  const Eigen::Vector3d p = world_from_shape.inverse() * point;
  const double tolerance = 1e-9;
  switch (geometry.getNodeType()) {
    case fcl::GEOM_SPHERE:
      return p.norm() <= static_cast<const fcl::Sphered&>(geometry).radius + tolerance;
    case fcl::GEOM_BOX:
      return (p.cwiseAbs() - static_cast<const fcl::Boxd&>(geometry).side / 2).maxCoeff() <=
             tolerance;
    case fcl::GEOM_CYLINDER: {
      const auto& c = static_cast<const fcl::Cylinderd&>(geometry);
      return p.head<2>().norm() <= c.radius + tolerance && std::abs(p.z()) <= c.lz / 2 + tolerance;
    }
    case fcl::GEOM_CAPSULE: {
      const auto& c = static_cast<const fcl::Capsuled&>(geometry);
      const Eigen::Vector3d on_axis(0, 0, std::clamp(p.z(), -c.lz / 2, c.lz / 2));
      return (p - on_axis).norm() <= c.radius + tolerance;
    }
    default:
      ADD_FAILURE() << "not a primitive: node type " << geometry.getNodeType();
      return false;
  }
}

double DistanceToPath(const std::vector<Eigen::Vector3d>& path, const Eigen::Vector3d& point) {
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    const Eigen::Vector3d ab = path[i + 1] - path[i];
    const double t = ab.squaredNorm() > 0
                         ? std::clamp((point - path[i]).dot(ab) / ab.squaredNorm(), 0.0, 1.0)
                         : 0.0;
    best = std::min(best, (path[i] + t * ab - point).norm());
  }
  return best;
}

// The collision bodies are primitives that cover the arm's skeleton (every
// point of the segments between its joint axes, from the base to the tool)
// and stay close to it: no part of any body lies more than 0.2 m from it.
void ExpectBodiesEncloseTheSkeleton(const RobotModel& model, const Eigen::VectorXd& q,
                                    const std::vector<Eigen::Vector3d>& path) {
  const auto poses = model.CollisionPoses(model.LinkPoses(q));
  const auto& shapes = model.collision_shapes();
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    const double length = (path[i + 1] - path[i]).norm();
    const int steps = std::max(1, static_cast<int>(std::ceil(length / 0.005)));
    for (int k = 0; k <= steps; ++k) {
      const Eigen::Vector3d point = path[i] + (path[i + 1] - path[i]) * k / steps;
      bool covered = false;
      for (std::size_t s = 0; s < shapes.size() && !covered; ++s) {
        covered = Inside(*shapes[s].geometry, poses[s], point);
      }
      EXPECT_TRUE(covered) << model.name() << ": skeleton point " << point.transpose()
                           << " (segment " << i << ") is in no collision body at q = "
                           << q.transpose();
    }
  }
  for (std::size_t s = 0; s < shapes.size(); ++s) {
    const fcl::AABBd& box = shapes[s].geometry->aabb_local;
    for (int corner = 0; corner < 8; ++corner) {
      const Eigen::Vector3d local((corner & 1) ? box.max_.x() : box.min_.x(),
                                  (corner & 2) ? box.max_.y() : box.min_.y(),
                                  (corner & 4) ? box.max_.z() : box.min_.z());
      EXPECT_LT(DistanceToPath(path, poses[s] * local), 0.2)
          << model.name() << ": " << shapes[s].description << " on link "
          << model.link_names()[shapes[s].link];
    }
  }
}

TEST(RobotModel, PandaCollisionBodiesAreCloseFittingPrimitives) {
  const RobotModel panda = RobotModel::Load(kPanda);
  EXPECT_EQ(panda.collision_shapes().size(), 15u);
  for (const Eigen::VectorXd& q : Configurations(panda, 10, 31)) {
    std::vector<Eigen::Vector3d> path;
    const auto frames = DhFrames(kPandaDh, Dh::kModified, q, Eigen::Matrix4d::Identity(), &path);
    path.push_back((frames[8] * Shift(0, 0, kPandaHandTcp)).block<3, 1>(0, 3));
    ExpectBodiesEncloseTheSkeleton(panda, q, path);
  }
}

TEST(RobotModel, IiwaCollisionBodiesAreCloseFittingPrimitives) {
  const RobotModel iiwa = RobotModel::Load(kIiwa);
  int spheres = 0;
  for (const auto& shape : iiwa.collision_shapes()) {
    spheres += shape.geometry->getNodeType() == fcl::GEOM_SPHERE;
  }
  EXPECT_EQ(spheres, 14);
  for (const Eigen::VectorXd& q : Configurations(iiwa, 10, 32)) {
    std::vector<Eigen::Vector3d> path;
    DhFrames(kIiwaDh, Dh::kStandard, q, Eigen::Matrix4d::Identity(), &path);
    ExpectBodiesEncloseTheSkeleton(iiwa, q, path);
  }
}

class TempDir {
 public:
  TempDir() {
    path_ = std::filesystem::temp_directory_path() /
            ("demoplan_robot_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
             "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  std::string Write(const std::string& name, const std::string& text) const {
    std::ofstream(path_ / name) << text;
    return (path_ / name).string();
  }

 private:
  std::filesystem::path path_;
};

const char* kOneLink = R"(<robot name="one">
  <link name="base"/>
  <joint name="j" type="revolute"><parent link="base"/><child link="arm"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
  <link name="arm">
    <visual><geometry><mesh filename="%VISUAL%"/></geometry></visual>
    <collision><geometry><mesh filename="%COLLISION%"/></geometry></collision>
  </link>
</robot>)";

std::string OneLink(const std::string& visual, const std::string& collision) {
  std::string text = kOneLink;
  text.replace(text.find("%VISUAL%"), 8, visual);
  text.replace(text.find("%COLLISION%"), 11, collision);
  return text;
}

TEST(RobotModel, MissingCollisionMeshIsAnError) {
  TempDir dir;
  const std::string path = dir.Write("one.urdf", OneLink("absent.dae", "absent.stl"));
  EXPECT_THAT([&] { RobotModel::Load(path); },
              ThrowsMessage<InputError>(
                  AllOf(HasSubstr("collision mesh 'absent.stl' not found"), HasSubstr("link 'arm'"))));
}

// A URDF is XML in UTF-8: text that is not is refused, naming the byte,
// before the XML parser (TinyXML, which over-reads a text ending inside a
// multi-byte sequence) sees it. Well-formed multi-byte characters load.
TEST(RobotModel, TextThatIsNotUtf8IsRefusedNamingTheByte) {
  const auto urdf = [](const std::string& comment) {
    return "<robot name=\"two\">\n<!-- " + comment +
           " -->\n<link name=\"base\"/><joint name=\"j\" type=\"revolute\"><parent link=\"base\"/>"
           "<child link=\"arm\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" "
           "velocity=\"1\" effort=\"1\"/></joint><link name=\"arm\"/></robot>\n";
  };
  for (const std::string good : {"Gelenk f\xC3\xBCr den Arm", "\xE2\x82\xAC 3", "\xF0\x9F\x98\x80"}) {
    EXPECT_EQ(RobotModel::FromString(urdf(good), ".", "good.urdf").dof(), 1) << good;
  }
  // A lead byte at the very end, an overlong NUL, a UTF-16 surrogate, a
  // byte above U+10FFFF, a stray continuation byte.
  for (const std::string bad : {"end\xCC", "nul \xC0\x80", "half \xED\xA0\x80 pair", "big \xF5\x80\x80\x80",
                                "stray \x80"}) {
    const std::string text = bad == "end\xCC" ? std::string(urdf("end")) + "\xCC" : urdf(bad);
    const std::size_t at = bad == "end\xCC" ? text.size() - 1 : text.find(bad) + bad.find_first_of("\x80\xC0\xCC\xED\xF5");
    EXPECT_THAT([&] { RobotModel::FromString(text, ".", "bad.urdf"); },
                ThrowsMessage<InputError>(AllOf(HasSubstr("bad.urdf:"),
                                                HasSubstr("not UTF-8 text: byte " + std::to_string(at) + " "))))
        << bad;
  }
}

// A tetrahedron with edges of `edge` along the axes from the origin, as
// ASCII STL.
std::string AsciiStlTetrahedron(double edge) {
  const Eigen::Vector3d v[4] = {{0, 0, 0}, {edge, 0, 0}, {0, edge, 0}, {0, 0, edge}};
  const int faces[4][3] = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  std::ostringstream stl;
  stl << "solid tetrahedron\n";
  for (const auto& f : faces) {
    const Eigen::Vector3d n = (v[f[1]] - v[f[0]]).cross(v[f[2]] - v[f[0]]).normalized();
    stl << "  facet normal " << n.x() << " " << n.y() << " " << n.z() << "\n    outer loop\n";
    for (int k : f) stl << "      vertex " << v[k].x() << " " << v[k].y() << " " << v[k].z() << "\n";
    stl << "    endloop\n  endfacet\n";
  }
  stl << "endsolid tetrahedron\n";
  return stl.str();
}

// A cube of side 2 * half centred at the origin, as binary STL: an 80-byte
// header, a little-endian uint32 triangle count, and per triangle a normal,
// three vertices (float32 each) and a uint16 attribute.
std::string BinaryStlCube(float half) {
  std::string stl(80, ' ');
  stl.replace(0, 11, "binary cube");
  const auto put_u32 = [&](std::uint32_t x) {
    for (int b = 0; b < 4; ++b) stl.push_back(static_cast<char>((x >> (8 * b)) & 0xff));
  };
  const auto put_f32 = [&](float f) {
    std::uint32_t bits;
    std::memcpy(&bits, &f, 4);
    put_u32(bits);
  };
  put_u32(12);
  for (int axis = 0; axis < 3; ++axis) {
    for (float side : {-1.0f, 1.0f}) {
      // The face's four corners, in the plane x_axis = side * half.
      const int u = (axis + 1) % 3, w = (axis + 2) % 3;
      float corners[4][3];
      const float su[4] = {-1, 1, 1, -1}, sw[4] = {-1, -1, 1, 1};
      for (int c = 0; c < 4; ++c) {
        corners[c][axis] = side * half;
        corners[c][u] = su[c] * half;
        corners[c][w] = sw[c] * half;
      }
      for (const auto& tri : {std::array<int, 3>{0, 1, 2}, std::array<int, 3>{0, 2, 3}}) {
        for (int k = 0; k < 3; ++k) put_f32(k == axis ? side : 0.0f);
        for (int c : tri) {
          for (int k = 0; k < 3; ++k) put_f32(corners[c][k]);
        }
        stl.push_back(0);
        stl.push_back(0);
      }
    }
  }
  return stl;
}

const fcl::BVHModel<fcl::OBBRSSd>& AsMesh(const CollisionShape& shape) {
  EXPECT_EQ(shape.geometry->getNodeType(), fcl::BV_OBBRSS) << shape.description;
  return static_cast<const fcl::BVHModel<fcl::OBBRSSd>&>(*shape.geometry);
}

bool TouchesProbe(const CollisionShape& shape, const Eigen::Isometry3d& world_from_shape,
                  const Eigen::Vector3d& centre, double radius) {
  fcl::CollisionObjectd body(shape.geometry, world_from_shape);
  Eigen::Isometry3d at = Eigen::Isometry3d::Identity();
  at.translation() = centre;
  fcl::CollisionObjectd probe(std::make_shared<fcl::Sphered>(radius), at);
  fcl::CollisionRequestd request;
  fcl::CollisionResultd result;
  fcl::collide(&body, &probe, request, result);
  return result.isCollision();
}

TEST(RobotModel, StlMeshesLoadAsTriangleModelsThatFollowTheirLink) {
  TempDir dir;
  dir.Write("cube.stl", BinaryStlCube(0.05f));
  dir.Write("tetrahedron.stl", AsciiStlTetrahedron(0.1));
  const std::string path = dir.Write("meshes.urdf", R"(<robot name="meshes">
  <link name="base"/>
  <joint name="j" type="revolute"><parent link="base"/><child link="arm"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="1" effort="1"/></joint>
  <link name="arm">
    <collision><origin xyz="0.5 0 0"/><geometry><mesh filename="cube.stl"/></geometry></collision>
    <collision><geometry><mesh filename="tetrahedron.stl" scale="2 2 2"/></geometry></collision>
  </link>
</robot>)");
  const RobotModel model = RobotModel::Load(path);
  ASSERT_EQ(model.collision_shapes().size(), 2u);
  const CollisionShape& cube = model.collision_shapes()[0];
  const CollisionShape& tetrahedron = model.collision_shapes()[1];
  EXPECT_EQ(cube.description, "mesh cube.stl (12 triangles)");
  EXPECT_EQ(tetrahedron.description, "mesh tetrahedron.stl (4 triangles)");
  EXPECT_EQ(AsMesh(cube).num_tris, 12);
  EXPECT_EQ(AsMesh(tetrahedron).num_tris, 4);
  // The vertices as written, and the tetrahedron scaled twofold.
  EXPECT_LT((AsMesh(cube).aabb_local.min_ - Eigen::Vector3d::Constant(-0.05)).norm(), 1e-7);
  EXPECT_LT((AsMesh(cube).aabb_local.max_ - Eigen::Vector3d::Constant(0.05)).norm(), 1e-7);
  EXPECT_LT(AsMesh(tetrahedron).aabb_local.min_.norm(), 1e-7);
  EXPECT_LT((AsMesh(tetrahedron).aabb_local.max_ - Eigen::Vector3d::Constant(0.2)).norm(), 1e-7);
  // Turned with the joint, the cube's faces are where the link puts them: a
  // small probe across its +x face touches it, one just beyond does not.
  const double q = 0.6;
  const auto poses = model.CollisionPoses(model.LinkPoses(Eigen::VectorXd::Constant(1, q)));
  const Eigen::Vector3d out(std::cos(q), std::sin(q), 0);
  EXPECT_TRUE(TouchesProbe(cube, poses[0], (0.5 + 0.055) * out, 0.01));
  EXPECT_FALSE(TouchesProbe(cube, poses[0], (0.5 + 0.065) * out, 0.01));
  EXPECT_FALSE(TouchesProbe(cube, poses[0], 0.5 * Eigen::Vector3d(1, 0, 0) +
                                                Eigen::Vector3d(0.055, 0, 0), 0.01));
}

TEST(RobotModel, MissingVisualMeshIsOnlyAWarning) {
  TempDir dir;
  const std::string cube = dir.Write("cube.stl", BinaryStlCube(0.05f));
  for (const std::string visual : {"absent.dae", "package://arm_description/arm.dae"}) {
    const RobotModel model = RobotModel::Load(dir.Write("one.urdf", OneLink(visual, "cube.stl")));
    EXPECT_EQ(model.dof(), 1);
    EXPECT_EQ(model.collision_shapes().size(), 1u);
    ASSERT_EQ(model.warnings().size(), 1u) << visual;
    EXPECT_NE(model.warnings()[0].find("visual mesh '" + visual + "' is absent"), std::string::npos)
        << model.warnings()[0];
    EXPECT_NE(model.warnings()[0].find("link 'arm'"), std::string::npos) << model.warnings()[0];
  }
  // A visual mesh that is there, relative or absolute, draws no warning.
  EXPECT_TRUE(RobotModel::Load(dir.Write("one.urdf", OneLink("cube.stl", cube))).warnings().empty());
}

TEST(RobotModel, InvalidUrdfNamesTheFile) {
  TempDir dir;
  const std::string path = dir.Write("bad.urdf", "<robot name=\"x\"><link name=\"a\"></robot>");
  EXPECT_THAT([&] { RobotModel::Load(path); },
              Throws<InputError>(Property(&InputError::where, path)));
  EXPECT_THROW(RobotModel::Load(dir.Write("", "") + "/nothing.urdf"), InputError);
}

}  // namespace
}  // namespace demoplan
