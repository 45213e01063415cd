#include "schemas/liftmap.h"

#include "schemas/archive.h"

namespace demoplan {

const char* const LiftMapData::kDescription =
    "The lift map between the 2-D planning space and the configuration space: the embedded "
    "demonstration points (N), the Delaunay triangulation's vertices after merging duplicate "
    "planning-space points (V), its triangles (T), C channels. The triangulation is rebuilt on "
    "load from vertices/coords in stored order and checked against triangles.";

template <class Archive>
void LiftMapData::Serialize(Archive& ar) {
  ar.Data("points/coords", point_coords, {"N", 2},
          "planning-space coordinates of every embedded demonstration point");
  ar.Data("points/configurations", point_configurations, {"N", "C"},
          "configuration of every embedded demonstration point");
  ar.Data("points/row", point_row, {"N"}, "point -> stacked trajectory row");
  ar.Data("points/vertex", vertex_of_point, {"N"},
          "point -> the triangulation vertex it was merged into (the merge record)");
  ar.Data("vertices/coords", vertex_coords, {"V", 2},
          "triangulation vertices in the planning space");
  ar.Data("vertices/configurations", vertex_configurations, {"V", "C"},
          "vertex configuration: mean over the points merged into it");
  ar.Data("vertices/members", vertex_members, {"V"}, "number of points merged into each vertex");
  ar.Data("triangles", AsRows(triangles), {"T", 3},
          "finite Delaunay triangles (vertex indices, counterclockwise); 0 rows when collinear");
  ar.Data("channel_names", channel_names, {"C"}, "channel names");
  ar.Data("sessions/ids", session_ids, {"S"}, "session ids");
  ar.Data("sessions/offsets", session_offsets, {"S+1"},
          "session s owns sessions/points[offsets[s] .. offsets[s+1])");
  ar.Data("sessions/points", session_points, {"N"},
          "point indices, session by session, in time order: each session's embedded path");
  ar.Data("logged/off_path",
          WriteAs(off_path_configurations,
                  [this] {
                    return off_path_configurations.size() > 0
                               ? off_path_configurations
                               : Eigen::MatrixXd(0, point_configurations.cols());
                  }),
          {"M", "C"},
          "logged samples (before denoising) that denoising moved farther than the start "
          "tolerance from the demonstrated paths: demonstrated configurations all the same");
  ar.Data("sessions/logged_distance", logged_distance, {"S"},
          "largest distance from a logged sample of the session (before denoising) to the "
          "demonstrated paths, channel units");
  ar.Meta("embedding", embedding, "the planning embedding (svd, isomap, stisomap)");
  ar.Meta("dimension", dimension,
          "affine dimension of the vertices: 2, 1 (collinear: only points on the line lift) or 0");
  ar.Meta("merge_distance", merge_distance,
          "planning-space points closer than this were merged (planning units)");
  ar.Meta("project_k", project_k,
          "demonstration samples whose segments project() searches for the nearest point of the "
          "demonstrated paths");
  ar.Meta("kernel_k", kernel_k, "planning-space neighbours of the branch lift");
  ar.Meta("branch_width", branch_width,
          "width of the branch lift's joint-space gate (channel units)");
  ar.Meta("stretch", stretch,
          "joint-space distance per planning-space distance along the demonstrations, 90th "
          "percentile");
  ar.Meta("sample_spacing", sample_spacing,
          "median joint-space step between consecutive samples of a session");
  ar.Meta("largest_step", largest_step,
          "largest joint-space step between consecutive samples of a session");
  ar.Meta("start_tolerance", start_tolerance,
          "a start configuration this close to the demonstrated paths is a demonstrated one "
          "(channel units)");
  ar.OptionalMeta("tolerance_rule", tolerance_rule, "how start_tolerance was derived");
  ar.OptionalMeta("triangulation",
                  WriteOnly([] {
                    return "CGAL Delaunay_triangulation_2, exact predicates; rebuilt on load from "
                           "vertices/coords";
                  }),
                  "how the triangulation is obtained on load");
  ar.Meta("summary", summary, "one line on what the stage did");
}

SchemaSpec LiftMapData::Schema() { return DescribeFields<LiftMapData>(); }

Artifact LiftMapData::ToArtifact() const { return WriteFields(*this); }

LiftMapData LiftMapData::FromArtifact(const Artifact& a) {
  LiftMapData d = ReadFields<LiftMapData>(a);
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
