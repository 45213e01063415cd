#include "stages/assess/statistics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

#include <Eigen/Cholesky>
#include <Eigen/Dense>

namespace demoplan {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double Sigmoid(double t) {
  if (t >= 0) return 1.0 / (1.0 + std::exp(-t));
  const double e = std::exp(t);
  return e / (1.0 + e);
}

}  // namespace

std::vector<double> AverageRanks(const std::vector<double>& x) {
  std::vector<std::size_t> order;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!std::isnan(x[i])) order.push_back(i);
  }
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return x[a] < x[b]; });
  std::vector<double> ranks(x.size(), kNaN);
  for (std::size_t i = 0; i < order.size();) {
    std::size_t j = i + 1;
    while (j < order.size() && x[order[j]] == x[order[i]]) ++j;
    // Ranks i+1 .. j share their mean.
    const double rank = (static_cast<double>(i + 1) + static_cast<double>(j)) / 2.0;
    for (std::size_t k = i; k < j; ++k) ranks[order[k]] = rank;
    i = j;
  }
  return ranks;
}

double Pearson(const std::vector<double>& x, const std::vector<double>& y) {
  std::vector<double> a, b;
  for (std::size_t i = 0; i < x.size() && i < y.size(); ++i) {
    if (std::isfinite(x[i]) && std::isfinite(y[i])) {
      a.push_back(x[i]);
      b.push_back(y[i]);
    }
  }
  const std::size_t n = a.size();
  if (n < 3) return kNaN;
  const double ma = std::accumulate(a.begin(), a.end(), 0.0) / n;
  const double mb = std::accumulate(b.begin(), b.end(), 0.0) / n;
  double sab = 0, saa = 0, sbb = 0;
  for (std::size_t i = 0; i < n; ++i) {
    sab += (a[i] - ma) * (b[i] - mb);
    saa += (a[i] - ma) * (a[i] - ma);
    sbb += (b[i] - mb) * (b[i] - mb);
  }
  if (!(saa > 0) || !(sbb > 0)) return kNaN;
  return std::clamp(sab / std::sqrt(saa * sbb), -1.0, 1.0);
}

double Spearman(const std::vector<double>& x, const std::vector<double>& y) {
  std::vector<double> a, b;
  for (std::size_t i = 0; i < x.size() && i < y.size(); ++i) {
    if (std::isfinite(x[i]) && std::isfinite(y[i])) {
      a.push_back(x[i]);
      b.push_back(y[i]);
    }
  }
  return Pearson(AverageRanks(a), AverageRanks(b));
}

double RocAuc(const std::vector<double>& scores, const std::vector<bool>& positive) {
  std::vector<double> finite;
  std::vector<bool> is_positive;
  for (std::size_t i = 0; i < scores.size(); ++i) {
    if (!std::isfinite(scores[i])) continue;
    finite.push_back(scores[i]);
    is_positive.push_back(positive[i]);
  }
  const std::vector<double> ranks = AverageRanks(finite);
  double rank_sum = 0, positives = 0;
  for (std::size_t i = 0; i < finite.size(); ++i) {
    if (!is_positive[i]) continue;
    rank_sum += ranks[i];
    positives += 1;
  }
  const double negatives = static_cast<double>(finite.size()) - positives;
  if (positives == 0 || negatives == 0) return kNaN;
  // Mann-Whitney: U = R+ - n+(n+ + 1)/2 counts the (positive, negative)
  // pairs in order, ties half.
  return (rank_sum - positives * (positives + 1) / 2) / (positives * negatives);
}

double Median(std::vector<double> values) {
  values.erase(std::remove_if(values.begin(), values.end(), [](double v) { return !std::isfinite(v); }),
               values.end());
  const std::size_t n = values.size();
  if (n == 0) return kNaN;
  std::nth_element(values.begin(), values.begin() + n / 2, values.end());
  const double upper = values[n / 2];
  if (n % 2 == 1) return upper;
  return (upper + *std::max_element(values.begin(), values.begin() + n / 2)) / 2;
}

double RobustScale::Z(double x, double clip) const {
  if (std::isnan(x)) return kNaN;
  if (!(scale > 0)) return 0.0;
  return std::clamp((x - centre) / scale, -clip, clip);
}

RobustScale RobustLocationScale(const std::vector<double>& values) {
  RobustScale r;
  r.centre = Median(values);
  if (std::isnan(r.centre)) return r;
  std::vector<double> deviation;
  for (double v : values) {
    if (std::isfinite(v)) deviation.push_back(std::abs(v - r.centre));
  }
  const double mad = Median(deviation);
  if (mad > 0) {
    r.scale = 1.4826 * mad;
  } else {
    const double mean_abs = std::accumulate(deviation.begin(), deviation.end(), 0.0) / deviation.size();
    r.scale = mean_abs * std::sqrt(std::acos(-1.0) / 2);
  }
  return r;
}

double MeanReliability(const std::vector<double>& values, const std::vector<int>& group, int groups) {
  std::vector<double> sum(groups, 0.0);
  std::vector<int> count(groups, 0);
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) continue;
    sum[group[i]] += values[i];
    ++count[group[i]];
  }
  int present = 0, total = 0;
  double grand = 0;
  for (int g = 0; g < groups; ++g) {
    if (count[g] == 0) continue;
    ++present;
    total += count[g];
    grand += sum[g];
  }
  const int within_df = total - present;
  if (present < 2 || within_df < 1) return kNaN;
  grand /= total;
  double ss_between = 0, ss_within = 0;
  for (int g = 0; g < groups; ++g) {
    if (count[g] > 0) ss_between += count[g] * std::pow(sum[g] / count[g] - grand, 2);
  }
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) continue;
    const int g = group[i];
    ss_within += std::pow(values[i] - sum[g] / count[g], 2);
  }
  const double ms_between = ss_between / (present - 1);
  const double ms_within = ss_within / within_df;
  if (!(ms_between > 0)) return 0.0;
  return std::clamp(1.0 - ms_within / ms_between, 0.0, 1.0);
}

// --- the ordinal model -------------------------------------------------------

Eigen::VectorXd OrdinalModel::Probabilities(double eta) const {
  const int k = levels();
  Eigen::VectorXd p(k);
  double below = 0;
  for (int j = 0; j < k; ++j) {
    const double cumulative = j + 1 < k ? Sigmoid(thresholds[j] - eta) : 1.0;
    p[j] = std::max(0.0, cumulative - below);
    below = cumulative;
  }
  return p;
}

int OrdinalModel::Predict(double eta) const {
  Eigen::Index best = 0;
  Probabilities(eta).maxCoeff(&best);
  return static_cast<int>(best);
}

namespace {

// One case's log P(level | eta) and its derivatives with respect to the
// upper threshold (u = theta_k - eta), the lower one (l = theta_{k-1} - eta)
// and eta. P = F(u) - F(l) with F the logistic function; an absent bound is
// +-infinity (F = 1 or 0, F' = F'' = 0).
struct CaseTerms {
  double log_p = 0;
  double g_upper = 0, g_lower = 0, g_eta = 0;
  double h_uu = 0, h_ll = 0, h_ul = 0, h_ee = 0, h_ue = 0, h_le = 0;
};

CaseTerms Case(bool has_upper, double u, bool has_lower, double l) {
  const double fu = has_upper ? Sigmoid(u) : 1.0, fl = has_lower ? Sigmoid(l) : 0.0;
  const double a = has_upper ? fu * (1 - fu) : 0.0, b = has_lower ? fl * (1 - fl) : 0.0;
  const double a1 = has_upper ? a * (1 - 2 * fu) : 0.0, b1 = has_lower ? b * (1 - 2 * fl) : 0.0;
  // F(u) - F(l) = F(u) F(-l) (1 - e^(l-u)), without cancellation.
  double p;
  if (has_upper && has_lower) {
    p = fu * Sigmoid(-l) * -std::expm1(l - u);
  } else if (has_upper) {
    p = fu;
  } else {
    p = has_lower ? Sigmoid(-l) : 1.0;
  }
  p = std::max(p, 1e-300);
  CaseTerms t;
  t.log_p = std::log(p);
  t.g_upper = a / p;
  t.g_lower = -b / p;
  t.g_eta = -(a - b) / p;
  t.h_uu = a1 / p - a * a / (p * p);
  t.h_ll = -b1 / p - b * b / (p * p);
  t.h_ul = a * b / (p * p);
  t.h_ee = (a1 - b1) / p - (a - b) * (a - b) / (p * p);
  t.h_ue = -a1 / p + a * (a - b) / (p * p);
  t.h_le = b1 / p - b * (a - b) / (p * p);
  return t;
}

// Penalised negative log-likelihood, and optionally its gradient and
// Hessian over [theta; w].
double Evaluate(const Eigen::VectorXd& theta, const Eigen::VectorXd& w, const Eigen::MatrixXd& x,
                const std::vector<int>& level, double lambda, Eigen::VectorXd* gradient,
                Eigen::MatrixXd* hessian) {
  const int t = static_cast<int>(theta.size()), f = static_cast<int>(w.size());
  const int k = t + 1;
  if (gradient != nullptr) gradient->setZero(t + f);
  if (hessian != nullptr) hessian->setZero(t + f, t + f);
  double objective = 0.5 * lambda * w.squaredNorm();
  for (Eigen::Index i = 0; i < x.rows(); ++i) {
    const int y = level[i];
    const double eta = x.row(i).dot(w);
    const bool has_upper = y + 1 < k, has_lower = y > 0;
    const CaseTerms c = Case(has_upper, has_upper ? theta[y] - eta : 0.0, has_lower,
                             has_lower ? theta[y - 1] - eta : 0.0);
    objective -= c.log_p;
    if (gradient == nullptr) continue;
    // Signs: the objective is -log P.
    if (has_upper) (*gradient)[y] -= c.g_upper;
    if (has_lower) (*gradient)[y - 1] -= c.g_lower;
    gradient->tail(f) -= c.g_eta * x.row(i).transpose();
    if (hessian == nullptr) continue;
    auto& h = *hessian;
    if (has_upper) h(y, y) -= c.h_uu;
    if (has_lower) h(y - 1, y - 1) -= c.h_ll;
    if (has_upper && has_lower) {
      h(y, y - 1) -= c.h_ul;
      h(y - 1, y) -= c.h_ul;
    }
    h.bottomRightCorner(f, f).noalias() -= c.h_ee * x.row(i).transpose() * x.row(i);
    if (has_upper) {
      h.block(y, t, 1, f) -= c.h_ue * x.row(i);
      h.block(t, y, f, 1) -= c.h_ue * x.row(i).transpose();
    }
    if (has_lower) {
      h.block(y - 1, t, 1, f) -= c.h_le * x.row(i);
      h.block(t, y - 1, f, 1) -= c.h_le * x.row(i).transpose();
    }
  }
  if (gradient != nullptr) gradient->tail(f) += lambda * w;
  if (hessian != nullptr) hessian->bottomRightCorner(f, f).diagonal().array() += lambda;
  return objective;
}

bool Increasing(const Eigen::VectorXd& theta) {
  for (Eigen::Index j = 1; j < theta.size(); ++j) {
    if (!(theta[j] > theta[j - 1])) return false;
  }
  return theta.allFinite();
}

}  // namespace

double OrdinalObjective(const OrdinalModel& model, const Eigen::MatrixXd& x,
                        const std::vector<int>& level, double lambda) {
  return Evaluate(model.thresholds, model.weights, x, level, lambda, nullptr, nullptr);
}

namespace {

// Cases per level; every case's level in range, every level with a case.
std::vector<int> LevelCounts(const std::vector<int>& level, int levels) {
  std::vector<int> counts(levels, 0);
  for (int y : level) {
    if (y < 0 || y >= levels) throw std::invalid_argument("FitOrdinalLogistic: level out of range");
    ++counts[y];
  }
  for (int c : counts) {
    if (c == 0) throw std::invalid_argument("FitOrdinalLogistic: a level has no cases");
  }
  return counts;
}

// Start: w = 0, thresholds at the logits of the cumulative proportions.
OrdinalModel StartingModel(const std::vector<int>& counts, int n, int features, double lambda) {
  OrdinalModel model;
  model.lambda = lambda;
  model.weights = Eigen::VectorXd::Zero(features);
  const int t = static_cast<int>(counts.size()) - 1;
  model.thresholds.resize(t);
  double cumulative = 0;
  for (int j = 0; j < t; ++j) {
    cumulative += static_cast<double>(counts[j]) / n;
    model.thresholds[j] = std::log(cumulative / (1 - cumulative));
  }
  return model;
}

// Bounds: w_j = 0 with the gradient pushing it below is held there.
// `projected`: the largest gradient entry of the free variables.
std::vector<bool> HeldAtBound(const OrdinalModel& model, const Eigen::VectorXd& gradient, bool nonnegative,
                              double* projected) {
  const int t = static_cast<int>(model.thresholds.size());
  const int size = static_cast<int>(gradient.size());
  std::vector<bool> held(size, false);
  *projected = 0;
  for (int j = 0; j < size; ++j) {
    const bool at_bound = nonnegative && j >= t && model.weights[j - t] <= 1e-12;
    held[j] = at_bound && gradient[j] > 0;
    if (!held[j]) *projected = std::max(*projected, std::abs(gradient[j]));
  }
  return held;
}

// Newton step on the free variables (0 for the held ones); a gradient step
// where Newton's is not a descent direction.
Eigen::VectorXd NewtonDirection(const Eigen::VectorXd& gradient, const Eigen::MatrixXd& hessian,
                                const std::vector<bool>& held) {
  std::vector<int> free;
  for (int j = 0; j < static_cast<int>(held.size()); ++j) {
    if (!held[j]) free.push_back(j);
  }
  Eigen::MatrixXd h_free(free.size(), free.size());
  Eigen::VectorXd g_free(free.size());
  for (std::size_t a = 0; a < free.size(); ++a) {
    g_free[a] = gradient[free[a]];
    for (std::size_t b = 0; b < free.size(); ++b) h_free(a, b) = hessian(free[a], free[b]);
  }
  Eigen::LDLT<Eigen::MatrixXd> ldlt(h_free);
  Eigen::VectorXd d_free = -ldlt.solve(g_free);
  if (ldlt.info() != Eigen::Success || !d_free.allFinite() || d_free.dot(g_free) >= 0) d_free = -g_free;
  Eigen::VectorXd direction = Eigen::VectorXd::Zero(gradient.size());
  for (std::size_t a = 0; a < free.size(); ++a) direction[free[a]] = d_free[a];
  return direction;
}

// Backtracking along the projected path (Armijo); whether the model moved.
bool BacktrackingStep(const Eigen::MatrixXd& x, const std::vector<int>& level, const OrdinalFitOptions& options,
                      double objective, const Eigen::VectorXd& gradient, const Eigen::VectorXd& direction,
                      OrdinalModel* model) {
  const Eigen::Index t = model->thresholds.size(), f = model->weights.size();
  double step = 1.0;
  for (int halvings = 0; halvings < 60; ++halvings, step /= 2) {
    Eigen::VectorXd theta = model->thresholds + step * direction.head(t);
    Eigen::VectorXd w = model->weights + step * direction.tail(f);
    if (options.nonnegative) w = w.cwiseMax(0.0);
    if (!Increasing(theta)) continue;
    Eigen::VectorXd change(t + f);
    change << theta - model->thresholds, w - model->weights;
    const double trial = Evaluate(theta, w, x, level, options.lambda, nullptr, nullptr);
    if (trial <= objective + 1e-4 * gradient.dot(change)) {
      const bool moved = change.lpNorm<Eigen::Infinity>() > 0;
      model->thresholds = theta;
      model->weights = w;
      return moved;
    }
  }
  return false;
}

}  // namespace

OrdinalModel FitOrdinalLogistic(const Eigen::MatrixXd& x, const std::vector<int>& level, int levels,
                                const OrdinalFitOptions& options) {
  if (levels < 2) throw std::invalid_argument("FitOrdinalLogistic: fewer than two levels");
  const std::vector<int> counts = LevelCounts(level, levels);
  OrdinalModel model = StartingModel(counts, static_cast<int>(x.rows()), static_cast<int>(x.cols()), options.lambda);
  Eigen::VectorXd gradient;
  Eigen::MatrixXd hessian;
  for (int iteration = 0; iteration < options.max_iterations; ++iteration) {
    model.iterations = iteration;
    const double objective =
        Evaluate(model.thresholds, model.weights, x, level, options.lambda, &gradient, &hessian);
    double projected = 0;
    const std::vector<bool> held = HeldAtBound(model, gradient, options.nonnegative, &projected);
    if (projected < options.tolerance) {
      model.converged = true;
      break;
    }
    const Eigen::VectorXd direction = NewtonDirection(gradient, hessian, held);
    if (!BacktrackingStep(x, level, options, objective, gradient, direction, &model)) {
      // No further decrease is representable: the optimum to rounding.
      model.converged = projected < 1e-6;
      break;
    }
  }
  return model;
}

}  // namespace demoplan
