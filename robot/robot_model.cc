#include "robot/robot_model.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <stdexcept>

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <console_bridge/console.h>
#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/capsule.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/math/bv/OBBRSS.h>
#include <urdf_parser/urdf_parser.h>

#include "common/error.h"
#include "common/file_io.h"
#include "common/format.h"

namespace demoplan {
namespace {

namespace fs = std::filesystem;

// Collects urdfdom's console messages so that a parse failure can say why.
class CollectingHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) messages.push_back(text);
  }
  std::vector<std::string> messages;
};

Eigen::Isometry3d ToIsometry(const urdf::Pose& pose) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  t.linear() = Eigen::Quaterniond(pose.rotation.w, pose.rotation.x, pose.rotation.y,
                                  pose.rotation.z)
                   .normalized()
                   .toRotationMatrix();
  return t;
}

// urdfdom knows no <capsule>; the project's models and Drake-style URDFs use
// it. Rewrites each <capsule> inside a <collision> as a <cylinder> of the
// same radius and length, and returns, per link name, the indices of its
// collision elements that were capsules.
std::string RewriteCapsules(const std::string& xml,
                            std::map<std::string, std::set<int>>* capsules) {
  std::string text = xml;
  // Blank out comments so that commented-out elements are not counted.
  for (std::size_t open = text.find("<!--"); open != std::string::npos;
       open = text.find("<!--", open)) {
    const std::size_t close = text.find("-->", open);
    const std::size_t end = close == std::string::npos ? text.size() : close + 3;
    for (std::size_t i = open; i < end; ++i) {
      if (text[i] != '\n') text[i] = ' ';
    }
    open = end;
  }
  const auto is_tag = [&](std::size_t at, const std::string& tag) {
    if (text.compare(at, tag.size(), tag) != 0) return false;
    const char next = at + tag.size() < text.size() ? text[at + tag.size()] : '\0';
    return next == ' ' || next == '>' || next == '/' || next == '\t' || next == '\n' ||
           next == '\r';
  };
  std::string link;
  int collision_index = -1;
  bool in_collision = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (text[i] != '<') continue;
    if (is_tag(i + 1, "link")) {
      const std::size_t close = text.find('>', i);
      const std::string tag = text.substr(i, close - i);
      const std::size_t name_at = tag.find("name=");
      link.clear();
      if (name_at != std::string::npos && name_at + 6 < tag.size()) {
        const char quote = tag[name_at + 5];
        const std::size_t end = tag.find(quote, name_at + 6);
        if (end != std::string::npos) link = tag.substr(name_at + 6, end - name_at - 6);
      }
      collision_index = -1;
    } else if (is_tag(i + 1, "collision")) {
      ++collision_index;
      in_collision = true;
    } else if (is_tag(i + 1, "/collision")) {
      in_collision = false;
    } else if (in_collision && is_tag(i + 1, "capsule")) {
      text.replace(i + 1, 7, "cylinder");
      (*capsules)[link].insert(collision_index);
    }
  }
  return text;
}

std::string ResolveMeshPath(const std::string& filename, const std::string& base_dir) {
  std::string path = filename;
  if (path.rfind("file://", 0) == 0) path = path.substr(7);
  if (path.rfind("package://", 0) == 0) return "";
  fs::path p(path);
  if (p.is_relative()) p = fs::path(base_dir) / p;
  return p.lexically_normal().string();
}

std::shared_ptr<fcl::CollisionGeometryd> LoadMesh(const std::string& path,
                                                  const urdf::Vector3& scale,
                                                  const std::string& where, int* triangles) {
  Assimp::Importer importer;
  const aiScene* scene =
      importer.ReadFile(path, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices);
  if (scene == nullptr || scene->mRootNode == nullptr) {
    throw InputError(where, "collision mesh '" + path +
                                "' could not be read: " + importer.GetErrorString());
  }
  std::vector<fcl::Vector3d> vertices;
  std::vector<fcl::Triangle> faces;
  std::function<void(const aiNode*, const aiMatrix4x4&)> visit = [&](const aiNode* node,
                                                                     const aiMatrix4x4& parent) {
    const aiMatrix4x4 transform = parent * node->mTransformation;
    for (unsigned m = 0; m < node->mNumMeshes; ++m) {
      const aiMesh* mesh = scene->mMeshes[node->mMeshes[m]];
      const std::size_t first = vertices.size();
      for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
        const aiVector3D p = transform * mesh->mVertices[v];
        vertices.emplace_back(p.x * scale.x, p.y * scale.y, p.z * scale.z);
      }
      for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
        const aiFace& face = mesh->mFaces[f];
        if (face.mNumIndices != 3) continue;
        faces.emplace_back(first + face.mIndices[0], first + face.mIndices[1],
                           first + face.mIndices[2]);
      }
    }
    for (unsigned c = 0; c < node->mNumChildren; ++c) visit(node->mChildren[c], transform);
  };
  visit(scene->mRootNode, aiMatrix4x4());
  if (faces.empty()) throw InputError(where, "collision mesh '" + path + "' has no triangles");
  auto model = std::make_shared<fcl::BVHModel<fcl::OBBRSSd>>();
  model->beginModel(static_cast<int>(faces.size()), static_cast<int>(vertices.size()));
  model->addSubModel(vertices, faces);
  model->endModel();
  model->computeLocalAABB();
  *triangles = static_cast<int>(faces.size());
  return model;
}

}  // namespace

std::vector<std::string> RobotModelRoots(const std::string& dataset_dir,
                                         const std::vector<std::string>& allow_read) {
  std::vector<std::string> roots = {(fs::path(DEMOPLAN_SOURCE_DIR) / "datasets" / "robots").string()};
  if (!dataset_dir.empty()) {
    roots.push_back(fs::absolute(dataset_dir).lexically_normal().parent_path().string());
  }
  roots.insert(roots.end(), allow_read.begin(), allow_read.end());
  return roots;
}

namespace {

// The robot model's file, checked against the allowed folders.
std::string CheckedUrdfPath(const std::string& urdf_path, const RobotLoadOptions& options) {
  if (options.roots.empty()) {
    RequireRegularFile(urdf_path, "robot model");
    return urdf_path;
  }
  return ConfinedFile(urdf_path, options.roots, "robot model", "",
                      "the folders a robot model may come from (add one with --allow-read DIR)");
}

std::string ReadUrdf(const std::string& path, const RobotLoadOptions& options) {
  return ReadBoundedFile(path, options.max_file_bytes,
                         "the limit for a robot model (" + ByteSize(options.max_file_bytes) + ")",
                         "robot model");
}

// A collision mesh's file, resolved against the URDF's folder and checked
// against the allowed folders and the size limit before anything opens it.
std::string CheckedMeshPath(const std::string& filename, const std::string& base_dir,
                            const RobotLoadOptions& options, const std::string& where) {
  const std::string path = ResolveMeshPath(filename, base_dir);
  if (path.empty()) {
    throw InputError(where, "collision mesh '" + Excerpt(filename, 240) +
                                "' is a package:// path, which demoplan cannot "
                                "resolve; give a path relative to the URDF");
  }
  if (!fs::exists(path)) {
    throw InputError(where, "collision mesh '" + Excerpt(filename, 240) + "' not found (looked for " +
                                path + ")");
  }
  const std::string checked =
      options.roots.empty()
          ? (RequireRegularFile(path, "collision mesh"), path)
          : ConfinedFile(path, options.roots, "collision mesh", where,
                         "the folders a robot model may come from (add one with --allow-read DIR)");
  const auto size = fs::file_size(checked);
  if (size > options.max_mesh_bytes) {
    throw InputError(checked, "collision mesh holds " + ByteSize(size) + ", more than " +
                                  options.mesh_limit_name + " allows (" +
                                  ByteSize(options.max_mesh_bytes) + ")");
  }
  return checked;
}

// The byte offset of the first byte that does not continue a well-formed
// UTF-8 sequence (RFC 3629: no overlong forms, no surrogates, at most
// U+10FFFF), or npos. TinyXML, under urdfdom, skips a multi-byte sequence
// by its lead byte's length alone and so reads past the end of a text that
// ends inside one.
std::size_t FirstInvalidUtf8(const std::string& text) {
  const auto* b = reinterpret_cast<const unsigned char*>(text.data());
  const std::size_t n = text.size();
  for (std::size_t i = 0; i < n;) {
    const unsigned c = b[i];
    std::size_t length = 0;
    unsigned low = 0x80, high = 0xBF;  // the second byte's range
    if (c < 0x80) {
      length = 1;
    } else if (c >= 0xC2 && c <= 0xDF) {
      length = 2;
    } else if (c >= 0xE0 && c <= 0xEF) {
      length = 3;
      if (c == 0xE0) low = 0xA0;
      if (c == 0xED) high = 0x9F;
    } else if (c >= 0xF0 && c <= 0xF4) {
      length = 4;
      if (c == 0xF0) low = 0x90;
      if (c == 0xF4) high = 0x8F;
    } else {
      return i;
    }
    if (n - i < length) return i;
    for (std::size_t k = 1; k < length; ++k) {
      const unsigned lo = k == 1 ? low : 0x80, hi = k == 1 ? high : 0xBF;
      if (b[i + k] < lo || b[i + k] > hi) return i;
    }
    i += length;
  }
  return std::string::npos;
}

urdf::ModelInterfaceSharedPtr ParseUrdf(const std::string& urdf_xml, const std::string& source,
                                        std::map<std::string, std::set<int>>* capsules) {
  if (const std::size_t bad = FirstInvalidUtf8(urdf_xml); bad != std::string::npos) {
    const long line = 1 + std::count(urdf_xml.begin(), urdf_xml.begin() + bad, '\n');
    throw InputError(source + ":" + std::to_string(line),
                     "not UTF-8 text: byte " + std::to_string(bad) + " does not begin or continue a "
                     "character (a URDF is XML in UTF-8)");
  }
  const std::string xml = RewriteCapsules(urdf_xml, capsules);
  urdf::ModelInterfaceSharedPtr urdf_model;
  {
    static std::mutex console_mutex;
    std::lock_guard<std::mutex> lock(console_mutex);
    CollectingHandler handler;
    console_bridge::useOutputHandler(&handler);
    try {
      urdf_model = urdf::parseURDF(xml);
    } catch (const std::exception& e) {
      handler.messages.push_back(e.what());
    }
    console_bridge::restorePreviousOutputHandler();
    if (!urdf_model) {
      std::string why = handler.messages.empty() ? "urdfdom could not parse it"
                                                 : handler.messages.back();
      throw InputError(source, "not a valid URDF: " + Excerpt(why, 200));
    }
  }
  return urdf_model;
}

}  // namespace

RobotModel RobotModel::Load(const std::string& urdf_path, const RobotLoadOptions& options) {
  const std::string path = CheckedUrdfPath(urdf_path, options);
  const std::string base_dir = fs::absolute(path).parent_path().string();
  return FromString(ReadUrdf(path, options), base_dir, urdf_path, options);
}

std::vector<std::string> RobotModel::ReferencedFiles(const std::string& urdf_path,
                                                     const RobotLoadOptions& options) {
  const std::string path = CheckedUrdfPath(urdf_path, options);
  std::vector<std::string> files = {path};
  if (!options.collision) return files;
  std::map<std::string, std::set<int>> capsules;
  const auto urdf_model = ParseUrdf(ReadUrdf(path, options), urdf_path, &capsules);
  const std::string base_dir = fs::absolute(path).parent_path().string();
  std::vector<urdf::LinkSharedPtr> links;
  urdf_model->getLinks(links);
  for (const auto& link : links) {
    for (const auto& collision : link->collision_array) {
      if (!collision || !collision->geometry || collision->geometry->type != urdf::Geometry::MESH) {
        continue;
      }
      const auto& mesh = static_cast<const urdf::Mesh&>(*collision->geometry);
      files.push_back(CheckedMeshPath(mesh.filename, base_dir, options,
                                      urdf_path + ": link '" + Excerpt(link->name) + "'"));
    }
  }
  std::sort(files.begin(), files.end());
  files.erase(std::unique(files.begin(), files.end()), files.end());
  return files;
}

namespace {

// The joint as the URDF declares it: its type, frame, axis and mimic
// rule; the configuration entry is the tree walk's to assign.
RobotJoint JointFromUrdf(const urdf::Joint& joint, int parent_link, const std::string& source) {
  RobotJoint j;
  j.name = joint.name;
  j.parent_link = parent_link;
  j.parent_from_joint = ToIsometry(joint.parent_to_joint_origin_transform);
  switch (joint.type) {
    case urdf::Joint::REVOLUTE: j.type = JointType::kRevolute; break;
    case urdf::Joint::CONTINUOUS: j.type = JointType::kContinuous; break;
    case urdf::Joint::PRISMATIC: j.type = JointType::kPrismatic; break;
    case urdf::Joint::FIXED: j.type = JointType::kFixed; break;
    default:
      throw InputError(source, "joint '" + Excerpt(joint.name) +
                                   "': only revolute, continuous, prismatic and "
                                   "fixed joints are supported");
  }
  if (j.type == JointType::kFixed) return j;
  const Eigen::Vector3d axis(joint.axis.x, joint.axis.y, joint.axis.z);
  if (!(axis.norm() >= 1e-12)) {
    throw InputError(source, "joint '" + Excerpt(joint.name) + "' has a zero axis");
  }
  j.axis = axis.normalized();
  if (joint.mimic) {
    j.mimic = true;
    j.mimic_multiplier = joint.mimic->multiplier;
    j.mimic_offset = joint.mimic->offset;
  }
  return j;
}

// The links and joints in tree order, and the actuated joints with their
// limits in the order the walk meets them.
struct KinematicTree {
  std::vector<std::string> link_names;
  std::vector<int> parent_joint;  // per link; -1 for the root
  std::vector<RobotJoint> joints;
  std::vector<std::string> joint_names;  // actuated
  std::vector<double> lower, upper, velocity;
  std::map<std::string, int> dof_of_joint;
  std::vector<std::pair<int, std::string>> mimics;  // joint index, master name

  void AddLink(const std::string& name, int parent) {
    if (parent >= 0) joints[parent].child_link = static_cast<int>(link_names.size());
    link_names.push_back(name);
    parent_joint.push_back(parent);
  }
  // Position limits only where the joint has them (not continuous);
  // velocity where it is positive.
  void AddJoint(RobotJoint j, const urdf::Joint& joint) {
    const double inf = std::numeric_limits<double>::infinity();
    const int joint_index = static_cast<int>(joints.size());
    if (j.mimic) {
      mimics.emplace_back(joint_index, joint.mimic->joint_name);
    } else if (j.type != JointType::kFixed) {
      j.dof_index = static_cast<int>(joint_names.size());
      dof_of_joint[j.name] = j.dof_index;
      joint_names.push_back(j.name);
      double lo = -inf, hi = inf, vel = inf;
      if (j.type != JointType::kContinuous && joint.limits) {
        lo = joint.limits->lower;
        hi = joint.limits->upper;
      }
      if (joint.limits && joint.limits->velocity > 0) vel = joint.limits->velocity;
      lower.push_back(lo);
      upper.push_back(hi);
      velocity.push_back(vel);
    }
    joints.push_back(std::move(j));
  }
  // A mimic joint drives from its master's entry.
  void ResolveMimics(const std::string& source) {
    for (const auto& [joint_index, master] : mimics) {
      auto it = dof_of_joint.find(master);
      if (it == dof_of_joint.end()) {
        throw InputError(source, "mimic joint '" + joints[joint_index].name + "' follows '" + master +
                                     "', which is not an actuated joint");
      }
      joints[joint_index].dof_index = it->second;
    }
  }
};

// Depth-first from the root: every link after its parent. Iterative, with
// an explicit stack: a chain of 40,000 links must not overflow the call
// stack.
KinematicTree WalkKinematicTree(const urdf::ModelInterface& urdf_model, const std::string& source) {
  KinematicTree tree;
  struct Frame {
    urdf::LinkConstSharedPtr link;
    int link_index;
    std::size_t next_joint = 0;
  };
  std::vector<Frame> stack;
  const auto enter = [&](const urdf::LinkConstSharedPtr& link, int parent_joint) {
    stack.push_back({link, static_cast<int>(tree.link_names.size()), 0});
    tree.AddLink(link->name, parent_joint);
  };
  enter(urdf_model.getRoot(), -1);
  while (!stack.empty()) {
    Frame& frame = stack.back();
    if (frame.next_joint == frame.link->child_joints.size()) {
      stack.pop_back();
      continue;
    }
    const auto joint = frame.link->child_joints[frame.next_joint++];
    const int parent_link = frame.link_index;  // `frame` dies with the next push
    const int joint_index = static_cast<int>(tree.joints.size());
    tree.AddJoint(JointFromUrdf(*joint, parent_link, source), *joint);
    const auto child = urdf_model.getLink(joint->child_link_name);
    if (!child) {
      throw InputError(source, "joint '" + Excerpt(joint->name) + "' names a missing link '" +
                                   Excerpt(joint->child_link_name) + "'");
    }
    enter(child, joint_index);
  }
  tree.ResolveMimics(source);
  return tree;
}

// One collision body; a cylinder the URDF marked as a capsule is one.
CollisionShape ShapeFromUrdf(const urdf::Collision& collision, int link, bool is_capsule,
                             const std::string& base_dir, const RobotLoadOptions& options,
                             const std::string& where) {
  CollisionShape shape;
  shape.link = link;
  shape.link_from_shape = ToIsometry(collision.origin);
  switch (collision.geometry->type) {
    case urdf::Geometry::SPHERE: {
      const auto& g = static_cast<const urdf::Sphere&>(*collision.geometry);
      shape.geometry = std::make_shared<fcl::Sphered>(g.radius);
      shape.description = "sphere r=" + Fixed(g.radius);
      break;
    }
    case urdf::Geometry::BOX: {
      const auto& g = static_cast<const urdf::Box&>(*collision.geometry);
      shape.geometry = std::make_shared<fcl::Boxd>(g.dim.x, g.dim.y, g.dim.z);
      shape.description = "box " + Fixed(g.dim.x) + "x" + Fixed(g.dim.y) + "x" + Fixed(g.dim.z);
      break;
    }
    case urdf::Geometry::CYLINDER: {
      const auto& g = static_cast<const urdf::Cylinder&>(*collision.geometry);
      if (is_capsule) {
        shape.geometry = std::make_shared<fcl::Capsuled>(g.radius, g.length);
        shape.description = "capsule r=" + Fixed(g.radius) + " l=" + Fixed(g.length);
      } else {
        shape.geometry = std::make_shared<fcl::Cylinderd>(g.radius, g.length);
        shape.description = "cylinder r=" + Fixed(g.radius) + " l=" + Fixed(g.length);
      }
      break;
    }
    case urdf::Geometry::MESH: {
      const auto& g = static_cast<const urdf::Mesh&>(*collision.geometry);
      const std::string path = CheckedMeshPath(g.filename, base_dir, options, where);
      int triangles = 0;
      shape.geometry = LoadMesh(path, g.scale, where, &triangles);
      shape.description = "mesh " + g.filename + " (" + WithThousands(triangles) + " triangles)";
      break;
    }
  }
  shape.geometry->computeLocalAABB();
  return shape;
}

// Every link's collision bodies, in link order; visual meshes are only
// checked for presence (`warnings` names the absent ones).
std::vector<CollisionShape> CollisionShapesOf(const urdf::ModelInterface& urdf_model,
                                              const std::vector<std::string>& link_names,
                                              const std::map<std::string, std::set<int>>& capsules,
                                              const std::string& base_dir, const std::string& source,
                                              const RobotLoadOptions& options, std::vector<std::string>* warnings) {
  std::vector<CollisionShape> shapes;
  for (int l = 0; l < static_cast<int>(link_names.size()); ++l) {
    const auto link = urdf_model.getLink(link_names[l]);
    for (const auto& visual : link->visual_array) {
      if (!visual || !visual->geometry || visual->geometry->type != urdf::Geometry::MESH) continue;
      const auto& mesh = static_cast<const urdf::Mesh&>(*visual->geometry);
      const std::string path = ResolveMeshPath(mesh.filename, base_dir);
      if (path.empty() || !fs::exists(path)) {
        warnings->push_back("link '" + link->name + "': visual mesh '" + mesh.filename +
                            "' is absent; visual geometry is not used");
      }
    }
    const auto capsule_it = capsules.find(link->name);
    for (std::size_t c = 0; c < link->collision_array.size(); ++c) {
      const auto& collision = link->collision_array[c];
      if (!collision || !collision->geometry) continue;
      const bool is_capsule = capsule_it != capsules.end() && capsule_it->second.count(static_cast<int>(c)) > 0;
      shapes.push_back(
          ShapeFromUrdf(*collision, l, is_capsule, base_dir, options, source + ": link '" + link->name + "'"));
    }
  }
  return shapes;
}

}  // namespace

RobotModel RobotModel::FromString(const std::string& urdf_xml, const std::string& base_dir,
                                  const std::string& source, const RobotLoadOptions& options) {
  std::map<std::string, std::set<int>> capsules;
  const urdf::ModelInterfaceSharedPtr urdf_model = ParseUrdf(urdf_xml, source, &capsules);
  RobotModel model;
  model.name_ = urdf_model->getName();
  model.source_ = source;
  KinematicTree tree = WalkKinematicTree(*urdf_model, source);
  model.link_names_ = std::move(tree.link_names);
  model.parent_joint_ = std::move(tree.parent_joint);
  model.joints_ = std::move(tree.joints);
  model.joint_names_ = std::move(tree.joint_names);
  model.lower_ = Eigen::Map<Eigen::VectorXd>(tree.lower.data(), tree.lower.size());
  model.upper_ = Eigen::Map<Eigen::VectorXd>(tree.upper.data(), tree.upper.size());
  model.velocity_limit_ = Eigen::Map<Eigen::VectorXd>(tree.velocity.data(), tree.velocity.size());
  if (options.collision) {
    model.collision_shapes_ =
        CollisionShapesOf(*urdf_model, model.link_names_, capsules, base_dir, source, options, &model.warnings_);
  }
  return model;
}

int RobotModel::JointIndex(const std::string& name) const {
  for (int i = 0; i < dof(); ++i) {
    if (joint_names_[i] == name) return i;
  }
  return -1;
}

int RobotModel::LinkIndex(const std::string& name) const {
  for (int i = 0; i < static_cast<int>(link_names_.size()); ++i) {
    if (link_names_[i] == name) return i;
  }
  return -1;
}

bool RobotModel::WithinLimits(const Eigen::VectorXd& q, double tolerance) const {
  if (q.size() != dof()) throw std::invalid_argument("RobotModel::WithinLimits: wrong size");
  for (int i = 0; i < dof(); ++i) {
    if (q[i] < lower_[i] - tolerance || q[i] > upper_[i] + tolerance) return false;
  }
  return true;
}

namespace {

double JointValue(const RobotJoint& joint, const Eigen::VectorXd& q) {
  if (joint.dof_index < 0) return 0.0;
  return joint.mimic ? joint.mimic_multiplier * q[joint.dof_index] + joint.mimic_offset
                     : q[joint.dof_index];
}

Eigen::Isometry3d JointMotion(const RobotJoint& joint, double value) {
  Eigen::Isometry3d m = Eigen::Isometry3d::Identity();
  switch (joint.type) {
    case JointType::kRevolute:
    case JointType::kContinuous:
      m.linear() = Eigen::AngleAxisd(value, joint.axis).toRotationMatrix();
      break;
    case JointType::kPrismatic:
      m.translation() = value * joint.axis;
      break;
    case JointType::kFixed:
      break;
  }
  return m;
}

}  // namespace

std::vector<Eigen::Isometry3d> RobotModel::LinkPoses(const Eigen::VectorXd& q) const {
  if (q.size() != dof()) {
    throw std::invalid_argument("RobotModel::LinkPoses: q has " + std::to_string(q.size()) +
                                " entries, the model " + std::to_string(dof()));
  }
  std::vector<Eigen::Isometry3d> poses(link_names_.size(), Eigen::Isometry3d::Identity());
  // Links are in tree order, so a parent's pose is known before its child's.
  for (std::size_t l = 0; l < link_names_.size(); ++l) {
    const int j = parent_joint_[l];
    if (j < 0) continue;
    const RobotJoint& joint = joints_[j];
    poses[l] = poses[joint.parent_link] * joint.parent_from_joint *
               JointMotion(joint, JointValue(joint, q));
  }
  return poses;
}

Eigen::Isometry3d RobotModel::LinkPose(const Eigen::VectorXd& q, int link) const {
  return LinkPoses(q).at(link);
}

Eigen::MatrixXd RobotModel::Jacobian(const Eigen::VectorXd& q, int link,
                                     const Eigen::Vector3d& point_in_link) const {
  const auto poses = LinkPoses(q);
  const Eigen::Vector3d point = poses.at(link) * point_in_link;
  Eigen::MatrixXd jacobian = Eigen::MatrixXd::Zero(6, dof());
  for (int l = link; parent_joint_[l] >= 0; l = joints_[parent_joint_[l]].parent_link) {
    const RobotJoint& joint = joints_[parent_joint_[l]];
    if (joint.dof_index < 0) continue;
    const Eigen::Isometry3d world_from_joint = poses[joint.parent_link] * joint.parent_from_joint;
    const Eigen::Vector3d axis = world_from_joint.linear() * joint.axis;
    const double scale = joint.mimic ? joint.mimic_multiplier : 1.0;
    if (joint.type == JointType::kPrismatic) {
      jacobian.block<3, 1>(0, joint.dof_index) += scale * axis;
    } else {
      const Eigen::Vector3d origin = world_from_joint.translation();
      jacobian.block<3, 1>(0, joint.dof_index) += scale * axis.cross(point - origin);
      jacobian.block<3, 1>(3, joint.dof_index) += scale * axis;
    }
  }
  return jacobian;
}

std::vector<Eigen::Isometry3d> RobotModel::CollisionPoses(
    const std::vector<Eigen::Isometry3d>& world_from_link) const {
  std::vector<Eigen::Isometry3d> poses;
  poses.reserve(collision_shapes_.size());
  for (const auto& shape : collision_shapes_) {
    poses.push_back(world_from_link.at(shape.link) * shape.link_from_shape);
  }
  return poses;
}

}  // namespace demoplan
