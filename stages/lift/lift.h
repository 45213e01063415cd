#ifndef DEMOPLAN_STAGES_LIFT_LIFT_H_
#define DEMOPLAN_STAGES_LIFT_LIFT_H_

#include <array>
#include <memory>
#include <optional>
#include <utility>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "common/params.h"
#include "common/reporter.h"
#include "schemas/artifact.h"
#include "schemas/embedding.h"
#include "schemas/liftmap.h"
#include "schemas/trajectories.h"

namespace demoplan {

constexpr int kLiftStageVersion = 2;

struct LiftOptions {
  // The embedding whose first two coordinates are the planning space.
  std::string planning_embedding = "stisomap";
  // Planning-space points closer than this fraction of the planning-space
  // bounding-box diagonal are one vertex (their configurations averaged).
  double merge_tolerance = 1e-9;
  // project(): demonstration samples nearest a configuration whose
  // segments (to the previous and next sample of their session) are
  // searched for the nearest point of the demonstrated paths.
  int project_k = 16;
  // The branch lift: planning-space neighbours it interpolates, and the
  // width (channel units) of its joint-space gate around the previous lifted
  // configuration; 0: four times the median joint-space step between
  // consecutive samples.
  int kernel_k = 16;
  double branch_width = 0.0;
  // A start configuration is a demonstrated one when it lies within this
  // many times the 99th percentile of the logged samples' distance to the
  // demonstrated (denoised) paths, or the median step, whichever is larger,
  // of those paths or of a logged sample that denoising moved farther.
  double start_tolerance_factor = 2.0;

  bool Check(std::string* error) const;
};

// Declares lift.* and the shared planning.embedding.
const ParamTable<LiftOptions>& LiftParams();

// Builds the lift map from the planning embedding and the trajectories it
// embeds (the denoised ones): merges duplicate planning-space points,
// triangulates the vertices, and records every session's embedded path.
// `logged` (the sessions as ingested, before denoising; may be null) gives
// how far logged samples lie from the demonstrated paths, from which the
// start tolerance is derived. Throws InputError when the embedding is
// missing, not 2-D or does not match the trajectories.
LiftMapData BuildLiftMap(const Embeddings& embeddings, const Trajectories& trajectories,
                         const Trajectories* logged, const LiftOptions& options,
                         Reporter& reporter);

// Where a planning-space point lies in the triangulation: the vertices of the
// enclosing triangle (or edge, in a collinear map; unused slots are -1) and
// the point's barycentric weights, non-negative and summing to 1.
struct Location {
  int triangle = -1;  // index into LiftMapData::triangles; -1 when collinear
  std::array<int, 3> vertices = {-1, -1, -1};
  std::array<double, 3> weights = {0.0, 0.0, 0.0};
};

// The result of mapping a configuration into the planning space by the
// known correspondence: the nearest point of the demonstrated paths in
// configuration space (a point on the segment between two consecutive
// samples of one session), and that point's place on the session's embedded
// path.
struct Projection {
  Eigen::Vector2d point = Eigen::Vector2d::Zero();
  int session = -1;  // index into LiftMapData::session_ids
  // Position along the session: sample index (within the session's embedded
  // points) plus the fraction of the way to the next one.
  double position = 0.0;
  // The demonstrated configuration at that position, and the distance to it
  // (configuration units): how far q is from every demonstration.
  Eigen::VectorXd on_path;
  double residual = 0.0;
  // Distance to the nearest demonstration sample.
  double nearest_distance = 0.0;
};

// The lift and project maps. Immutable after construction; every query is
// const and safe to call from several threads at once.
class LiftMap {
 public:
  explicit LiftMap(LiftMapData data);
  static LiftMap FromArtifact(const Artifact& artifact);
  ~LiftMap();
  LiftMap(LiftMap&&) noexcept;
  LiftMap& operator=(LiftMap&&) noexcept;

  const LiftMapData& data() const { return data_; }
  int channels() const { return data_.channels(); }

  // The enclosing triangle and barycentric weights; nullopt when the point
  // is outside the triangulation (not liftable).
  std::optional<Location> Locate(const Eigen::Vector2d& point) const;
  // The configuration at a planning-space point: the barycentric weights of
  // its enclosing triangle applied to the vertices' configurations. nullopt
  // outside the triangulation: never an extrapolation.
  std::optional<Eigen::VectorXd> Lift(const Eigen::Vector2d& point) const;
  // Like Lift, but a point outside is a user error: throws InputError naming
  // `where` and the point.
  Eigen::VectorXd LiftOrThrow(const Eigen::Vector2d& point, const std::string& where) const;
  // Configuration -> planning space (Melchior & Simmons: "using the
  // correspondences already known"): the nearest point of the demonstrated
  // paths in configuration space, mapped to the same place of that
  // session's embedded path. A demonstration sample maps to its own point.
  Projection Project(const Eigen::VectorXd& q) const;

  // The branch lift. The map planning -> configuration space is one-to-many
  // (points close in the plane can come from configurations far apart), so a
  // lifted path follows the branch it is on: the configuration at `point` is
  // the mean of the configurations of the kernel_k planning-space neighbours
  // nearest `point`, weighted by a biweight kernel in the plane (its support
  // reaching the next neighbour, so the map is continuous) and by a Gaussian
  // gate of width branch_width around `reference` (the previous lifted
  // configuration). Neighbours on another branch get no weight: the lift
  // never mixes configurations from different parts of the task, and is a
  // convex combination of demonstrated configurations (an interpolation).
  Eigen::VectorXd LiftOnBranch(const Eigen::Vector2d& point, const Eigen::VectorXd& reference) const;
  // The branch lift on the dominant branch at `point`: from the plain
  // kernel mean of the neighbours, a few gated steps (mean shift) settle on
  // the branch that carries most of the weight. For a point reached without
  // a path (a planning-space start, a safe-set cell).
  Eigen::VectorXd LiftOnDominantBranch(const Eigen::Vector2d& point) const;
  // The local linear regression of all the neighbours, ungated: exact for
  // configurations affine in the planning coordinates (like the paper's
  // barycentric lift), continuous, and defined beside the demonstrations
  // at the triangulation's edge. What the robot safe set checks per cell.
  Eigen::VectorXd LiftLocally(const Eigen::Vector2d& point) const { return KernelLift(point, nullptr); }
  // Following a demonstration. A place on session s's embedded path is a
  // position: sample index plus the fraction of the way to the next sample.
  // The configuration and the planning-space point there (interpolated
  // between the two samples: a demonstrated configuration, up to the
  // sampling).
  Eigen::VectorXd ConfigurationAt(int session, double position) const;
  Eigen::Vector2d PointAt(int session, double position) const;
  // The place on session s's path, at or after `from`, nearest `point` in
  // the plane, where going further along the path costs `ahead_cost` times
  // the planning-space path length skipped (so the place moves on
  // continuously and skips ahead only where the path comes back much nearer).
  double Follow(int session, double from, const Eigen::Vector2d& point,
                double ahead_cost = 0.25) const;
  // The position of session s's last sample.
  double SessionEnd(int session) const {
    return static_cast<double>(data_.session_offsets[session + 1] - data_.session_offsets[session] - 1);
  }
  // The session and position of the demonstration sample nearest `point` in
  // the plane.
  std::pair<int, double> NearestPlace(const Eigen::Vector2d& point) const;

  // The configuration of the demonstration sample nearest `point` in the
  // plane.
  Eigen::VectorXd NearestConfiguration(const Eigen::Vector2d& point) const;
  // Whether `point` lies within `reach` of a demonstration sample (planning
  // units).
  bool NearDemonstration(const Eigen::Vector2d& point, double reach) const;
  // Distance from q to the nearest logged sample that denoising moved
  // farther than the start tolerance from the paths (+inf without any).
  double OffPathDistance(const Eigen::VectorXd& q) const;

 private:
  Eigen::VectorXd KernelLift(const Eigen::Vector2d& point, const Eigen::VectorXd* reference) const;

  struct Index;
  LiftMapData data_;
  std::unique_ptr<Index> index_;
};

}  // namespace demoplan

#endif  // DEMOPLAN_STAGES_LIFT_LIFT_H_
