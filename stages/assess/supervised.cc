// The supervised mode of the assessment: a penalised proportional-odds
// model of the ordered levels, evaluated leave-one-demonstrator-out, its
// penalty chosen inside each fold by a cross-validation of its own.
#include <algorithm>
#include <cmath>
#include <limits>
#include <set>

#include <tbb/parallel_for.h>

#include "stages/assess/model.h"

namespace demoplan {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// The penalties tried; the inner cross-validation picks one.
constexpr double kLambdas[] = {0.01, 0.1, 1.0, 10.0, 100.0};
// Above this many training demonstrators the inner cross-validation
// takes 10 folds instead of leaving out one at a time.
constexpr int kInnerLeaveOneOutLimit = 20;

struct Fitted {
  OrdinalModel model;
  std::vector<int> present;  // compact level -> level index
  std::vector<RobustScale> scale;
};

class Supervised {
 public:
  Supervised(const SkillModel& m, const Eigen::MatrixXd& x, const std::vector<int>& level, bool nonnegative)
      : m_(m), x_(x), level_(level), nonnegative_(nonnegative) {}

  // The standardised, signed features of one demonstrator; a feature not
  // measured sits at the training median (0).
  Eigen::RowVectorXd Row(int r, const std::vector<RobustScale>& scale) const {
    const auto& columns = m_.supervised_columns;
    Eigen::RowVectorXd row(columns.size());
    for (std::size_t k = 0; k < columns.size(); ++k) {
      const int j = columns[k];
      const double z = scale[k].Z(m_.Transformed(j, x_(r, j)), m_.clip);
      row[k] = std::isfinite(z) ? m_.features[j].better * z : 0.0;
    }
    return row;
  }

  std::vector<int> Present(const std::vector<int>& rows) const {
    std::set<int> levels;
    for (int r : rows) levels.insert(level_[r]);
    return {levels.begin(), levels.end()};
  }

  Fitted Fit(const std::vector<int>& rows, double lambda) const {
    Fitted f;
    f.present = Present(rows);
    const auto& columns = m_.supervised_columns;
    for (std::size_t k = 0; k < columns.size(); ++k) {
      std::vector<double> values;
      for (int r : rows) values.push_back(m_.Transformed(columns[k], x_(r, columns[k])));
      f.scale.push_back(RobustLocationScale(values));
    }
    Eigen::MatrixXd design(rows.size(), columns.size());
    std::vector<int> compact;
    for (std::size_t i = 0; i < rows.size(); ++i) {
      design.row(static_cast<Eigen::Index>(i)) = Row(rows[i], f.scale);
      compact.push_back(static_cast<int>(std::find(f.present.begin(), f.present.end(), level_[rows[i]]) -
                                         f.present.begin()));
    }
    OrdinalFitOptions options;
    options.lambda = lambda;
    options.nonnegative = nonnegative_;
    f.model = FitOrdinalLogistic(design, compact, static_cast<int>(f.present.size()), options);
    return f;
  }

  double Eta(const Fitted& f, int r) const { return Row(r, f.scale).dot(f.model.weights); }

  // The penalty with the smallest held-out log loss over inner folds of
  // `rows`; on ties the larger (simpler) one.
  double ChooseLambda(const std::vector<int>& rows) const {
    const int n = static_cast<int>(rows.size());
    const int fold_count = n <= kInnerLeaveOneOutLimit ? n : 10;
    const std::vector<int> present = Present(rows);
    double best_loss = std::numeric_limits<double>::infinity(), best = 1.0;
    for (double lambda : kLambdas) {
      double loss = 0;
      int cases = 0;
      for (int fold = 0; fold < fold_count; ++fold) {
        std::vector<int> train, held;
        for (int i = 0; i < n; ++i) (i % fold_count == fold ? held : train).push_back(rows[i]);
        if (Present(train) != present) continue;  // a level would vanish
        const Fitted f = Fit(train, lambda);
        for (int r : held) {
          const int k = static_cast<int>(std::find(present.begin(), present.end(), level_[r]) - present.begin());
          loss -= std::log(std::max(f.model.Probabilities(Eta(f, r))[k], 1e-6));
          ++cases;
        }
      }
      if (cases == 0) return 1.0;
      loss /= cases;
      if (loss <= best_loss + 1e-12) {
        best_loss = loss;
        best = lambda;
      }
    }
    return best;
  }

 private:
  const SkillModel& m_;
  const Eigen::MatrixXd& x_;
  const std::vector<int>& level_;
  bool nonnegative_;
};

}  // namespace

SupervisedResult EvaluateSupervised(const SkillModel& model, const Eigen::MatrixXd& x,
                                    const std::vector<int>& level, bool nonnegative) {
  const int m = static_cast<int>(x.rows());
  SupervisedResult result;
  result.held_out_score.assign(m, kNaN);
  result.held_out_level.assign(m, -1);
  std::vector<int> labelled;
  for (int i = 0; i < m; ++i) {
    if (level[i] >= 0) labelled.push_back(i);
  }
  const Supervised supervised(model, x, level, nonnegative);
  if (supervised.Present(labelled).size() < 2) return result;
  std::vector<double> lambdas(labelled.size(), kNaN);
  tbb::parallel_for(0, static_cast<int>(labelled.size()), [&](int i) {
    const int h = labelled[i];
    std::vector<int> train;
    for (int r : labelled) {
      if (r != h) train.push_back(r);
    }
    if (supervised.Present(train).size() < 2) return;
    const double lambda = supervised.ChooseLambda(train);
    const Fitted f = supervised.Fit(train, lambda);
    const double eta = supervised.Eta(f, h);
    result.held_out_score[h] = eta;
    result.held_out_level[h] = f.present[f.model.Predict(eta)];
    lambdas[i] = lambda;
  });
  for (std::size_t i = 0; i < labelled.size(); ++i) {
    if (std::isfinite(lambdas[i])) {
      ++result.folds;
      result.lambdas.push_back(lambdas[i]);
    }
  }
  const double lambda = supervised.ChooseLambda(labelled);
  const Fitted final_fit = supervised.Fit(labelled, lambda);
  result.final_model = final_fit.model;
  result.final_scale = final_fit.scale;
  result.lambdas.push_back(lambda);
  return result;
}

}  // namespace demoplan
