#ifndef DEMOPLAN_SCHEMAS_ASSESSMENT_H_
#define DEMOPLAN_SCHEMAS_ASSESSMENT_H_

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "schemas/artifact.h"

namespace demoplan {

// How skilled one demonstrator appears: their skill features, the combined
// score and, with labels, the level assessed without them.
struct DemonstratorSkill {
  std::string demonstrator;
  std::vector<std::string> sessions;  // session ids
  std::string label;                  // skill label from the manifest, "" when none
  std::int64_t points = 0;            // samples of their sessions
  // R(d), d = 1..dmax, of their sessions embedded alone with ST-Isomap.
  std::vector<double> residual;
  int elbow = 0;
  double residual_2d = 0;  // R(2)
  // Mean of R(d) over d = 2..dmax (R(1) when dmax = 1): the variance the
  // sessions retain beyond the planning space's two dimensions.
  double retained = 0;
  // Consistency in the shared embedding: the RMS distance of their sessions
  // from the consensus path, relative to the embedding's spread.
  double spread = 0;
  // Every feature (Assessment::feature_names), NaN where not measured, and
  // each score feature's share of the score (0 for features not in it).
  std::vector<double> features;
  std::vector<double> contributions;
  double rating = 0;  // mean manifest rating of their sessions; NaN when none
  double score = 0;   // the unsupervised combined score; higher = more skilled
  int rank = 0;       // 1 = most skilled
  // With ordered labels: the supervised model's latent score for this
  // demonstrator, fitted without them (leave-one-demonstrator-out); NaN
  // otherwise.
  double supervised_score = 0;
  // Assessed level: the level predicted leave-one-demonstrator-out where
  // labels exist, else "rank k of n".
  std::string level;
};

// One session's features and score.
struct SessionSkill {
  std::string id;
  std::string demonstrator;
  std::vector<double> features;  // NaN for features of a demonstrator's set only
  double score = 0;              // the combined score of this session's features
  double rating = 0;             // manifest rating; NaN when none
};

// How well one feature, or a combined score, orders the labelled
// demonstrators: the baselines every assessment shows.
struct FeatureAgreement {
  std::string name;
  bool in_score = false;
  double reliability = 0;        // of the demonstrator mean (NaN: not estimable)
  double weight = 0;             // in the unsupervised score (0 when not in it)
  double supervised_weight = 0;  // in the final supervised model (NaN: no model)
  double auc = 0;                // highest level against lowest; NaN without labels
  double spearman_level = 0;     // against the level order; NaN without labels
  double spearman_rating = 0;    // against the mean rating; NaN without ratings
};

// The `assessment` artifact: every demonstrator, most skilled first.
struct Assessment {
  static constexpr const char* kType = "assessment";
  static constexpr int kVersion = 2;
  static const char* const kDescription;

  int dmax = 0;
  std::string embedding;   // the shared embedding the spread is measured in
  std::string score_rule;  // the score's definition, in words
  // Ordered skill levels, lowest first, that the labels were assessed
  // against; empty when there are none to assess against.
  std::vector<std::string> levels;
  // The highest level (counted as positive in AUC); "" when none.
  std::string positive_label;
  // The unsupervised score against the labels and ratings (NaN: none).
  double auc = 0;
  double spearman_level = 0;
  double spearman_rating = 0;
  // The supervised model, leave-one-demonstrator-out (NaN: no model).
  double accuracy = 0;
  double supervised_auc = 0;
  double supervised_spearman_level = 0;
  double supervised_spearman_rating = 0;
  int folds = 0;  // held-out demonstrators that could be assessed
  std::vector<std::string> feature_names;
  std::vector<FeatureAgreement> agreement;  // one per feature, in feature_names order
  // Whether the combined scores match the best single feature, in words.
  std::string verdict;
  std::vector<DemonstratorSkill> demonstrators;
  std::vector<SessionSkill> sessions;
  // What scoring a new session needs (stages/assess reads it).
  nlohmann::json model = nlohmann::json::object();
  nlohmann::json info = nlohmann::json::object();  // parameters used, feature formulas, notes
  std::string summary;

  bool labelled() const { return !positive_label.empty(); }
  // Index of a feature in feature_names; -1 when absent.
  int FeatureIndex(const std::string& name) const;
  // The table as JSON rows (demonstrator, sessions, label, score, level,
  // rank, supervised_score, rating, residual_2d, retained, spread, and
  // features and contributions by name), for `demoplan assess --json` and
  // summary.json.
  nlohmann::json Table() const;
  nlohmann::json SessionTable() const;
  // Per feature: in_score, reliability, weight, AUC, Spearman; then the
  // combined scores.
  nlohmann::json AgreementTable() const;
  // The figures against the labels, the verdict, the score rule.
  nlohmann::json Metrics() const;

  Artifact ToArtifact() const;
  static Assessment FromArtifact(const Artifact& artifact);
  // The field list (schemas/archive.h) and the schema it declares.
  template <class Archive>
  void Serialize(Archive& ar);
  static SchemaSpec Schema();
};

}  // namespace demoplan

#endif  // DEMOPLAN_SCHEMAS_ASSESSMENT_H_
