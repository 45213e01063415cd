#include "schemas/liftmap.h"

#include "schemas/error.h"
#include "schemas/schema.h"

namespace demoplan {

Artifact LiftMapData::ToArtifact() const {
  Artifact a(kType, CurrentSchemaVersion(kType));
  a.PutMatrix("points/coords", point_coords);
  a.PutMatrix("points/configurations", point_configurations);
  a.PutInts("points/row", point_row);
  a.PutInts("points/vertex", vertex_of_point);
  a.PutMatrix("vertices/coords", vertex_coords);
  a.PutMatrix("vertices/configurations", vertex_configurations);
  a.PutInts("vertices/members", vertex_members);
  std::vector<std::int32_t> flat;
  flat.reserve(3 * triangles.size());
  for (const auto& t : triangles) flat.insert(flat.end(), t.begin(), t.end());
  a.PutInt32s("triangles", std::move(flat), {static_cast<std::int64_t>(triangles.size()), 3});
  a.PutStrings("channel_names", channel_names);
  a.meta()["embedding"] = embedding;
  a.meta()["dimension"] = dimension;
  a.meta()["merge_distance"] = merge_distance;
  a.PutStrings("sessions/ids", session_ids);
  a.PutInts("sessions/offsets", session_offsets);
  a.PutInts("sessions/points", session_points);
  a.PutDoubles("sessions/logged_distance", logged_distance);
  a.PutMatrix("logged/off_path", off_path_configurations.size() > 0
                                     ? off_path_configurations
                                     : Eigen::MatrixXd(0, point_configurations.cols()));
  a.meta()["project_k"] = project_k;
  a.meta()["kernel_k"] = kernel_k;
  a.meta()["branch_width"] = branch_width;
  a.meta()["stretch"] = stretch;
  a.meta()["sample_spacing"] = sample_spacing;
  a.meta()["largest_step"] = largest_step;
  a.meta()["start_tolerance"] = start_tolerance;
  a.meta()["tolerance_rule"] = tolerance_rule;
  a.meta()["triangulation"] =
      "CGAL Delaunay_triangulation_2, exact predicates; rebuilt on load from vertices/coords";
  a.meta()["summary"] = summary;
  return a;
}

LiftMapData LiftMapData::FromArtifact(const Artifact& a) {
  if (a.type() != kType) {
    throw InputError(a.source(), "is a '" + a.type() + "' artifact, expected 'liftmap'");
  }
  LiftMapData d;
  d.embedding = a.meta().at("embedding").get<std::string>();
  d.dimension = a.meta().at("dimension").get<int>();
  d.merge_distance = a.meta().at("merge_distance").get<double>();
  d.project_k = a.meta().at("project_k").get<int>();
  d.kernel_k = a.meta().at("kernel_k").get<int>();
  d.branch_width = a.meta().at("branch_width").get<double>();
  d.stretch = a.meta().at("stretch").get<double>();
  d.sample_spacing = a.meta().at("sample_spacing").get<double>();
  d.largest_step = a.meta().at("largest_step").get<double>();
  d.start_tolerance = a.meta().at("start_tolerance").get<double>();
  d.tolerance_rule = a.meta().value("tolerance_rule", "");
  d.session_ids = a.GetStrings("sessions/ids");
  d.session_offsets = a.GetInts("sessions/offsets");
  d.session_points = a.GetInts("sessions/points");
  d.logged_distance = a.GetDoubles("sessions/logged_distance");
  d.off_path_configurations = a.GetMatrix("logged/off_path");
  d.summary = a.meta().value("summary", "");
  d.point_coords = a.GetMatrix("points/coords");
  d.point_configurations = a.GetMatrix("points/configurations");
  d.point_row = a.GetInts("points/row");
  d.vertex_of_point = a.GetInts("points/vertex");
  d.vertex_coords = a.GetMatrix("vertices/coords");
  d.vertex_configurations = a.GetMatrix("vertices/configurations");
  d.vertex_members = a.GetInts("vertices/members");
  d.channel_names = a.GetStrings("channel_names");
  const auto flat = a.GetInt32s("triangles");
  for (std::size_t i = 0; i + 2 < flat.size(); i += 3) {
    d.triangles.push_back({flat[i], flat[i + 1], flat[i + 2]});
  }
  const auto n = static_cast<std::int64_t>(d.point_coords.rows());
  const auto v = static_cast<std::int64_t>(d.vertex_coords.rows());
  bool ok = d.point_coords.cols() == 2 && d.vertex_coords.cols() == 2 &&
            d.point_configurations.rows() == n && d.vertex_configurations.rows() == v &&
            d.point_configurations.cols() == d.vertex_configurations.cols() &&
            static_cast<std::int64_t>(d.channel_names.size()) == d.point_configurations.cols() &&
            static_cast<std::int64_t>(d.point_row.size()) == n &&
            static_cast<std::int64_t>(d.vertex_of_point.size()) == n &&
            static_cast<std::int64_t>(d.vertex_members.size()) == v && v > 0 &&
            d.dimension >= 0 && d.dimension <= 2 && d.project_k >= 1 && d.kernel_k >= 1 &&
            !d.session_offsets.empty() && d.session_offsets.front() == 0 &&
            d.session_offsets.back() == n &&
            d.session_offsets.size() == d.session_ids.size() + 1 &&
            d.logged_distance.size() == d.session_ids.size() &&
            static_cast<std::int64_t>(d.session_points.size()) == n;
  for (std::size_t s = 0; ok && s + 1 < d.session_offsets.size(); ++s) {
    ok = d.session_offsets[s] <= d.session_offsets[s + 1];
  }
  for (std::int64_t p : d.session_points) ok = ok && p >= 0 && p < n;
  for (std::int64_t p : d.vertex_of_point) ok = ok && p >= 0 && p < v;
  for (const auto& t : d.triangles) {
    for (std::int32_t i : t) ok = ok && i >= 0 && i < v;
  }
  if (!ok) throw InputError(a.source(), "liftmap is inconsistent (dataset sizes disagree)");
  return d;
}

}  // namespace demoplan
