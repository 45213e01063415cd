#ifndef DEMOPLAN_SCHEMAS_ASSESSMENT_H_
#define DEMOPLAN_SCHEMAS_ASSESSMENT_H_

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "schemas/artifact.h"

namespace demoplan {

// How skilled one demonstrator appears (Melchior & Simmons: the sessions of
// inexperienced demonstrators retain more residual variance).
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
  // sessions retain beyond the planning space's two dimensions; the
  // residual term of the score.
  double retained = 0;
  // Consistency in the shared embedding: the RMS distance of their sessions
  // from the consensus path, relative to the embedding's spread.
  double spread = 0;
  double score = 0;  // higher = more skilled
  int rank = 0;      // 1 = most skilled
  // Assessed level: a label predicted leave-one-demonstrator-out where labels
  // exist, else "rank k of n".
  std::string level;
  // The score threshold fitted without this demonstrator; NaN without labels.
  double threshold = 0;
};

// The `assessment` artifact: every demonstrator, most skilled first.
struct Assessment {
  static constexpr const char* kType = "assessment";

  int dmax = 0;
  std::string embedding;   // the shared embedding the spread is measured in
  std::string score_rule;  // the score's definition, in words
  // The label counted as skilled in AUC and accuracy; "" when there are no
  // labels to assess against.
  std::string positive_label;
  // Leave-one-demonstrator-out against the labels; NaN when not labelled.
  double auc = 0;
  double accuracy = 0;
  int folds = 0;  // held-out demonstrators that could be assessed
  std::vector<DemonstratorSkill> demonstrators;
  nlohmann::json info = nlohmann::json::object();  // parameters used, notes
  std::string summary;

  bool labelled() const { return !positive_label.empty(); }
  // The table as JSON rows (demonstrator, sessions, label, residual_2d,
  // retained, spread, score, rank, level), for `demoplan assess --json` and summary.json.
  nlohmann::json Table() const;

  Artifact ToArtifact() const;
  static Assessment FromArtifact(const Artifact& artifact);
};

}  // namespace demoplan

#endif  // DEMOPLAN_SCHEMAS_ASSESSMENT_H_
