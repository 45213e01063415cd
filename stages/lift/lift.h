#ifndef DEMOPLAN_STAGES_LIFT_LIFT_H_
#define DEMOPLAN_STAGES_LIFT_LIFT_H_

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "schemas/artifact.h"
#include "schemas/embedding.h"
#include "schemas/liftmap.h"
#include "schemas/params.h"
#include "schemas/reporter.h"
#include "schemas/trajectories.h"

namespace demoplan {

constexpr int kLiftStageVersion = 1;

struct LiftOptions {
  // The embedding whose first two coordinates are the planning space.
  std::string planning_embedding = "stisomap";
  // Planning-space points closer than this fraction of the planning-space
  // bounding-box diagonal are one vertex (their configurations averaged).
  double merge_tolerance = 1e-9;
  // project(): configuration-space neighbours used for the reconstruction.
  int project_k = 8;
  // project(): regularisation of the local Gram matrix, as a fraction of its
  // trace (LLE's `reg`; Roweis & Saul 2000).
  double project_reg = 1e-3;

  bool Check(std::string* error) const;
};

// Declares lift.* and the shared planning.embedding.
const ParamTable<LiftOptions>& LiftParams();

// Builds the lift map from the planning embedding and the trajectories it
// embeds (the denoised ones): merges duplicate planning-space points and
// triangulates the vertices. Throws InputError when the embedding is missing,
// not 2-D or does not match the trajectories.
LiftMapData BuildLiftMap(const Embeddings& embeddings, const Trajectories& trajectories,
                         const LiftOptions& options, Reporter& reporter);

// Where a planning-space point lies in the triangulation: the vertices of the
// enclosing triangle (or edge, in a collinear map; unused slots are -1) and
// the point's barycentric weights, non-negative and summing to 1.
struct Location {
  int triangle = -1;  // index into LiftMapData::triangles; -1 when collinear
  std::array<int, 3> vertices = {-1, -1, -1};
  std::array<double, 3> weights = {0.0, 0.0, 0.0};
};

// The result of mapping a configuration into the planning space.
struct Projection {
  Eigen::Vector2d point = Eigen::Vector2d::Zero();
  // Demonstration points used (indices into LiftMapData's points) and their
  // reconstruction weights (sum 1, may be negative).
  std::vector<int> neighbours;
  std::vector<double> weights;
  // |q - sum_j w_j q_j|: how well the neighbours explain the configuration
  // (configuration units). Large values flag an unfamiliar configuration.
  double residual = 0.0;
  // Distance to the nearest demonstration configuration.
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
  // Configuration -> planning space: reconstruction weights of the k nearest
  // demonstration configurations applied to their planning-space points. A
  // configuration equal to a demonstration point maps to that point.
  Projection Project(const Eigen::VectorXd& q) const;

 private:
  struct Index;
  LiftMapData data_;
  std::unique_ptr<Index> index_;
};

}  // namespace demoplan

#endif  // DEMOPLAN_STAGES_LIFT_LIFT_H_
