#include "stages/robot/robot_model.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/math/bv/OBBRSS.h>
#include <gtest/gtest.h>

#include "schemas/error.h"

namespace demoplan {
namespace {

const std::string kSource = DEMOPLAN_SOURCE_DIR;
const std::string kWam = kSource + "/datasets/robots/wam7/wam7.urdf";
// The third-party test models sit in shared/ beside the checkout.
const std::string kShared = std::string(DEMOPLAN_SOURCE_DIR) + "/../shared/robots";
const std::string kPanda = kShared + "/franka_panda/panda_relpaths.urdf";
const std::string kIiwa = kShared + "/kuka_iiwa14_drake/iiwa14_spheres_collision.urdf";
constexpr double kPi = 3.14159265358979323846;

Eigen::Vector3d ToolPosition(const RobotModel& model, const Eigen::VectorXd& q,
                             const std::string& link) {
  return model.LinkPose(q, model.LinkIndex(link)).translation();
}

// Standard Denavit-Hartenberg product of the WAM's published parameters.
Eigen::Matrix4d DhWam(const Eigen::VectorXd& q) {
  const double a[7] = {0, 0, 0.045, -0.045, 0, 0, 0};
  const double alpha[7] = {-kPi / 2, kPi / 2, -kPi / 2, kPi / 2, -kPi / 2, kPi / 2, 0};
  const double d[7] = {0, 0, 0.55, 0, 0.3, 0, 0.06};
  Eigen::Matrix4d t = Eigen::Matrix4d::Identity();
  t(2, 3) = 0.346;
  for (int i = 0; i < 7; ++i) {
    const double ct = std::cos(q[i]), st = std::sin(q[i]);
    const double ca = std::cos(alpha[i]), sa = std::sin(alpha[i]);
    Eigen::Matrix4d a_i;
    a_i << ct, -st * ca, st * sa, a[i] * ct,  //
        st, ct * ca, -ct * sa, a[i] * st,     //
        0, sa, ca, d[i],                      //
        0, 0, 0, 1;
    t = t * a_i;
  }
  return t;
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

// --- An independent reading of third-party URDFs: a regex over the joint
// elements and forward kinematics written out from the URDF definition
// (origin xyz, rpy as fixed-axis roll-pitch-yaw, rotation about the axis).

struct RefJoint {
  std::string name, type, parent, child;
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero(), rpy = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();
};

Eigen::Vector3d ParseTriple(const std::string& text) {
  std::istringstream in(text);
  Eigen::Vector3d v;
  in >> v.x() >> v.y() >> v.z();
  return v;
}

std::map<std::string, RefJoint> ReadJointsByChild(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  const std::string xml = std::regex_replace(text.str(), std::regex("<!--[\\s\\S]*?-->"), "");
  std::map<std::string, RefJoint> by_child;
  const std::regex joint_re("<joint\\s+name=\"([^\"]+)\"\\s+type=\"([^\"]+)\"\\s*>([\\s\\S]*?)</joint>");
  const std::regex joint_re2("<joint\\s+type=\"([^\"]+)\"\\s+name=\"([^\"]+)\"\\s*>([\\s\\S]*?)</joint>");
  auto add = [&](const std::string& name, const std::string& type, const std::string& body) {
    RefJoint j;
    j.name = name;
    j.type = type;
    std::smatch m;
    if (std::regex_search(body, m, std::regex("<parent\\s+link=\"([^\"]+)\""))) j.parent = m[1];
    if (std::regex_search(body, m, std::regex("<child\\s+link=\"([^\"]+)\""))) j.child = m[1];
    if (std::regex_search(body, m, std::regex("<origin([^>]*)>"))) {
      const std::string attrs = m[1];
      std::smatch a;
      if (std::regex_search(attrs, a, std::regex("xyz=\"([^\"]+)\""))) j.xyz = ParseTriple(a[1]);
      if (std::regex_search(attrs, a, std::regex("rpy=\"([^\"]+)\""))) j.rpy = ParseTriple(a[1]);
    }
    if (std::regex_search(body, m, std::regex("<axis\\s+xyz=\"([^\"]+)\""))) {
      j.axis = ParseTriple(m[1]).normalized();
    }
    by_child[j.child] = j;
  };
  for (std::sregex_iterator it(xml.begin(), xml.end(), joint_re), end; it != end; ++it) {
    add((*it)[1], (*it)[2], (*it)[3]);
  }
  for (std::sregex_iterator it(xml.begin(), xml.end(), joint_re2), end; it != end; ++it) {
    add((*it)[2], (*it)[1], (*it)[3]);
  }
  return by_child;
}

Eigen::Matrix3d Rot(int axis, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  Eigen::Matrix3d r;
  if (axis == 0) r << 1, 0, 0, 0, c, -s, 0, s, c;
  if (axis == 1) r << c, 0, s, 0, 1, 0, -s, 0, c;
  if (axis == 2) r << c, -s, 0, s, c, 0, 0, 0, 1;
  return r;
}

// Rodrigues' formula.
Eigen::Matrix3d AxisAngle(const Eigen::Vector3d& k, double angle) {
  Eigen::Matrix3d kx;
  kx << 0, -k.z(), k.y(), k.z(), 0, -k.x(), -k.y(), k.x(), 0;
  return Eigen::Matrix3d::Identity() + std::sin(angle) * kx + (1 - std::cos(angle)) * kx * kx;
}

// world_from_link by walking parents up to the root; joint values by name.
Eigen::Matrix4d RefPose(const std::map<std::string, RefJoint>& by_child, std::string link,
                        const std::map<std::string, double>& values) {
  Eigen::Matrix4d pose = Eigen::Matrix4d::Identity();
  while (by_child.count(link)) {
    const RefJoint& j = by_child.at(link);
    Eigen::Matrix4d origin = Eigen::Matrix4d::Identity();
    origin.block<3, 3>(0, 0) = Rot(2, j.rpy.z()) * Rot(1, j.rpy.y()) * Rot(0, j.rpy.x());
    origin.block<3, 1>(0, 3) = j.xyz;
    Eigen::Matrix4d motion = Eigen::Matrix4d::Identity();
    const double v = values.count(j.name) ? values.at(j.name) : 0.0;
    if (j.type == "revolute" || j.type == "continuous") {
      motion.block<3, 3>(0, 0) = AxisAngle(j.axis, v);
    } else if (j.type == "prismatic") {
      motion.block<3, 1>(0, 3) = v * j.axis;
    }
    pose = origin * motion * pose;
    link = j.parent;
  }
  return pose;
}

void ExpectPosesMatchReference(const std::string& path, const std::vector<std::string>& links) {
  const RobotModel model = RobotModel::Load(path);
  const auto by_child = ReadJointsByChild(path);
  std::srand(11);
  for (int trial = 0; trial < 6; ++trial) {
    Eigen::VectorXd q = Eigen::VectorXd::Zero(model.dof());
    if (trial > 0) {
      for (int i = 0; i < model.dof(); ++i) {
        const double u = std::rand() / static_cast<double>(RAND_MAX);
        const double lo = std::isfinite(model.lower()[i]) ? model.lower()[i] : -kPi;
        const double hi = std::isfinite(model.upper()[i]) ? model.upper()[i] : kPi;
        q[i] = lo + u * (hi - lo);
      }
    }
    std::map<std::string, double> values;
    for (int i = 0; i < model.dof(); ++i) values[model.joint_names()[i]] = q[i];
    const auto poses = model.LinkPoses(q);
    for (const auto& link : links) {
      const int index = model.LinkIndex(link);
      ASSERT_GE(index, 0) << link;
      const Eigen::Matrix4d expected = RefPose(by_child, link, values);
      EXPECT_LT((poses[index].matrix() - expected).cwiseAbs().maxCoeff(), 1e-12)
          << path << " link " << link << " trial " << trial;
    }
  }
}

TEST(RobotModel, PandaLoadsWithItsCollisionMeshes) {
  const RobotModel panda = RobotModel::Load(kPanda);
  ASSERT_EQ(panda.dof(), 7);
  for (int i = 0; i < 7; ++i) {
    EXPECT_EQ(panda.joint_names()[i], "panda_joint" + std::to_string(i + 1));
  }
  EXPECT_DOUBLE_EQ(panda.upper()[3], -0.0698);
  EXPECT_DOUBLE_EQ(panda.velocity_limit()[6], 2.61);
  int meshes = 0;
  for (const auto& shape : panda.collision_shapes()) {
    if (shape.geometry->getNodeType() == fcl::BV_OBBRSS) {
      ++meshes;
      const auto& bvh = static_cast<const fcl::BVHModel<fcl::OBBRSSd>&>(*shape.geometry);
      EXPECT_GT(bvh.num_tris, 100);
      // Panda links are tens of centimetres across, not millimetres or metres.
      const double size = (bvh.aabb_local.max_ - bvh.aabb_local.min_).norm();
      EXPECT_GT(size, 0.05);
      EXPECT_LT(size, 1.0);
    }
  }
  EXPECT_EQ(meshes, 8);
  // Its visual meshes are absent: loading says so and goes on.
  EXPECT_FALSE(panda.warnings().empty());
}

TEST(RobotModel, PandaPosesMatchAnIndependentReading) {
  ExpectPosesMatchReference(kPanda, {"panda_link1", "panda_link4", "panda_link7", "panda_link8",
                                     "panda_link5_sc"});
}

TEST(RobotModel, IiwaLoadsWithSphereCollisions) {
  const RobotModel iiwa = RobotModel::Load(kIiwa);
  EXPECT_EQ(iiwa.dof(), 7);
  EXPECT_EQ(iiwa.joint_names().front(), "iiwa_joint_1");
  EXPECT_NEAR(iiwa.upper()[0], 2.96705972839, 1e-9);
  int spheres = 0;
  for (const auto& shape : iiwa.collision_shapes()) {
    if (shape.geometry->getNodeType() == fcl::GEOM_SPHERE) ++spheres;
  }
  EXPECT_GT(spheres, 10);
}

TEST(RobotModel, IiwaPosesMatchAnIndependentReading) {
  ExpectPosesMatchReference(kIiwa, {"iiwa_link_1", "iiwa_link_3", "iiwa_link_5", "iiwa_link_7"});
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
  try {
    RobotModel::Load(path);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("collision mesh 'absent.stl' not found"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("link 'arm'"), std::string::npos) << e.what();
  }
}

TEST(RobotModel, MissingVisualMeshIsOnlyAWarning) {
  TempDir dir;
  const std::string path =
      dir.Write("one.urdf", OneLink("absent.dae", kShared + "/franka_panda/meshes/collision/link1.stl"));
  const RobotModel model = RobotModel::Load(path);
  EXPECT_EQ(model.dof(), 1);
  ASSERT_EQ(model.warnings().size(), 1u);
  EXPECT_NE(model.warnings()[0].find("absent.dae"), std::string::npos);
}

TEST(RobotModel, InvalidUrdfNamesTheFile) {
  TempDir dir;
  const std::string path = dir.Write("bad.urdf", "<robot name=\"x\"><link name=\"a\"></robot>");
  try {
    RobotModel::Load(path);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.where(), path);
  }
  EXPECT_THROW(RobotModel::Load(dir.Write("", "") + "/nothing.urdf"), InputError);
}

}  // namespace
}  // namespace demoplan
