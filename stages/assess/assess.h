#ifndef DEMOPLAN_STAGES_ASSESS_ASSESS_H_
#define DEMOPLAN_STAGES_ASSESS_ASSESS_H_

#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "common/params.h"
#include "common/reporter.h"
#include "schemas/assessment.h"
#include "schemas/embedding.h"
#include "schemas/trajectories.h"
#include "stages/assess/features.h"
#include "stages/assess/statistics.h"
#include "stages/embed/embed.h"
#include "stages/neighbours/neighbours.h"
#include "stages/residual/residual.h"

namespace demoplan {

constexpr int kAssessStageVersion = 5;

// The skill assessment. Each demonstrator is described by skill features
// (FeatureCatalogue: the paper's residual variance, Melchior & Simmons
// fig. 8, and the kinematic measures of the motion-analysis literature),
// measured per session on the denoised trajectories and per demonstrator
// over their sessions. The features combine into one score without labels:
//
//   z_j    = (T(x_j) - median) / (1.4826 MAD), clipped to [-clip, clip], over
//            the demonstrators, T = log for ratio-scale features;
//   r_j    = reliability of a demonstrator's mean of feature j: ICC(1,k) =
//            1 - MS_within / MS_between of its per-session values (one-way
//            ANOVA over demonstrators), capped at max_reliability; a feature
//            of a demonstrator's set of sessions (variability; residual,
//            when asked for) takes prior_reliability;
//   w_j    = sqrt(r_j) / (1 - r_j), the weight of an indicator with
//            reliability r_j in a one-factor model (loading sqrt(r),
//            uniqueness 1 - r): a feature that separates people more than
//            it varies between one person's sessions counts more;
//   score  = sum_j w_j s_j z_j / sum_j w_j, s_j = +1 when higher values
//            mean more skill, -1 when lower do (fixed by the feature's
//            meaning, never by labels). Each term is the feature's
//            contribution to the score.
//
// With ordered skill labels (dataset.yaml `skill_levels`, or two labels of
// which one is `skilled_label`) a proportional-odds logistic model with an
// L2 penalty is fitted to the same standardised, signed features, its
// weights kept >= 0 (signed_weights) and its penalty chosen by an inner
// cross-validation; it is evaluated leave-one-demonstrator-out, never on
// the data it was fitted to. Every feature's own AUC and Spearman's rho
// are reported beside the combined scores (the baselines), and the verdict
// says whether the combined scores reach the best of them.
struct AssessOptions {
  // The shared embedding the spread is measured in.
  std::string embedding = "stisomap";
  // Coordinates of the shared embedding used for the spread.
  int dims = 2;
  // Points each session is resampled to for the median paths.
  int samples = 50;
  // The features combined into the score, comma-separated.
  std::string score_features =
      "spread,variability,task_time,idle_time,economy,sparc,ldlj,submovements,tremor";
  // Reliability assumed where it cannot be estimated (features of a
  // demonstrator's set of sessions; one session per demonstrator).
  double prior_reliability = 0.5;
  // Reliabilities above this are taken as this (no feature is trusted
  // absolutely).
  double max_reliability = 0.99;
  // Standardised features are clipped to +-clip.
  double clip = 3.0;
  // Kinematics (see KinematicsOptions).
  double idle_fraction = 0.05;
  double idle_min_s = 0.2;
  double peak_prominence = 0.1;
  double sparc_cutoff_hz = 10.0;
  double sparc_amplitude = 0.05;
  // Tremor: the width of the local trend the logged samples are compared
  // with (s), and the speed (fraction of the reference speed) below which a
  // group is holding or positioning, where tremor is measured.
  double tremor_window_s = 0.1;
  double tremor_slow_fraction = 0.2;
  // Each demonstrator's own ST-Isomap embedding uses at most about this
  // many points: above it every session is thinned by one common factor,
  // and the temporal windows shrink by it (0: no cap).
  int max_points = 800;
  // With two labels and no skill_levels: the one counted as skilled.
  std::string skilled_label = "experienced";
  // Fit the supervised model where the labels are ordered.
  bool supervised = true;
  // The supervised model's weights keep each feature's meaning (w >= 0 on
  // the signed features): a feature cannot count for skill the wrong way.
  bool signed_weights = true;

  bool Check(std::string* error) const;
  KinematicsOptions Kinematics() const;
  std::vector<std::string> ScoreFeatures() const;
};

const ParamTable<AssessOptions>& AssessParams();

// One skill feature.
struct FeatureDef {
  std::string name;
  std::string unit;
  int better = -1;          // +1: higher values mean more skill; -1: lower
  bool log_scale = false;   // standardised on a log scale
  bool per_session = true;  // measured on each session (else on a set)
  std::string formula;
  // Each session's value is measured on its own (not against the person's
  // other sessions), so their agreement gives the feature's reliability.
  bool replicated = true;
};

// The features, in the order of the assessment's feature columns; the
// path length appears once per channel group as "path_length:<group>".
std::vector<FeatureDef> Features(const std::vector<ChannelGroup>& groups);
// Each feature's formula, one paragraph each, for `demoplan params assess`
// and the report.
std::string FeatureDocumentation();

// The run's parameters of the stages assess reuses, read back from the
// headers of their artifacts.
struct ReusedOptions {
  NeighboursOptions neighbours;
  EmbedOptions embed;
  ResidualOptions residual;
};

// A session's path through the shared embedding: its embedded samples in
// time order.
struct EmbeddedPath {
  std::vector<double> time_s;
  Eigen::MatrixXd coords;  // samples x dims
};
std::vector<EmbeddedPath> EmbeddedPaths(const Trajectories& trajectories, const MethodEmbedding& shared,
                                        int dims);

// Consistency of each demonstrator's sessions in a shared embedding: the
// RMS distance of their sessions from the consensus path (coordinate-wise
// median over every session at each of `samples` fractions of its
// duration), over the embedding's RMS radius; in the order of
// `demonstrators`.
std::vector<double> SessionSpread(const Trajectories& trajectories, const MethodEmbedding& shared,
                                  const std::vector<std::string>& demonstrators,
                                  const AssessOptions& options);

// The sessions of `all` at `sessions` (indices, in that order), with its
// dataset name, channels, limits and robot model; no sessions for {}.
Trajectories SessionSubset(const Trajectories& all, const std::vector<int>& sessions);

// Classical MDS (Torgerson) of a small geodesic matrix, as ClassicalMds,
// from the top `dims` eigenpairs of B = -1/2 J D^2 J only: Spectra's Lanczos
// on the dense B instead of a full eigensolve. Coordinates and signs as
// ClassicalMds's dense solver gives them; that solver where Lanczos does
// not apply (dims + 2 >= n) or does not converge, and ClassicalMds itself
// above kDenseMdsLimit points.
MdsResult TopEigenpairsMds(const GeodesicMatrix& distances, int dims, Reporter& reporter);

// R(d), d = 1..dmax, of one demonstrator's sessions embedded alone with
// ST-Isomap, exact MDS. A connectivity policy of `error` is replaced by
// `connect` (a demonstrator's sessions alone may fall apart where the whole
// set does not), and K is capped at their number of sessions (K-1
// correspondences, one per other session: further picks would join points
// far apart in time). With thin > 1 every thin-th sample is kept and the
// temporal windows shrink by that factor. `note` says what was changed.
ResidualCurve OwnResidualCurve(const Trajectories& sessions, const ReusedOptions& reused, int thin,
                               Reporter& reporter, std::string* note = nullptr);

// The stage. `raw`: the sessions as logged (ingest's output), for the
// tremor; nullptr leaves the tremor unmeasured.
Assessment RunAssess(const Trajectories& trajectories, const Embeddings& embeddings,
                     const ReusedOptions& reused, const AssessOptions& options, Reporter& reporter,
                     const Trajectories* raw = nullptr);

// Scores new sessions (one demonstrator's, or of several) against a
// finished assessment without recomputing it: the run's denoised
// trajectories and shared embedding place the new samples (each at the
// inverse-distance mean of its `neighbours` nearest embedded samples), and
// the assessment's model standardises and weighs their features. Features
// of a set of sessions (residual, variability) need two sessions or more.
struct NewSessionsScore {
  std::string demonstrator;
  std::vector<SessionSkill> sessions;
  DemonstratorSkill skill;     // features, contributions, score, level
  int rank_among = 0;          // where the score would rank among the assessed
  std::vector<std::string> notes;
};
// `new_sessions` are denoised as the run's were; `new_logged` are the same
// sessions as logged (for the tremor; nullptr: not measured).
NewSessionsScore ScoreNewSessions(const Assessment& assessment, const Trajectories& run_trajectories,
                                  const Embeddings& run_embeddings, const Trajectories& new_sessions,
                                  const Trajectories* new_logged, const ReusedOptions& reused,
                                  Reporter& reporter, int neighbours = 5);

}  // namespace demoplan

#endif  // DEMOPLAN_STAGES_ASSESS_ASSESS_H_
