#ifndef DEMOPLAN_STAGES_ASSESS_STATISTICS_H_
#define DEMOPLAN_STAGES_ASSESS_STATISTICS_H_

// The statistics of the skill assessment: rank measures of agreement with
// labels, robust standardisation, reliability, and the regularised ordinal
// logistic model of the supervised mode.

#include <string>
#include <vector>

#include <Eigen/Core>

namespace demoplan {

// Ranks 1..n of x, ties given the mean of the ranks they span (the
// "average" method of scipy.stats.rankdata). NaN entries get NaN.
std::vector<double> AverageRanks(const std::vector<double>& x);

// Pearson's correlation over the pairs where both are finite; NaN with
// fewer than three such pairs or when either side is constant.
double Pearson(const std::vector<double>& x, const std::vector<double>& y);

// Spearman's rho: Pearson's correlation of the average ranks (ties
// averaged), over the pairs where both are finite.
double Spearman(const std::vector<double>& x, const std::vector<double>& y);

// Area under the ROC curve of `scores` for telling `positive` from the rest
// (Mann-Whitney U / (n+ n-), ties between classes count half), over the
// finite scores. NaN when either class is empty.
double RocAuc(const std::vector<double>& scores, const std::vector<bool>& positive);

// Median of the finite entries; NaN when there are none.
double Median(std::vector<double> values);

// A robust centre and scale of the finite entries: the median and
// 1.4826 MAD (the standard deviation for normal data); where half or more
// of the entries equal the median (MAD = 0), the mean absolute deviation
// from the median times sqrt(pi / 2); 0 when every entry is the same.
struct RobustScale {
  double centre = 0;
  double scale = 0;
  // (x - centre) / scale clipped to [-clip, clip]; 0 when scale is 0 and
  // NaN for NaN.
  double Z(double x, double clip) const;
};
RobustScale RobustLocationScale(const std::vector<double>& values);

// Reliability of group means (Shrout & Fleiss 1979, ICC(1,k)): from the
// one-way random-effects ANOVA of `values` grouped by `group` (0..groups-1),
// 1 - MS_within / MS_between, clipped to [0, 1]. The share of the variance
// of a group's mean that is between groups rather than noise of the
// repetitions. NaN when no group has two finite values or fewer than two
// groups have any. Non-finite values are left out.
double MeanReliability(const std::vector<double>& values, const std::vector<int>& group, int groups);

// The proportional-odds (cumulative logit) model of ordered levels
// 0..K-1 (McCullagh 1980): P(level <= k | x) = sigma(theta_k - x'w),
// k = 0..K-2. With K = 2 it is logistic regression with intercept -theta_0.
struct OrdinalModel {
  Eigen::VectorXd thresholds;  // theta, K-1, increasing
  Eigen::VectorXd weights;     // w
  double lambda = 0;
  int iterations = 0;
  bool converged = false;

  int levels() const { return static_cast<int>(thresholds.size()) + 1; }
  // P(level = k), k = 0..K-1, for the latent score eta = x'w.
  Eigen::VectorXd Probabilities(double eta) const;
  // The most probable level.
  int Predict(double eta) const;
};

struct OrdinalFitOptions {
  double lambda = 1.0;       // penalty (lambda / 2) |w|^2; thresholds are not penalised
  bool nonnegative = false;  // constrain w >= 0
  int max_iterations = 200;
  double tolerance = 1e-10;  // on the projected gradient's largest entry
};

// Maximises the penalised log-likelihood over theta and w by projected
// Newton steps (Bertsekas 1982) with backtracking; rows of x are cases,
// `level` each case's level in 0..levels-1. Every level must occur.
OrdinalModel FitOrdinalLogistic(const Eigen::MatrixXd& x, const std::vector<int>& level, int levels,
                                const OrdinalFitOptions& options);

// The penalised negative log-likelihood the fit minimises (for tests).
double OrdinalObjective(const OrdinalModel& model, const Eigen::MatrixXd& x,
                        const std::vector<int>& level, double lambda);

}  // namespace demoplan

#endif  // DEMOPLAN_STAGES_ASSESS_STATISTICS_H_
