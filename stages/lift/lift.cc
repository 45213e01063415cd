#include "stages/lift/lift.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>
#include <utility>

#include <CGAL/Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>
#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <nanoflann.hpp>

#include "common/error.h"
#include "common/format.h"

namespace demoplan {

bool LiftOptions::Check(std::string* error) const { return LiftParams().Check(*this, error); }

const ParamTable<LiftOptions>& LiftParams() {
  static const ParamTable<LiftOptions> table =
      ParamTable<LiftOptions>("lift")
          .Choice("planning.embedding", &LiftOptions::planning_embedding, PlanningEmbeddingChoices(),
                  kPlanningEmbeddingMeaning)
          .Double("merge_tolerance", &LiftOptions::merge_tolerance, 0.0, 1e-3,
                  "planning-space points closer than this fraction of the planning space's "
                  "extent become one vertex, their configurations averaged")
          .Int("project_k", &LiftOptions::project_k, 1, 1000,
               "demonstration samples nearest a configuration whose segments are searched "
               "for the nearest point of the demonstrated paths (the configuration's place "
               "in the planning space is that point's place on its session's embedded path)")
          .Int("kernel_k", &LiftOptions::kernel_k, 1, 1000,
               "branch lift: planning-space neighbours whose configurations are averaged "
               "(biweight kernel reaching the next neighbour)")
          .Double("branch_width", &LiftOptions::branch_width, 0.0, 1e9,
                  "branch lift: width (channel units) of the Gaussian gate on how much farther a "
                  "neighbour's configuration is from the previous lifted one than its "
                  "planning-space distance allows on one branch (times the map's stretch, the "
                  "90th percentile of joint-space over planning-space step along the "
                  "demonstrations), so that a lifted path keeps to its branch of the "
                  "one-to-many map; 0: four times the median joint-space step between "
                  "consecutive samples")
          .Double("start_tolerance_factor", &LiftOptions::start_tolerance_factor, 1.0, 1000.0,
                  "a start configuration counts as demonstrated within this many times the "
                  "larger of (the 99th percentile of the logged samples' distance, before "
                  "denoising, to the demonstrated paths) and (the median joint-space step "
                  "between consecutive samples) of the paths, or of a logged sample that "
                  "denoising moved farther than that; plan.start_tolerance > 0 overrides it");
  return table;
}

namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using VertexBase = CGAL::Triangulation_vertex_base_with_info_2<int, Kernel>;
using FaceBase = CGAL::Triangulation_face_base_with_info_2<int, Kernel>;
using Tds = CGAL::Triangulation_data_structure_2<VertexBase, FaceBase>;
using Delaunay = CGAL::Delaunay_triangulation_2<Kernel, Tds>;
using CgalPoint = Kernel::Point_2;

// Row-major points for nanoflann.
struct PointCloud {
  std::vector<double> values;
  std::size_t dims = 0;

  std::size_t kdtree_get_point_count() const { return dims == 0 ? 0 : values.size() / dims; }
  double kdtree_get_pt(std::size_t i, std::size_t d) const { return values[i * dims + d]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const {
    return false;
  }
};

PointCloud CloudOf(const Eigen::MatrixXd& m) {
  PointCloud cloud;
  cloud.dims = static_cast<std::size_t>(m.cols());
  cloud.values.resize(static_cast<std::size_t>(m.size()));
  for (Eigen::Index i = 0; i < m.rows(); ++i) {
    for (Eigen::Index d = 0; d < m.cols(); ++d) {
      cloud.values[static_cast<std::size_t>(i * m.cols() + d)] = m(i, d);
    }
  }
  return cloud;
}

using KdTree = nanoflann::KDTreeSingleIndexAdaptor<
    nanoflann::L2_Simple_Adaptor<double, PointCloud>, PointCloud, -1, std::uint32_t>;

// Inserts the vertices in stored order (CGAL sorts them spatially with a
// fixed seed, so the same vertices always give the same triangulation) and
// tags each vertex with its index.
void Triangulate(const Eigen::MatrixXd& coords, Delaunay* dt,
                 std::vector<Delaunay::Vertex_handle>* handles) {
  std::vector<std::pair<CgalPoint, int>> input;
  input.reserve(static_cast<std::size_t>(coords.rows()));
  for (Eigen::Index v = 0; v < coords.rows(); ++v) {
    input.emplace_back(CgalPoint(coords(v, 0), coords(v, 1)), static_cast<int>(v));
  }
  dt->insert(input.begin(), input.end());
  if (static_cast<Eigen::Index>(dt->number_of_vertices()) != coords.rows()) {
    throw std::logic_error("lift: triangulation vertices are not distinct");
  }
  handles->assign(static_cast<std::size_t>(coords.rows()), Delaunay::Vertex_handle());
  for (auto v = dt->finite_vertices_begin(); v != dt->finite_vertices_end(); ++v) {
    (*handles)[static_cast<std::size_t>(v->info())] = v;
  }
}

// The finite triangles, each counterclockwise with its smallest vertex first,
// sorted; tags every finite face with its index in that list.
std::vector<std::array<std::int32_t, 3>> CanonicalTriangles(Delaunay* dt) {
  std::vector<std::pair<std::array<std::int32_t, 3>, Delaunay::Face_handle>> faces;
  if (dt->dimension() == 2) {
    for (auto f = dt->finite_faces_begin(); f != dt->finite_faces_end(); ++f) {
      std::array<std::int32_t, 3> t = {f->vertex(0)->info(), f->vertex(1)->info(),
                                       f->vertex(2)->info()};
      const auto smallest = std::min_element(t.begin(), t.end());
      std::rotate(t.begin(), smallest, t.end());
      faces.emplace_back(t, f);
    }
  }
  std::sort(faces.begin(), faces.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<std::array<std::int32_t, 3>> triangles;
  triangles.reserve(faces.size());
  for (std::size_t i = 0; i < faces.size(); ++i) {
    faces[i].second->info() = static_cast<int>(i);
    triangles.push_back(faces[i].first);
  }
  return triangles;
}

double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

// Interpolation weights of p on the segment a-b (p on or near its line).
std::array<double, 2> SegmentWeights(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                                     const Eigen::Vector2d& p) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0.0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return {1.0 - t, t};
}

}  // namespace

struct LiftMap::Index {
  Delaunay dt;
  std::vector<Delaunay::Vertex_handle> handles;
  PointCloud vertex_cloud;
  std::unique_ptr<KdTree> vertex_tree;
  PointCloud configuration_cloud;
  std::unique_ptr<KdTree> configuration_tree;
  // Point -> its session and its index on the session's path.
  std::vector<int> session_of_point;
  std::vector<int> position_of_point;
  std::vector<int> point_of_vertex;  // one point merged into each vertex
  // Per session, the planning-space path length up to each of its samples.
  std::vector<std::vector<double>> arc;
  // Diagonal of the vertices' bounding box (the scale of hull tolerances).
  double extent = 0.0;
};

LiftMap::LiftMap(LiftMapData data) : data_(std::move(data)), index_(std::make_unique<Index>()) {
  if (data_.vertices() == 0 || data_.points() == 0) {
    throw std::logic_error("lift map without vertices");
  }
  Triangulate(data_.vertex_coords, &index_->dt, &index_->handles);
  const auto triangles = CanonicalTriangles(&index_->dt);
  if (index_->dt.dimension() != data_.dimension || triangles != data_.triangles) {
    throw InputError(data_.summary.empty() ? "liftmap" : "liftmap (" + data_.summary + ")",
                     "its stored triangles differ from the Delaunay triangulation of its "
                     "vertices; it was written by an incompatible demoplan, re-run the lift "
                     "stage");
  }
  index_->vertex_cloud = CloudOf(data_.vertex_coords);
  index_->extent =
      (data_.vertex_coords.colwise().maxCoeff() - data_.vertex_coords.colwise().minCoeff()).norm();
  index_->vertex_tree = std::make_unique<KdTree>(2, index_->vertex_cloud,
                                                 nanoflann::KDTreeSingleIndexAdaptorParams(10));
  index_->configuration_cloud = CloudOf(data_.point_configurations);
  index_->configuration_tree = std::make_unique<KdTree>(
      static_cast<int>(data_.channels()), index_->configuration_cloud,
      nanoflann::KDTreeSingleIndexAdaptorParams(10));
  index_->point_of_vertex.assign(static_cast<std::size_t>(data_.vertices()), -1);
  for (int p = data_.points() - 1; p >= 0; --p) {
    index_->point_of_vertex[static_cast<std::size_t>(data_.vertex_of_point[p])] = p;
  }
  index_->arc.resize(static_cast<std::size_t>(data_.sessions()));
  for (int s = 0; s < data_.sessions(); ++s) {
    auto& arc = index_->arc[s];
    double length = 0.0;
    for (auto k = data_.session_offsets[s]; k < data_.session_offsets[s + 1]; ++k) {
      if (k > data_.session_offsets[s]) {
        length += (data_.point_coords.row(data_.session_points[k]) -
                   data_.point_coords.row(data_.session_points[k - 1]))
                      .norm();
      }
      arc.push_back(length);
    }
  }
  index_->session_of_point.assign(static_cast<std::size_t>(data_.points()), -1);
  index_->position_of_point.assign(static_cast<std::size_t>(data_.points()), -1);
  for (int s = 0; s < data_.sessions(); ++s) {
    for (auto k = data_.session_offsets[s]; k < data_.session_offsets[s + 1]; ++k) {
      const auto p = static_cast<std::size_t>(data_.session_points[k]);
      index_->session_of_point[p] = s;
      index_->position_of_point[p] = static_cast<int>(k - data_.session_offsets[s]);
    }
  }
}

LiftMap LiftMap::FromArtifact(const Artifact& artifact) {
  return LiftMap(LiftMapData::FromArtifact(artifact));
}

LiftMap::~LiftMap() = default;
LiftMap::LiftMap(LiftMap&&) noexcept = default;
LiftMap& LiftMap::operator=(LiftMap&&) noexcept = default;

namespace {

// A point outside the convex hull but on a hull edge up to rounding (a
// place on a demonstration's path along the hull, interpolated) lies on that
// edge: interpolating between its two demonstrated configurations is no
// extrapolation. Searches the hull edges at `start`, the nearest vertex.
std::optional<Location> LocateOnHullEdge(const Delaunay& dt, Delaunay::Vertex_handle start,
                                         const Eigen::MatrixXd& coords, double extent,
                                         const Eigen::Vector2d& point) {
  if (dt.dimension() != 2) return std::nullopt;
  const double slack2 = std::pow(1e-9 * extent, 2);
  std::optional<Location> best;
  double best2 = slack2;
  auto face = dt.incident_faces(start);
  const auto done = face;
  do {
    if (!dt.is_infinite(face)) continue;
    const int inf = face->index(dt.infinite_vertex());
    const int a = face->vertex((inf + 1) % 3)->info();
    const int b = face->vertex((inf + 2) % 3)->info();
    const Eigen::Vector2d pa = coords.row(a).transpose();
    const Eigen::Vector2d pb = coords.row(b).transpose();
    const auto sw = SegmentWeights(pa, pb, point);
    const double d2 = (sw[0] * pa + sw[1] * pb - point).squaredNorm();
    if (d2 <= best2) {
      best2 = d2;
      Location at;
      at.triangle = face->neighbor(inf)->info();
      at.vertices = {a, b, -1};
      at.weights = {sw[0], sw[1], 0.0};
      best = at;
    }
  } while (++face != done);
  return best;
}

// A point on vertex `v`: that vertex alone, in one of its finite triangles.
Location LocateAtVertex(const Delaunay& dt, Delaunay::Vertex_handle v) {
  Location location;
  location.vertices = {v->info(), -1, -1};
  location.weights = {1.0, 0.0, 0.0};
  if (dt.dimension() == 2) {
    auto face = dt.incident_faces(v);
    const auto done = face;
    do {
      if (!dt.is_infinite(face)) {
        location.triangle = face->info();
        break;
      }
    } while (++face != done);
  }
  return location;
}

// A sliver whose area rounds to zero: weights along its longest edge.
std::array<double, 3> SliverWeights(const std::array<Eigen::Vector2d, 3>& corners,
                                    const Eigen::Vector2d& point) {
  int longest = 0;
  double longest2 = -1.0;
  for (int i = 0; i < 3; ++i) {
    const double len2 = (corners[(i + 1) % 3] - corners[(i + 2) % 3]).squaredNorm();
    if (len2 > longest2) {
      longest2 = len2;
      longest = i;
    }
  }
  const auto sw = SegmentWeights(corners[(longest + 1) % 3], corners[(longest + 2) % 3], point);
  std::array<double, 3> w = {0.0, 0.0, 0.0};
  w[(longest + 1) % 3] = sw[0];
  w[(longest + 2) % 3] = sw[1];
  return w;
}

// A point in (or on) finite face `f`: its barycentric weights.
Location LocateInTriangle(Delaunay::Face_handle f, const Eigen::MatrixXd& coords,
                          const Eigen::Vector2d& point) {
  Location location;
  std::array<int, 3> v = {f->vertex(0)->info(), f->vertex(1)->info(), f->vertex(2)->info()};
  const Eigen::Vector2d a = coords.row(v[0]).transpose();
  const Eigen::Vector2d b = coords.row(v[1]).transpose();
  const Eigen::Vector2d c = coords.row(v[2]).transpose();
  const double area = Cross(b - a, c - a);
  std::array<double, 3> w = {Cross(b - point, c - point) / area,
                             Cross(c - point, a - point) / area,
                             Cross(a - point, b - point) / area};
  location.triangle = f->info();
  location.vertices = v;
  if (!(area > 0.0) || !std::isfinite(w[0] + w[1] + w[2])) w = SliverWeights({a, b, c}, point);
  // The exact locate put the point inside or on the triangle; clear the
  // rounding noise so the weights are a convex combination.
  double sum = 0.0;
  for (double& x : w) {
    x = std::max(x, 0.0);
    sum += x;
  }
  for (double& x : w) x /= sum;
  location.weights = w;
  return location;
}

}  // namespace

std::optional<Location> LiftMap::Locate(const Eigen::Vector2d& point) const {
  if (!point.allFinite()) return std::nullopt;
  const Delaunay& dt = index_->dt;
  const Eigen::MatrixXd& coords = data_.vertex_coords;
  if (dt.dimension() == 0) {
    // One vertex: only the point itself lifts.
    if (point.x() != coords(0, 0) || point.y() != coords(0, 1)) return std::nullopt;
    Location location;
    location.vertices = {0, -1, -1};
    location.weights = {1.0, 0.0, 0.0};
    return location;
  }
  // Start the walk at the nearest vertex: a few steps instead of O(sqrt V).
  std::uint32_t nearest = 0;
  double nearest_dist2 = 0.0;
  index_->vertex_tree->knnSearch(point.data(), 1, &nearest, &nearest_dist2);
  const Delaunay::Vertex_handle start = index_->handles[nearest];

  Delaunay::Locate_type type;
  int li = 0;
  const CgalPoint p(point.x(), point.y());
  Delaunay::Face_handle f = dt.locate(p, type, li, start->face());
  if (type == Delaunay::OUTSIDE_AFFINE_HULL) return std::nullopt;
  if (type == Delaunay::OUTSIDE_CONVEX_HULL) {
    return LocateOnHullEdge(dt, start, coords, index_->extent, point);
  }
  if (type == Delaunay::VERTEX) return LocateAtVertex(dt, f->vertex(li));
  if (dt.dimension() == 1) {
    // Collinear vertices: f is an edge of the line.
    const int a = f->vertex(0)->info();
    const int b = f->vertex(1)->info();
    const auto w = SegmentWeights(coords.row(a).transpose(), coords.row(b).transpose(), point);
    Location location;
    location.vertices = {a, b, -1};
    location.weights = {w[0], w[1], 0.0};
    return location;
  }
  // On a hull edge: the edge's finite face.
  if (type == Delaunay::EDGE && dt.is_infinite(f)) f = f->neighbor(li);
  return LocateInTriangle(f, coords, point);
}

std::optional<Eigen::VectorXd> LiftMap::Lift(const Eigen::Vector2d& point) const {
  const auto location = Locate(point);
  if (!location) return std::nullopt;
  Eigen::VectorXd q = Eigen::VectorXd::Zero(channels());
  for (int i = 0; i < 3; ++i) {
    if (location->vertices[i] < 0 || location->weights[i] == 0.0) continue;
    q += location->weights[i] * data_.vertex_configurations.row(location->vertices[i]).transpose();
  }
  return q;
}

Eigen::VectorXd LiftMap::LiftOrThrow(const Eigen::Vector2d& point, const std::string& where) const {
  auto q = Lift(point);
  if (!q) {
    std::ostringstream text;
    text << "planning-space point (" << point.x() << ", " << point.y()
         << ") is outside the triangulation of the demonstrations: not liftable";
    throw InputError(where, text.str());
  }
  return *q;
}

Projection LiftMap::Project(const Eigen::VectorXd& q) const {
  if (q.size() != channels()) {
    throw InputError("configuration", "has " + std::to_string(q.size()) + " values, expected " +
                                          std::to_string(channels()) + " channels");
  }
  if (!q.allFinite()) throw InputError("configuration", "has a value that is not a finite number");
  const int k = std::min(data_.project_k, data_.points());
  std::vector<std::uint32_t> ids(static_cast<std::size_t>(k));
  std::vector<double> dist2(static_cast<std::size_t>(k));
  const auto found = index_->configuration_tree->knnSearch(q.data(), static_cast<std::size_t>(k),
                                                           ids.data(), dist2.data());
  ids.resize(found);
  Projection projection;
  projection.nearest_distance = std::sqrt(dist2.front());
  // The nearest point of the demonstrated paths: on a segment next to one of
  // the nearest samples (the nearest point of a polyline lies on a segment
  // whose nearer end is among the nearest samples, but for pathological
  // spacing; the candidates make that margin).
  double best2 = std::numeric_limits<double>::infinity();
  const Eigen::MatrixXd& configs = data_.point_configurations;
  for (const std::uint32_t id : ids) {
    const int s = index_->session_of_point[id];
    const int pos = index_->position_of_point[id];
    const std::int64_t base = data_.session_offsets[s];
    const int length = static_cast<int>(data_.session_offsets[s + 1] - base);
    const auto consider = [&](int seg) {
      const auto a = data_.session_points[base + seg];
      const auto b = data_.session_points[base + std::min(seg + 1, length - 1)];
      const Eigen::VectorXd ab = (configs.row(b) - configs.row(a)).transpose();
      const double len2 = ab.squaredNorm();
      const double t = len2 > 0.0
                           ? std::clamp((q - configs.row(a).transpose()).dot(ab) / len2, 0.0, 1.0)
                           : 0.0;
      const Eigen::VectorXd at = configs.row(a).transpose() + t * ab;
      const double d2 = (q - at).squaredNorm();
      if (d2 < best2) {
        best2 = d2;
        projection.session = s;
        projection.position = seg + t;
        projection.on_path = at;
        projection.point = data_.point_coords.row(a).transpose() +
                           t * (data_.point_coords.row(b) - data_.point_coords.row(a)).transpose();
      }
    };
    if (pos > 0) consider(pos - 1);
    consider(std::min(pos, std::max(length - 2, 0)));
  }
  projection.residual = std::sqrt(best2);
  return projection;
}

Eigen::VectorXd LiftMap::LiftOnBranch(const Eigen::Vector2d& point,
                                      const Eigen::VectorXd& reference) const {
  return KernelLift(point, &reference);
}

Eigen::VectorXd LiftMap::LiftOnDominantBranch(const Eigen::Vector2d& point) const {
  Eigen::VectorXd q = KernelLift(point, nullptr);
  for (int step = 0; step < 5; ++step) q = KernelLift(point, &q);
  return q;
}

Eigen::VectorXd LiftMap::KernelLift(const Eigen::Vector2d& point,
                                    const Eigen::VectorXd* reference) const {
  const int k = std::min(data_.kernel_k + 1, data_.vertices());
  std::vector<std::uint32_t> ids(static_cast<std::size_t>(k));
  std::vector<double> dist2(static_cast<std::size_t>(k));
  const auto found =
      index_->vertex_tree->knnSearch(point.data(), static_cast<std::size_t>(k), ids.data(),
                                     dist2.data());
  const auto& configs = data_.vertex_configurations;
  // Support of the biweight: the distance of the neighbour after the
  // kernel_k nearest, so that a point entering the neighbourhood enters at
  // weight 0 (continuity). With fewer vertices, every vertex at a weight.
  const bool all = static_cast<int>(found) <= data_.kernel_k;
  const std::size_t used = all ? found : found - 1;
  const double support2 = all ? 4.0 * dist2[found - 1] : dist2[found - 1];
  std::vector<double> w(used, 1.0), gap2(used, 0.0);
  double nearest_gap2 = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < used; ++i) {
    if (support2 > 0.0) {
      const double r2 = dist2[i] / support2;
      w[i] = r2 < 1.0 ? (1.0 - r2) * (1.0 - r2) : 0.0;
    }
    if (reference != nullptr) {
      // How far the neighbour's configuration is from the reference beyond
      // what its distance in the plane allows on one branch (the map's
      // stretch along the demonstrations): a neighbour on another branch is
      // close in the plane but far in joint space.
      const double excess = (configs.row(ids[i]).transpose() - *reference).norm() -
                            data_.stretch * std::sqrt(dist2[i]);
      gap2[i] = excess > 0.0 ? excess * excess : 0.0;
    }
    if (w[i] > 0.0) nearest_gap2 = std::min(nearest_gap2, gap2[i]);
  }
  const double width2 =
      reference != nullptr ? 2.0 * data_.branch_width * data_.branch_width : 0.0;
  // Local linear regression (Cleveland & Devlin 1988, LOESS) with these
  // weights: q(x) = a + B (x_i - x) fitted by weighted least squares, the
  // lift being a. Unlike the weighted mean it interpolates across the gap
  // between two demonstrations and reproduces affine maps exactly (like the
  // paper's barycentric weights). A small ridge on B keeps it defined where
  // the neighbours are collinear (a thin strip), where it falls back to the
  // weighted mean across the strip.
  Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
  std::vector<double> weight(used, 0.0);
  for (std::size_t i = 0; i < used; ++i) {
    if (w[i] <= 0.0) continue;
    // Relative to the nearest branch, so that a far reference does not
    // underflow every weight.
    const double gate = width2 > 0.0 ? std::exp(-(gap2[i] - nearest_gap2) / width2) : 1.0;
    weight[i] = w[i] * gate;
    const Eigen::Vector3d u(1.0, data_.vertex_coords(ids[i], 0) - point.x(),
                            data_.vertex_coords(ids[i], 1) - point.y());
    normal += weight[i] * u * u.transpose();
  }
  if (!(normal(0, 0) > 0.0)) return configs.row(ids[0]).transpose();
  const double ridge = 1e-3 * (normal(1, 1) + normal(2, 2)) + 1e-300;
  normal(1, 1) += ridge;
  normal(2, 2) += ridge;
  const Eigen::Vector3d e = normal.ldlt().solve(Eigen::Vector3d::UnitX());
  Eigen::VectorXd q = Eigen::VectorXd::Zero(channels());
  double sum = 0.0;
  for (std::size_t i = 0; i < used; ++i) {
    if (weight[i] <= 0.0) continue;
    const double l = weight[i] * (e(0) + e(1) * (data_.vertex_coords(ids[i], 0) - point.x()) +
                                  e(2) * (data_.vertex_coords(ids[i], 1) - point.y()));
    q += l * configs.row(ids[i]).transpose();
    sum += l;
  }
  if (!(std::abs(sum) > 0.0) || !q.allFinite()) return configs.row(ids[0]).transpose();
  return q / sum;
}

namespace {

// `rows` (one per map point) at a position along a session (sample index
// plus the fraction of the way to the next), linear between the two samples.
template <typename Matrix>
Eigen::VectorXd AlongSession(const LiftMapData& d, const Matrix& rows, int session, double position) {
  const std::int64_t base = d.session_offsets[session];
  const int length = static_cast<int>(d.session_offsets[session + 1] - base);
  const double clamped = std::clamp(position, 0.0, static_cast<double>(length - 1));
  const int i = std::min(static_cast<int>(clamped), std::max(length - 2, 0));
  const double t = clamped - i;
  const auto a = d.session_points[base + i];
  const auto b = d.session_points[base + std::min(i + 1, length - 1)];
  return ((1.0 - t) * rows.row(a) + t * rows.row(b)).transpose();
}

}  // namespace

Eigen::VectorXd LiftMap::ConfigurationAt(int session, double position) const {
  return AlongSession(data_, data_.point_configurations, session, position);
}

Eigen::Vector2d LiftMap::PointAt(int session, double position) const {
  return AlongSession(data_, data_.point_coords, session, position);
}

double LiftMap::Follow(int session, double from, const Eigen::Vector2d& point,
                       double ahead_cost) const {
  const std::int64_t base = data_.session_offsets[session];
  const int length = static_cast<int>(data_.session_offsets[session + 1] - base);
  if (length < 2) return 0.0;
  const auto& arc = index_->arc[session];
  const double start = std::clamp(from, 0.0, static_cast<double>(length - 1));
  const int first = std::min(static_cast<int>(start), length - 2);
  const double arc0 = arc[first] + (start - first) * (arc[first + 1] - arc[first]);
  double best = start, best_cost = std::numeric_limits<double>::infinity();
  for (int i = first; i + 1 < length; ++i) {
    // Skipped path alone already costs more than the best: stop.
    if (ahead_cost * (arc[i] - arc0) > best_cost) break;
    const Eigen::Vector2d a = data_.point_coords.row(data_.session_points[base + i]).transpose();
    const Eigen::Vector2d b = data_.point_coords.row(data_.session_points[base + i + 1]).transpose();
    const Eigen::Vector2d ab = b - a;
    const double len2 = ab.squaredNorm();
    double t = len2 > 0.0 ? std::clamp((point - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
    if (i == first) t = std::max(t, start - first);
    const double along = arc[i] + t * (arc[i + 1] - arc[i]);
    const double cost = (a + t * ab - point).norm() + ahead_cost * (along - arc0);
    if (cost < best_cost) best_cost = cost, best = i + t;
  }
  return best;
}

std::pair<int, double> LiftMap::NearestPlace(const Eigen::Vector2d& point) const {
  std::uint32_t nearest = 0;
  double dist2 = 0.0;
  index_->vertex_tree->knnSearch(point.data(), 1, &nearest, &dist2);
  const int p = index_->point_of_vertex[nearest];
  return {index_->session_of_point[p], static_cast<double>(index_->position_of_point[p])};
}

Eigen::VectorXd LiftMap::NearestConfiguration(const Eigen::Vector2d& point) const {
  std::uint32_t nearest = 0;
  double dist2 = 0.0;
  index_->vertex_tree->knnSearch(point.data(), 1, &nearest, &dist2);
  return data_.vertex_configurations.row(nearest).transpose();
}

double LiftMap::OffPathDistance(const Eigen::VectorXd& q) const {
  double best2 = std::numeric_limits<double>::infinity();
  for (Eigen::Index i = 0; i < data_.off_path_configurations.rows(); ++i) {
    best2 = std::min(best2, (data_.off_path_configurations.row(i) - q.transpose()).squaredNorm());
  }
  return std::sqrt(best2);
}

bool LiftMap::NearDemonstration(const Eigen::Vector2d& point, double reach) const {
  if (!point.allFinite()) return false;
  std::uint32_t nearest = 0;
  double dist2 = 0.0;
  index_->vertex_tree->knnSearch(point.data(), 1, &nearest, &dist2);
  return dist2 <= reach * reach;
}

namespace {

// The sessions' embedded paths: for every session with embedded points, the
// points in time order.
void RecordSessionPaths(const Trajectories& trajectories, LiftMapData* d) {
  const std::vector<int> session_of_row = trajectories.SessionOfSample();
  std::vector<std::vector<std::pair<std::int64_t, std::int64_t>>> by_session(
      trajectories.sessions.size());
  for (int i = 0; i < d->points(); ++i) {
    const auto row = d->point_row[static_cast<std::size_t>(i)];
    by_session[static_cast<std::size_t>(session_of_row[row])].push_back({row, i});
  }
  d->session_ids.clear();
  d->session_offsets.assign(1, 0);
  d->session_points.clear();
  for (std::size_t s = 0; s < by_session.size(); ++s) {
    auto& points = by_session[s];
    if (points.empty()) continue;
    std::sort(points.begin(), points.end());
    d->session_ids.push_back(trajectories.sessions[s].id);
    for (const auto& [row, i] : points) d->session_points.push_back(i);
    d->session_offsets.push_back(static_cast<std::int64_t>(d->session_points.size()));
  }
  std::vector<double> steps;
  for (int s = 0; s < d->sessions(); ++s) {
    for (auto k = d->session_offsets[s] + 1; k < d->session_offsets[s + 1]; ++k) {
      steps.push_back((d->point_configurations.row(d->session_points[k]) -
                       d->point_configurations.row(d->session_points[k - 1]))
                          .norm());
    }
  }
  std::vector<double> stretch;
  for (int s = 0; s < d->sessions(); ++s) {
    for (auto k = d->session_offsets[s] + 1; k < d->session_offsets[s + 1]; ++k) {
      const auto a = d->session_points[k - 1], b = d->session_points[k];
      const double planar = (d->point_coords.row(b) - d->point_coords.row(a)).norm();
      if (planar > 0.0) {
        stretch.push_back((d->point_configurations.row(b) - d->point_configurations.row(a)).norm() /
                          planar);
      }
    }
  }
  if (!stretch.empty()) {
    auto at = stretch.begin() + static_cast<std::ptrdiff_t>(0.9 * (stretch.size() - 1));
    std::nth_element(stretch.begin(), at, stretch.end());
    d->stretch = *at;
  }
  if (!steps.empty()) {
    d->largest_step = *std::max_element(steps.begin(), steps.end());
    auto middle = steps.begin() + static_cast<std::ptrdiff_t>(steps.size() / 2);
    std::nth_element(steps.begin(), middle, steps.end());
    d->sample_spacing = *middle;
  }
}

// How far each session's logged samples (before denoising) lie from its
// embedded path: for a sample at time t, the nearest point of the path's
// segments around t (the denoised samples keep the logged clock). An upper
// bound on the distance to the nearest demonstrated path, which is what a
// start is measured by.
void MeasureLoggedDistances(const Trajectories& denoised, const Trajectories& logged,
                            LiftMapData* d, std::vector<double>* all,
                            std::vector<Eigen::VectorXd>* samples) {
  d->logged_distance.assign(static_cast<std::size_t>(d->sessions()), 0.0);
  std::map<std::string, const Session*> raw;
  for (const Session& s : logged.sessions) raw[s.id] = &s;
  const std::vector<int> offsets = denoised.SessionOffsets();
  const std::vector<int> session_of_row = denoised.SessionOfSample();
  const auto& configs = d->point_configurations;
  for (int s = 0; s < d->sessions(); ++s) {
    const auto it = raw.find(d->session_ids[s]);
    if (it == raw.end() || it->second->q.cols() != d->channels()) continue;
    const Session& log = *it->second;
    const std::int64_t base = d->session_offsets[s];
    const int length = static_cast<int>(d->session_offsets[s + 1] - base);
    std::vector<double> time(static_cast<std::size_t>(length));
    for (int j = 0; j < length; ++j) {
      const auto row = d->point_row[d->session_points[base + j]];
      const Session& session = denoised.sessions[session_of_row[row]];
      time[j] = session.time_s(row - offsets[session_of_row[row]]);
    }
    double largest = 0.0;
    for (Eigen::Index i = 0; i < log.q.rows(); ++i) {
      const Eigen::VectorXd q = log.q.row(i).transpose();
      const int at = static_cast<int>(std::upper_bound(time.begin(), time.end(), log.time_s(i)) -
                                      time.begin());
      double best2 = std::numeric_limits<double>::infinity();
      for (int j = std::max(0, at - 4); j <= std::min(length - 1, at + 3); ++j) {
        const Eigen::VectorXd a = configs.row(d->session_points[base + j]).transpose();
        const Eigen::VectorXd b =
            configs.row(d->session_points[base + std::min(j + 1, length - 1)]).transpose();
        const Eigen::VectorXd ab = b - a;
        const double len2 = ab.squaredNorm();
        const double t = len2 > 0.0 ? std::clamp((q - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
        best2 = std::min(best2, (q - a - t * ab).squaredNorm());
      }
      largest = std::max(largest, std::sqrt(best2));
      all->push_back(std::sqrt(best2));
      samples->push_back(q);
    }
    d->logged_distance[s] = largest;
  }
}

// The embedding the plans are made in; InputError unless it has finite
// 2-D coordinates for every point.
const MethodEmbedding& PlanningEmbedding(const Embeddings& embeddings, const LiftOptions& options) {
  auto it = embeddings.methods.find(options.planning_embedding);
  if (it == embeddings.methods.end()) {
    throw InputError("planning.embedding",
                     "the embedding artifact has no '" + options.planning_embedding + "' embedding");
  }
  const MethodEmbedding& method = it->second;
  if (method.coords.cols() < 2) {
    throw InputError("planning.embedding", "the '" + options.planning_embedding +
                                               "' embedding has " +
                                               std::to_string(method.coords.cols()) +
                                               " dimension(s); planning needs 2 (embed.dims >= 2)");
  }
  const Eigen::Index n = method.coords.rows();
  if (n == 0 || static_cast<Eigen::Index>(method.point_index.size()) != n) {
    throw InputError("planning.embedding",
                     "the '" + options.planning_embedding + "' embedding has no points");
  }
  if (!method.coords.leftCols(2).allFinite()) {
    throw InputError("planning.embedding", "the '" + options.planning_embedding +
                                               "' embedding has non-finite coordinates");
  }
  return method;
}

// Each embedded point's planning-space place and the configuration of the
// trajectory sample it embeds.
LiftMapData EmbeddedPoints(const MethodEmbedding& method, const Trajectories& trajectories,
                           const LiftOptions& options) {
  const Eigen::Index n = method.coords.rows();
  const Eigen::MatrixXd stacked = trajectories.Stacked();
  LiftMapData d;
  d.embedding = options.planning_embedding;
  d.channel_names = trajectories.channel_names;
  d.project_k = options.project_k;
  d.kernel_k = options.kernel_k;
  d.point_coords = method.coords.leftCols(2);
  d.point_configurations.resize(n, stacked.cols());
  d.point_row = method.point_index;
  for (Eigen::Index i = 0; i < n; ++i) {
    const std::int64_t row = method.point_index[static_cast<std::size_t>(i)];
    if (row < 0 || row >= stacked.rows()) {
      throw InputError("planning.embedding",
                       "embedded point " + std::to_string(i) + " refers to trajectory row " +
                           std::to_string(row) + ", but the trajectories have " +
                           std::to_string(stacked.rows()) + " samples");
    }
    d.point_configurations.row(i) = stacked.row(row);
  }
  return d;
}

// Merge points within the tolerance, greedily in point order: each vertex
// sits at its first point, so vertices stay more than the tolerance apart.
// Sets the merge distance and each point's vertex; returns each vertex's
// first point.
std::vector<std::int64_t> MergeNearbyPoints(const LiftOptions& options, LiftMapData* d) {
  const Eigen::Index n = d->point_coords.rows();
  const Eigen::Vector2d extent =
      d->point_coords.colwise().maxCoeff() - d->point_coords.colwise().minCoeff();
  d->merge_distance = options.merge_tolerance * extent.norm();
  const double radius2 = d->merge_distance * d->merge_distance;
  PointCloud cloud = CloudOf(d->point_coords);
  KdTree tree(2, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10));
  d->vertex_of_point.assign(static_cast<std::size_t>(n), -1);
  std::vector<std::int64_t> representative;
  std::vector<std::pair<std::uint32_t, double>> near;
  nanoflann::SearchParams search;
  search.sorted = false;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (d->vertex_of_point[static_cast<std::size_t>(i)] >= 0) continue;
    const auto v = static_cast<std::int64_t>(representative.size());
    representative.push_back(i);
    d->vertex_of_point[static_cast<std::size_t>(i)] = v;
    const double query[2] = {d->point_coords(i, 0), d->point_coords(i, 1)};
    // nanoflann keeps strictly smaller distances; a zero tolerance still
    // merges exact duplicates.
    tree.radiusSearch(query, std::max(radius2, std::numeric_limits<double>::min()), near, search);
    for (const auto& [j, dist2] : near) {
      if (dist2 <= radius2 && d->vertex_of_point[j] < 0) d->vertex_of_point[j] = v;
    }
  }
  return representative;
}

// The vertices: at their first point, with the mean configuration of the
// points merged into them.
void PlaceVertices(const std::vector<std::int64_t>& representative, LiftMapData* d) {
  const Eigen::Index n = d->point_coords.rows();
  const auto vertex_count = static_cast<Eigen::Index>(representative.size());
  d->vertex_coords.resize(vertex_count, 2);
  d->vertex_configurations = Eigen::MatrixXd::Zero(vertex_count, d->point_configurations.cols());
  d->vertex_members.assign(static_cast<std::size_t>(vertex_count), 0);
  for (Eigen::Index v = 0; v < vertex_count; ++v) {
    d->vertex_coords.row(v) = d->point_coords.row(representative[static_cast<std::size_t>(v)]);
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto v = d->vertex_of_point[static_cast<std::size_t>(i)];
    d->vertex_configurations.row(v) += d->point_configurations.row(i);
    ++d->vertex_members[static_cast<std::size_t>(v)];
  }
  for (Eigen::Index v = 0; v < vertex_count; ++v) {
    d->vertex_configurations.row(v) /= static_cast<double>(d->vertex_members[static_cast<std::size_t>(v)]);
  }
}

// What the triangulation made of the points; warns when it is degenerate.
std::string TriangulationSummary(const LiftMapData& d, const LiftOptions& options, Reporter& reporter) {
  const Eigen::Index n = d.point_coords.rows();
  const Eigen::Index vertex_count = d.vertex_coords.rows();
  const long long merged = static_cast<long long>(n - vertex_count);
  std::string summary = "triangulated " + WithThousands(vertex_count) + " vertices from " + WithThousands(n) +
                        " " + options.planning_embedding + " points (" + WithThousands(merged) +
                        " duplicate" + (merged == 1 ? "" : "s") + " merged) into " +
                        WithThousands(static_cast<long long>(d.triangles.size())) + " triangles";
  if (d.dimension == 1) {
    summary += "; the points are collinear: only points on their line lift";
    reporter.Warn("lift: the planning-space points are collinear; only points on their line lift");
  } else if (d.dimension == 0) {
    summary += "; all points coincide: only that point lifts";
    reporter.Warn("lift: every planning-space point coincides; only that point lifts");
  }
  return summary;
}

// The start tolerance and the logged samples kept as demonstrated
// configurations of their own, from the logged samples' distances to the
// demonstrated paths (`measured`: there were logged samples to measure).
// The tolerance comes from their bulk (99th percentile); the few that
// denoising moved farther (a fast excursion smoothed away, a replaced
// glitch) are kept. Returns the tolerances' part of the summary.
std::string SetStartTolerance(const LiftOptions& options, const std::vector<double>& distances,
                              const std::vector<Eigen::VectorXd>& logged_samples, bool measured,
                              LiftMapData* d) {
  double logged_typical = 0.0;
  if (!distances.empty()) {
    std::vector<double> sorted = distances;
    auto at = sorted.begin() + static_cast<std::ptrdiff_t>(0.99 * (sorted.size() - 1));
    std::nth_element(sorted.begin(), at, sorted.end());
    logged_typical = *at;
  }
  d->start_tolerance = options.start_tolerance_factor * std::max(logged_typical, d->sample_spacing);
  if (!(d->start_tolerance > 0.0)) d->start_tolerance = std::numeric_limits<double>::min();
  std::vector<Eigen::VectorXd> off_path;
  for (std::size_t i = 0; i < distances.size(); ++i) {
    if (distances[i] > d->start_tolerance) off_path.push_back(logged_samples[i]);
  }
  d->off_path_configurations.resize(static_cast<Eigen::Index>(off_path.size()), d->channels());
  for (std::size_t i = 0; i < off_path.size(); ++i) {
    d->off_path_configurations.row(static_cast<Eigen::Index>(i)) = off_path[i].transpose();
  }
  std::ostringstream rule;
  rule.precision(4);
  rule << options.start_tolerance_factor << " x max(99th percentile of the logged samples' "
       << "distance to the demonstrated paths " << logged_typical
       << (measured ? "" : " (not measured)") << ", median step between samples "
       << d->sample_spacing << "), of the paths or of one of the "
       << d->off_path_configurations.rows() << " logged samples denoising moved farther";
  d->tolerance_rule = rule.str();
  std::ostringstream text;
  text.precision(3);
  text << "; start tolerance " << d->start_tolerance << ", branch width " << d->branch_width;
  return text.str();
}

}  // namespace

LiftMapData BuildLiftMap(const Embeddings& embeddings, const Trajectories& trajectories,
                         const Trajectories* logged, const LiftOptions& options,
                         Reporter& reporter) {
  const MethodEmbedding& method = PlanningEmbedding(embeddings, options);
  LiftMapData d = EmbeddedPoints(method, trajectories, options);
  reporter.Progress(0.1, "merging duplicate planning-space points");
  PlaceVertices(MergeNearbyPoints(options, &d), &d);
  reporter.Progress(0.4, "triangulating the planning space");

  Delaunay dt;
  std::vector<Delaunay::Vertex_handle> handles;
  Triangulate(d.vertex_coords, &dt, &handles);
  d.dimension = dt.dimension();
  d.triangles = CanonicalTriangles(&dt);
  std::string summary = TriangulationSummary(d, options, reporter);

  reporter.Progress(0.7, "measuring the logged samples against the demonstrated paths");
  RecordSessionPaths(trajectories, &d);
  d.logged_distance.assign(static_cast<std::size_t>(d.sessions()), 0.0);
  std::vector<double> distances;
  std::vector<Eigen::VectorXd> logged_samples;
  if (logged != nullptr) {
    MeasureLoggedDistances(trajectories, *logged, &d, &distances, &logged_samples);
  }
  d.branch_width = options.branch_width > 0.0 ? options.branch_width : 2.0 * d.sample_spacing;
  summary += SetStartTolerance(options, distances, logged_samples, logged != nullptr, &d);
  d.summary = summary;
  reporter.Progress(1.0, "lift map built");
  return d;
}

}  // namespace demoplan
