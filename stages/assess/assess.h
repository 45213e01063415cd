#ifndef DEMOPLAN_STAGES_ASSESS_ASSESS_H_
#define DEMOPLAN_STAGES_ASSESS_ASSESS_H_

#include <string>
#include <vector>

#include <Eigen/Core>

#include "schemas/assessment.h"
#include "schemas/embedding.h"
#include "schemas/params.h"
#include "schemas/reporter.h"
#include "schemas/trajectories.h"
#include "stages/embed/embed.h"
#include "stages/neighbours/neighbours.h"
#include "stages/residual/residual.h"

namespace demoplan {

constexpr int kAssessStageVersion = 1;

// The skill assessment. Melchior & Simmons observed that the sessions of
// inexperienced demonstrators retain more residual variance (fig. 8) and
// look less consistent; demoplan measures both per demonstrator:
//
//   residual  R = the mean of R(d), d = 2..dmax, of the demonstrator's
//             sessions embedded alone with ST-Isomap (the run's neighbours,
//             embed and residual parameters): what they retain beyond the
//             planning space's two dimensions ("retains far more variance
//             initially, and seems to asymptote higher"). The mean is
//             steadier than R(2) alone, which one unlucky correspondence
//             can raise;
//   spread    S  = RMS distance of their sessions from the consensus path in
//             the shared embedding (first `dims` coordinates), relative to
//             that embedding's RMS radius. Each session is resampled at
//             `samples` equal fractions of its duration; the consensus is
//             the coordinate-wise median over every session at each
//             fraction.
//
//   score = -( w z(log10 R) + (1 - w) z(log10 S) ),  w = residual_weight,
//
// with R and S floored at 1e-6 and z(.) each term standardised (mean 0,
// standard deviation 1) across the demonstrators assessed, so that neither
// term dominates by its scale; with fewer than three demonstrators, or a
// term that does not vary, the plain logarithms are used. Higher is more
// skilled.
struct AssessOptions {
  // The shared embedding the spread is measured in.
  std::string embedding = "stisomap";
  // Coordinates of the shared embedding used for the spread.
  int dims = 2;
  // Points each session is resampled to for the consensus path.
  int samples = 50;
  // w: weight of the residual term in the score (1 - w for the spread).
  double residual_weight = 0.5;
  // The label that counts as skilled in AUC and accuracy. When no session
  // carries it but there are exactly two labels, the one whose training
  // demonstrators score higher is taken, fold by fold.
  std::string skilled_label = "experienced";

  bool Check(std::string* error) const;
};

const ParamTable<AssessOptions>& AssessParams();

// The run's parameters of the stages assess reuses, read back from the
// headers of their artifacts.
struct ReusedOptions {
  NeighboursOptions neighbours;
  EmbedOptions embed;
  ResidualOptions residual;
};

// Consistency of each demonstrator's sessions in a shared embedding (see
// AssessOptions): demonstrator -> S, in the order of `demonstrators`.
std::vector<double> SessionSpread(const Trajectories& trajectories, const MethodEmbedding& shared,
                                  const std::vector<std::string>& demonstrators,
                                  const AssessOptions& options);

// R(d), d = 1..dmax, of one demonstrator's sessions embedded alone with
// ST-Isomap. A connectivity policy of `error` is replaced by `connect`
// (a demonstrator's sessions alone may fall apart where the whole set does
// not), and K is capped at their number of sessions (K-1 correspondences,
// one per other session: further picks would join points far apart in
// time); `note` says what was changed.
ResidualCurve OwnResidualCurve(const Trajectories& sessions, const ReusedOptions& reused,
                               Reporter& reporter, std::string* note = nullptr);

// Area under the ROC curve of `scores` for telling `positive` from the rest
// (Mann-Whitney; ties count half). NaN when either class is empty.
double RocAuc(const std::vector<double>& scores, const std::vector<bool>& positive);

// The threshold that classifies the most training scores right (score >=
// threshold means positive), the middle one among equally good candidates.
double FitThreshold(const std::vector<double>& scores, const std::vector<bool>& positive);

// The stage.
Assessment RunAssess(const Trajectories& trajectories, const Embeddings& embeddings,
                     const ReusedOptions& reused, const AssessOptions& options, Reporter& reporter);

}  // namespace demoplan

#endif  // DEMOPLAN_STAGES_ASSESS_ASSESS_H_
