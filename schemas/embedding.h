#ifndef DEMOPLAN_SCHEMAS_EMBEDDING_H_
#define DEMOPLAN_SCHEMAS_EMBEDDING_H_

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "schemas/artifact.h"

namespace demoplan {

// The shared parameter `planning.embedding`: the embedding whose first two
// coordinates are the planning space. Every stage that works in the
// planning space declares it with these choices and this meaning.
inline const std::vector<std::string>& PlanningEmbeddingChoices() {
  static const std::vector<std::string> choices = {"svd", "isomap", "stisomap"};
  return choices;
}
inline constexpr const char* kPlanningEmbeddingMeaning =
    "the embedding whose first two coordinates are the planning space";

// One method's embedding of the trajectory samples.
struct MethodEmbedding {
  // Points x dmax; column d holds coordinate d (descending eigenvalue).
  Eigen::MatrixXd coords;
  // dmax eigenvalues of the double-centred matrix (Isomap variants) or
  // squared singular values / (N-1) (SVD), descending.
  Eigen::VectorXd eigenvalues;
  // Embedded point -> row of the stacked trajectories.
  std::vector<std::int64_t> point_index;
  // SVD only: the mean and the principal axes (dmax x channels), so that
  // out-of-sample points can be projected.
  Eigen::VectorXd mean;
  Eigen::MatrixXd components;
  // Landmark MDS only: the landmarks, as indices into point_index.
  std::vector<std::int64_t> landmarks;
  // Isomap variants: geodesic distances kept for the residual stage's
  // sampled pairs, from each of a random sample of points (the random
  // landmarks in landmark mode, a seeded draw in exact mode) to each of
  // another (a seeded draw in landmark mode, every point in exact mode);
  // indices into point_index, distances sources x partners. Empty when none
  // are kept.
  std::vector<std::int64_t> kept_sources;
  std::vector<std::int64_t> kept_partners;
  Eigen::MatrixXf kept_distances;
  // How it was computed: "exact" or "landmark", landmark count, solver.
  nlohmann::json info = nlohmann::json::object();
};

// Embeddings by method ("svd", "isomap", "stisomap"). The `embedding`
// artifact holds one method, so that each method is its own stage and a
// parameter only one method reads re-runs only that method.
struct Embeddings {
  static constexpr const char* kType = "embedding";
  static constexpr int kVersion = 3;
  static const char* const kDescription;

  int dmax = 0;
  std::map<std::string, MethodEmbedding> methods;
  std::string summary;

  const MethodEmbedding& Method(const std::string& name) const;  // throws InputError
  // The artifact of the one method held; a logic error for any other count.
  Artifact ToArtifact() const;
  // One `embedding` artifact: a single method.
  static Embeddings FromArtifact(const Artifact& artifact);
  // The field list (schemas/archive.h) and the schema it declares.
  template <class Archive>
  void Serialize(Archive& ar);
  static SchemaSpec Schema();
  // Several, one method each; they must agree on dmax and not repeat a method.
  static Embeddings FromArtifacts(const std::vector<const Artifact*>& artifacts);
};

}  // namespace demoplan

#endif  // DEMOPLAN_SCHEMAS_EMBEDDING_H_
