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
  a.meta()["project_k"] = project_k;
  a.meta()["project_reg"] = project_reg;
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
  d.project_reg = a.meta().at("project_reg").get<double>();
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
            d.dimension >= 0 && d.dimension <= 2 && d.project_k >= 1;
  for (std::int64_t p : d.vertex_of_point) ok = ok && p >= 0 && p < v;
  for (const auto& t : d.triangles) {
    for (std::int32_t i : t) ok = ok && i >= 0 && i < v;
  }
  if (!ok) throw InputError(a.source(), "liftmap is inconsistent (dataset sizes disagree)");
  return d;
}

}  // namespace demoplan
