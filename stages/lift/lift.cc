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
#include <nanoflann.hpp>

#include "schemas/error.h"
#include "schemas/format.h"

namespace demoplan {

bool LiftOptions::Check(std::string* error) const {
  if (planning_embedding != "svd" && planning_embedding != "isomap" &&
      planning_embedding != "stisomap") {
    *error = "planning.embedding = '" + planning_embedding + "': must be svd, isomap or stisomap";
    return false;
  }
  if (!(merge_tolerance >= 0.0 && merge_tolerance <= 1e-3)) {
    *error = "lift.merge_tolerance = " + std::to_string(merge_tolerance) +
             ": must be in [0, 0.001]";
    return false;
  }
  if (project_k < 1) {
    *error = "lift.project_k = " + std::to_string(project_k) + ": must be >= 1";
    return false;
  }
  if (!(project_reg > 0.0)) {
    *error = "lift.project_reg = " + std::to_string(project_reg) + ": must be > 0";
    return false;
  }
  return true;
}

const ParamTable<LiftOptions>& LiftParams() {
  static const ParamTable<LiftOptions> table =
      ParamTable<LiftOptions>("lift")
          .Choice("planning.embedding", &LiftOptions::planning_embedding, PlanningEmbeddingChoices(),
                  kPlanningEmbeddingMeaning)
          .Double("merge_tolerance", &LiftOptions::merge_tolerance, 0.0, 1e-3,
                  "planning-space points closer than this fraction of the planning space's "
                  "extent become one vertex, their configurations averaged")
          .Int("project_k", &LiftOptions::project_k, 1, 1000,
               "configuration-space neighbours used to project a configuration into the "
               "planning space")
          .Double("project_reg", &LiftOptions::project_reg, 1e-12, 10.0,
                  "regularisation of the projection's reconstruction weights, as a fraction "
                  "of the local Gram matrix's trace (LLE)");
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
  index_->vertex_tree = std::make_unique<KdTree>(2, index_->vertex_cloud,
                                                 nanoflann::KDTreeSingleIndexAdaptorParams(10));
  index_->configuration_cloud = CloudOf(data_.point_configurations);
  index_->configuration_tree = std::make_unique<KdTree>(
      static_cast<int>(data_.channels()), index_->configuration_cloud,
      nanoflann::KDTreeSingleIndexAdaptorParams(10));
}

LiftMap LiftMap::FromArtifact(const Artifact& artifact) {
  return LiftMap(LiftMapData::FromArtifact(artifact));
}

LiftMap::~LiftMap() = default;
LiftMap::LiftMap(LiftMap&&) noexcept = default;
LiftMap& LiftMap::operator=(LiftMap&&) noexcept = default;

std::optional<Location> LiftMap::Locate(const Eigen::Vector2d& point) const {
  if (!point.allFinite()) return std::nullopt;
  const Delaunay& dt = index_->dt;
  Location location;
  if (dt.dimension() == 0) {
    // One vertex: only the point itself lifts.
    if (point.x() != data_.vertex_coords(0, 0) || point.y() != data_.vertex_coords(0, 1)) {
      return std::nullopt;
    }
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
  if (type == Delaunay::OUTSIDE_CONVEX_HULL || type == Delaunay::OUTSIDE_AFFINE_HULL) {
    return std::nullopt;
  }
  if (type == Delaunay::VERTEX) {
    const Delaunay::Vertex_handle v = f->vertex(li);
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
  if (dt.dimension() == 1) {
    // Collinear vertices: f is an edge of the line.
    const int a = f->vertex(0)->info();
    const int b = f->vertex(1)->info();
    const auto w = SegmentWeights(data_.vertex_coords.row(a).transpose(),
                                  data_.vertex_coords.row(b).transpose(), point);
    location.vertices = {a, b, -1};
    location.weights = {w[0], w[1], 0.0};
    return location;
  }
  if (type == Delaunay::EDGE && dt.is_infinite(f)) {
    const Delaunay::Face_handle mirror = f->neighbor(li);
    li = mirror->index(f);
    f = mirror;
  }
  std::array<int, 3> v = {f->vertex(0)->info(), f->vertex(1)->info(), f->vertex(2)->info()};
  const Eigen::Vector2d a = data_.vertex_coords.row(v[0]).transpose();
  const Eigen::Vector2d b = data_.vertex_coords.row(v[1]).transpose();
  const Eigen::Vector2d c = data_.vertex_coords.row(v[2]).transpose();
  const double area = Cross(b - a, c - a);
  std::array<double, 3> w = {Cross(b - point, c - point) / area,
                             Cross(c - point, a - point) / area,
                             Cross(a - point, b - point) / area};
  location.triangle = f->info();
  location.vertices = v;
  if (!(area > 0.0) || !std::isfinite(w[0] + w[1] + w[2])) {
    // A sliver whose area rounds to zero: interpolate along its longest edge.
    int longest = 0;
    double longest2 = -1.0;
    const std::array<Eigen::Vector2d, 3> corners = {a, b, c};
    for (int i = 0; i < 3; ++i) {
      const double len2 = (corners[(i + 1) % 3] - corners[(i + 2) % 3]).squaredNorm();
      if (len2 > longest2) {
        longest2 = len2;
        longest = i;
      }
    }
    const auto sw = SegmentWeights(corners[(longest + 1) % 3], corners[(longest + 2) % 3], point);
    w = {0.0, 0.0, 0.0};
    w[(longest + 1) % 3] = sw[0];
    w[(longest + 2) % 3] = sw[1];
  }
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
  dist2.resize(found);

  Projection projection;
  projection.nearest_distance = std::sqrt(dist2.front());
  if (dist2.front() == 0.0) {
    // A demonstration configuration: its correspondence is known exactly.
    projection.point = data_.point_coords.row(ids.front()).transpose();
    projection.neighbours = {static_cast<int>(ids.front())};
    projection.weights = {1.0};
    return projection;
  }
  // Roweis & Saul 2000: minimise |q - sum_j w_j q_j|^2 subject to sum w = 1,
  // with the local Gram matrix regularised by reg * trace.
  const int n = static_cast<int>(ids.size());
  Eigen::MatrixXd z(n, channels());
  for (int j = 0; j < n; ++j) z.row(j) = data_.point_configurations.row(ids[j]) - q.transpose();
  Eigen::MatrixXd gram = z * z.transpose();
  const double trace = gram.trace();
  gram.diagonal().array() += data_.project_reg * (trace > 0.0 ? trace : 1.0);
  Eigen::VectorXd w = gram.ldlt().solve(Eigen::VectorXd::Ones(n));
  w /= w.sum();

  Eigen::VectorXd reconstruction = Eigen::VectorXd::Zero(channels());
  for (int j = 0; j < n; ++j) {
    projection.point += w(j) * data_.point_coords.row(ids[j]).transpose();
    reconstruction += w(j) * data_.point_configurations.row(ids[j]).transpose();
    projection.neighbours.push_back(static_cast<int>(ids[j]));
    projection.weights.push_back(w(j));
  }
  projection.residual = (q - reconstruction).norm();
  return projection;
}

LiftMapData BuildLiftMap(const Embeddings& embeddings, const Trajectories& trajectories,
                         const LiftOptions& options, Reporter& reporter) {
  const MethodEmbedding& method = [&]() -> const MethodEmbedding& {
    auto it = embeddings.methods.find(options.planning_embedding);
    if (it == embeddings.methods.end()) {
      throw InputError("planning.embedding",
                       "the embedding artifact has no '" + options.planning_embedding +
                           "' embedding");
    }
    return it->second;
  }();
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
  const Eigen::MatrixXd stacked = trajectories.Stacked();
  LiftMapData d;
  d.embedding = options.planning_embedding;
  d.channel_names = trajectories.channel_names;
  d.project_k = options.project_k;
  d.project_reg = options.project_reg;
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
  reporter.Progress(0.1, "merging duplicate planning-space points");

  // Merge points within the tolerance, greedily in point order: each vertex
  // sits at its first point, so vertices stay more than the tolerance apart.
  const Eigen::Vector2d extent =
      d.point_coords.colwise().maxCoeff() - d.point_coords.colwise().minCoeff();
  d.merge_distance = options.merge_tolerance * extent.norm();
  const double radius2 = d.merge_distance * d.merge_distance;
  PointCloud cloud = CloudOf(d.point_coords);
  KdTree tree(2, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10));
  d.vertex_of_point.assign(static_cast<std::size_t>(n), -1);
  std::vector<std::int64_t> representative;
  std::vector<std::pair<std::uint32_t, double>> near;
  nanoflann::SearchParams search;
  search.sorted = false;
  for (Eigen::Index i = 0; i < n; ++i) {
    if (d.vertex_of_point[static_cast<std::size_t>(i)] >= 0) continue;
    const auto v = static_cast<std::int64_t>(representative.size());
    representative.push_back(i);
    d.vertex_of_point[static_cast<std::size_t>(i)] = v;
    const double query[2] = {d.point_coords(i, 0), d.point_coords(i, 1)};
    // nanoflann keeps strictly smaller distances; a zero tolerance still
    // merges exact duplicates.
    tree.radiusSearch(query, std::max(radius2, std::numeric_limits<double>::min()), near, search);
    for (const auto& [j, dist2] : near) {
      if (dist2 <= radius2 && d.vertex_of_point[j] < 0) d.vertex_of_point[j] = v;
    }
  }
  const auto vertex_count = static_cast<Eigen::Index>(representative.size());
  d.vertex_coords.resize(vertex_count, 2);
  d.vertex_configurations = Eigen::MatrixXd::Zero(vertex_count, stacked.cols());
  d.vertex_members.assign(static_cast<std::size_t>(vertex_count), 0);
  for (Eigen::Index v = 0; v < vertex_count; ++v) {
    d.vertex_coords.row(v) = d.point_coords.row(representative[static_cast<std::size_t>(v)]);
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto v = d.vertex_of_point[static_cast<std::size_t>(i)];
    d.vertex_configurations.row(v) += d.point_configurations.row(i);
    ++d.vertex_members[static_cast<std::size_t>(v)];
  }
  for (Eigen::Index v = 0; v < vertex_count; ++v) {
    d.vertex_configurations.row(v) /= static_cast<double>(d.vertex_members[static_cast<std::size_t>(v)]);
  }
  reporter.Progress(0.4, "triangulating the planning space");

  Delaunay dt;
  std::vector<Delaunay::Vertex_handle> handles;
  Triangulate(d.vertex_coords, &dt, &handles);
  d.dimension = dt.dimension();
  d.triangles = CanonicalTriangles(&dt);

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
  d.summary = summary;
  reporter.Progress(1.0, "lift map built");
  return d;
}

}  // namespace demoplan
