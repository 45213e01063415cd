#ifndef DEMOPLAN_STAGES_ASSESS_MODEL_H_
#define DEMOPLAN_STAGES_ASSESS_MODEL_H_

// Inside the assess stage: the model an assessment keeps for scoring new
// sessions, the measurement of every feature against it, and the
// supervised evaluation.

#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "stages/assess/assess.h"

namespace demoplan {

// Column indices of the fixed features (the path lengths follow).
enum FeatureColumn {
  kResidual = 0,
  kResidual2d,
  kSpread,
  kVariability,
  kTaskTime,
  kIdleTime,
  kEconomy,
  kSparc,
  kLdlj,
  kSubmovements,
  kTremor,
  kPathLength  // first path-length column
};

// What the features of any session are measured and weighed against: the
// dataset's references, each feature's standardisation and weight, and
// the supervised model.
struct SkillModel {
  std::vector<ChannelGroup> groups;
  std::vector<double> reference_speed;     // per group: median of the sessions' speed scales
  std::vector<double> group_scale;         // per group: RMS radius of its samples
  std::vector<double> median_path_length;  // per group: over the sessions
  std::vector<double> median_tremor;       // per group: over the sessions (NaN: no logs)
  double tremor_window_s = 0.1;
  double tremor_slow_fraction = 0.2;
  KinematicsOptions kinematics;
  int samples = 50;
  std::string embedding;
  int dims = 2;
  Eigen::MatrixXd consensus;      // samples x dims, in the shared embedding
  double embedding_radius = 0;    // RMS radius of the shared embedding
  int thin = 1;                   // of the own embeddings
  double clip = 3.0;
  std::vector<FeatureDef> features;
  std::vector<RobustScale> scale;   // per feature, over the demonstrators
  std::vector<double> reliability;  // per feature (NaN: not estimated)
  std::vector<double> weight;       // per feature; 0 when not in the score
  // The supervised model fitted on every labelled demonstrator.
  std::vector<std::string> levels;
  bool supervised = false;
  std::vector<int> supervised_columns;
  std::vector<RobustScale> supervised_scale;  // per supervised column
  OrdinalModel ordinal;

  // Feature value on the scale it is standardised on.
  double Transformed(int column, double value) const;
  // The combined score of one row of features (demonstrator level) and
  // each column's contribution; NaN when no score feature is finite.
  double Score(const std::vector<double>& row, std::vector<double>* contributions) const;
  // The supervised model's latent score of one row (NaN without a model).
  double SupervisedScore(const std::vector<double>& row) const;

  nlohmann::json ToJson() const;
  static SkillModel FromJson(const nlohmann::json& j);
};

// The features of a set of sessions grouped by demonstrator.
// The logged session of each session of `trajectories` (by id); nullptr
// where `raw` has none.
std::vector<const Session*> MatchRawSessions(const Trajectories& trajectories, const Trajectories* raw);

struct FeatureMatrix {
  Eigen::MatrixXd session;       // sessions x features
  Eigen::MatrixXd demonstrator;  // demonstrators x features
  std::vector<ResidualCurve> curves;  // per demonstrator
  std::vector<std::string> notes;
};

// The dataset's references for `model` (groups, speeds, scales, path
// lengths, tremor, consensus), from the sessions, their logs as recorded
// (`raw`, matched by session id; nullptr: none) and their embedded paths.
void SetReferences(const Trajectories& trajectories, const Trajectories* raw,
                   const std::vector<EmbeddedPath>& paths, SkillModel* model);

// Every feature of every session and demonstrator (`members`: the session
// indices of each demonstrator), against the model's references; `raw`
// as for SetReferences.
FeatureMatrix MeasureFeatures(const SkillModel& model, const Trajectories& trajectories,
                              const Trajectories* raw, const std::vector<EmbeddedPath>& paths,
                              const std::vector<std::vector<int>>& members, const ReusedOptions& reused,
                              Reporter& reporter);

// The leave-one-demonstrator-out evaluation of the supervised model.
struct SupervisedResult {
  std::vector<double> held_out_score;  // per demonstrator; NaN when not held out
  std::vector<int> held_out_level;     // predicted level index; -1 when not held out
  int folds = 0;
  // The model fitted on every labelled demonstrator.
  OrdinalModel final_model;
  std::vector<RobustScale> final_scale;
  std::vector<double> lambdas;  // chosen penalty per fold, then the final one
};

// x: demonstrators x features (raw), level: index into the model's levels
// (-1: unlabelled); every level occurs. The model gives the columns, their
// transforms and signs.
SupervisedResult EvaluateSupervised(const SkillModel& model, const Eigen::MatrixXd& x,
                                    const std::vector<int>& level, bool nonnegative);

}  // namespace demoplan

#endif  // DEMOPLAN_STAGES_ASSESS_MODEL_H_
