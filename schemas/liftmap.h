#ifndef DEMOPLAN_SCHEMAS_LIFTMAP_H_
#define DEMOPLAN_SCHEMAS_LIFTMAP_H_

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "schemas/artifact.h"

namespace demoplan {

// The `liftmap` artifact: the data of the map between the 2-D planning space
// and the configuration space (Melchior & Simmons, "lifting"). N embedded
// demonstration points, V triangulation vertices (after merging duplicate
// planning-space points), T Delaunay triangles, C channels.
//
// The triangulation itself is not serialised as a CGAL structure: a reader
// rebuilds it from `vertex_coords` (in stored order, which makes the rebuild
// deterministic) and checks it against `triangles`, which are stored for
// readers such as figures and h5py.
struct LiftMapData {
  static constexpr const char* kType = "liftmap";
  static constexpr int kVersion = 1;
  static const char* const kDescription;

  std::string embedding;  // the planning embedding ("stisomap", ...)
  std::vector<std::string> channel_names;

  // Every embedded demonstration point: its planning-space coordinates
  // (N x 2), its configuration (N x C), its row of the stacked trajectories
  // and the vertex it was merged into.
  Eigen::MatrixXd point_coords;
  Eigen::MatrixXd point_configurations;
  std::vector<std::int64_t> point_row;
  std::vector<std::int64_t> vertex_of_point;

  // Triangulation vertices (V x 2) and their configurations (V x C): the mean
  // over the points merged into the vertex. vertex_members[v] counts them.
  Eigen::MatrixXd vertex_coords;
  Eigen::MatrixXd vertex_configurations;
  std::vector<std::int64_t> vertex_members;

  // Finite Delaunay triangles, counterclockwise, smallest vertex first,
  // sorted. Empty when the vertices are collinear (dimension < 2).
  std::vector<std::array<std::int32_t, 3>> triangles;
  // Affine dimension of the vertex set: 2 normally, 1 collinear, 0 one point.
  int dimension = 2;

  // Planning-space points closer than this (absolute, planning units) were
  // merged into one vertex.
  double merge_distance = 0.0;
  // Every session's embedded path: session_points[session_offsets[s] ..
  // session_offsets[s+1]) are its points (indices into points) in time
  // order. logged_distance[s]: the largest distance (channel units) from a
  // logged sample of the session (before denoising) to the demonstrated
  // paths; 0 when the logged samples were not given.
  std::vector<std::string> session_ids;
  std::vector<std::int64_t> session_offsets{0};
  std::vector<std::int64_t> session_points;
  std::vector<double> logged_distance;

  // Joint-space steps between consecutive samples of a session: median and
  // largest (channel units).
  double sample_spacing = 0.0;
  double largest_step = 0.0;
  // A start configuration within this distance of the demonstrated paths is
  // a demonstrated one (channel units), and how it was derived.
  double start_tolerance = 0.0;
  std::string tolerance_rule;
  // Logged samples (before denoising) farther than start_tolerance from the
  // demonstrated paths (M x C): demonstrated configurations all the same.
  Eigen::MatrixXd off_path_configurations;

  // project(): samples searched; the branch lift's neighbours and gate width.
  int project_k = 16;
  int kernel_k = 16;
  double branch_width = 0.0;
  // Joint-space distance per planning-space distance along the
  // demonstrations (90th percentile): two configurations on one branch are
  // at most about this times their planning-space distance apart.
  double stretch = 0.0;

  std::string summary;

  int points() const { return static_cast<int>(point_coords.rows()); }
  int vertices() const { return static_cast<int>(vertex_coords.rows()); }
  int channels() const { return static_cast<int>(point_configurations.cols()); }
  int sessions() const { return static_cast<int>(session_ids.size()); }

  Artifact ToArtifact() const;
  // Checks the sizes agree; throws InputError naming the artifact otherwise.
  static LiftMapData FromArtifact(const Artifact& artifact);
  // The field list (schemas/archive.h) and the schema it declares.
  template <class Archive>
  void Serialize(Archive& ar);
  static SchemaSpec Schema();
};

}  // namespace demoplan

#endif  // DEMOPLAN_SCHEMAS_LIFTMAP_H_
