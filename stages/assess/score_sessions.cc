// Scoring new sessions against a finished assessment: nothing of the run
// is recomputed; the new sessions are measured against the model the
// assessment kept.
#include <algorithm>
#include <cmath>
#include <limits>

#include <nanoflann.hpp>

#include "common/error.h"
#include "stages/assess/assess.h"
#include "stages/assess/model.h"

namespace demoplan {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using KdTree = nanoflann::KDTreeEigenMatrixAdaptor<RowMatrix, -1, nanoflann::metric_L2_Simple>;

// Places samples in the shared embedding: each at the inverse-distance
// mean of the embedded coordinates of its nearest run samples (the
// distances those of the neighbour space the run used); a sample equal to
// a run sample takes its coordinates.
class Projector {
 public:
  Projector(const Trajectories& run, const MethodEmbedding& shared, const NeighboursOptions& neighbours,
            int dims, int k)
      : dims_(dims), k_(k) {
    const Eigen::MatrixXd stacked = run.Stacked();
    mean_ = Eigen::RowVectorXd::Zero(stacked.cols());
    sd_ = Eigen::RowVectorXd::Ones(stacked.cols());
    if (neighbours.standardise && stacked.rows() > 1) {
      mean_ = stacked.colwise().mean();
      for (Eigen::Index c = 0; c < stacked.cols(); ++c) {
        const double sd = std::sqrt((stacked.col(c).array() - mean_[c]).square().sum() /
                                    static_cast<double>(stacked.rows() - 1));
        if (sd > 0) sd_[c] = sd;
      }
    }
    points_.resize(static_cast<Eigen::Index>(shared.point_index.size()), stacked.cols());
    coords_.resize(points_.rows(), dims);
    for (Eigen::Index p = 0; p < points_.rows(); ++p) {
      const std::int64_t row = shared.point_index[p];
      if (row < 0 || row >= stacked.rows()) {
        throw InputError("embedding", "point_index " + std::to_string(row) + " is not a sample of the run");
      }
      points_.row(p) = Space(stacked.row(row));
      coords_.row(p) = shared.coords.row(p).head(dims);
    }
    tree_ = std::make_unique<KdTree>(static_cast<int>(points_.cols()), std::cref(points_), 16);
    k_ = std::max(1, std::min<int>(k_, static_cast<int>(points_.rows())));
  }

  Eigen::MatrixXd Place(const Eigen::MatrixXd& q) const {
    Eigen::MatrixXd out(q.rows(), dims_);
    std::vector<Eigen::Index> index(k_);
    std::vector<double> dist2(k_);
    for (Eigen::Index i = 0; i < q.rows(); ++i) {
      const Eigen::RowVectorXd x = Space(q.row(i));
      const std::size_t found = tree_->index->knnSearch(x.data(), k_, index.data(), dist2.data());
      if (found > 0 && dist2[0] == 0.0) {
        out.row(i) = coords_.row(index[0]);
        continue;
      }
      Eigen::RowVectorXd sum = Eigen::RowVectorXd::Zero(dims_);
      double total = 0;
      for (std::size_t j = 0; j < found; ++j) {
        const double w = 1.0 / std::sqrt(dist2[j]);
        sum += w * coords_.row(index[j]);
        total += w;
      }
      out.row(i) = sum / total;
    }
    return out;
  }

 private:
  Eigen::RowVectorXd Space(const Eigen::RowVectorXd& row) const { return (row - mean_).cwiseQuotient(sd_); }

  int dims_, k_;
  Eigen::RowVectorXd mean_, sd_;
  RowMatrix points_;
  Eigen::MatrixXd coords_;
  std::unique_ptr<KdTree> tree_;
};

}  // namespace

NewSessionsScore ScoreNewSessions(const Assessment& assessment, const Trajectories& run_trajectories,
                                  const Embeddings& run_embeddings, const Trajectories& new_sessions,
                                  const Trajectories* new_logged, const ReusedOptions& reused,
                                  Reporter& reporter, int neighbours) {
  if (new_sessions.sessions.empty()) throw InputError("--session", "no session to score");
  const SkillModel model = SkillModel::FromJson(assessment.model);
  if (new_sessions.channel_names != run_trajectories.channel_names) {
    throw InputError("--session", "the sessions' channels differ from the assessed run's");
  }
  NewSessionsScore result;
  result.demonstrator = new_sessions.sessions.front().demonstrator;
  const Projector projector(run_trajectories, run_embeddings.Method(model.embedding), reused.neighbours,
                            model.dims, neighbours);
  std::vector<EmbeddedPath> paths;
  for (const Session& s : new_sessions.sessions) {
    EmbeddedPath p;
    p.time_s.assign(s.time_s.data(), s.time_s.data() + s.time_s.size());
    p.coords = projector.Place(s.q);
    paths.push_back(std::move(p));
  }
  result.notes.push_back("new samples placed in the " + model.embedding + " embedding at the inverse-distance "
                         "mean of their " + std::to_string(neighbours) + " nearest run samples");
  std::vector<int> all(new_sessions.sessions.size());
  for (std::size_t s = 0; s < all.size(); ++s) all[s] = static_cast<int>(s);
  const bool one = all.size() < 2;
  FeatureMatrix fm = MeasureFeatures(model, new_sessions, new_logged, paths, {all}, reused, reporter);
  if (one) {
    // The features of a set of sessions are not defined for one.
    for (int j : {kResidual, kResidual2d, kVariability}) fm.demonstrator(0, j) = kNaN;
    result.notes.push_back("one session: residual and variability (features of a set of sessions) are left "
                           "out of its score; pass two or more --session files of one demonstrator to "
                           "include them");
  }
  for (const auto& n : fm.notes) result.notes.push_back(n);
  const int f = static_cast<int>(model.features.size());
  DemonstratorSkill& skill = result.skill;
  skill.demonstrator = result.demonstrator;
  skill.features.resize(f);
  for (int j = 0; j < f; ++j) skill.features[j] = fm.demonstrator(0, j);
  skill.residual = fm.curves[0].r;
  skill.residual_2d = skill.features[kResidual2d];
  skill.retained = skill.features[kResidual];
  skill.spread = skill.features[kSpread];
  skill.rating = kNaN;
  skill.score = model.Score(skill.features, &skill.contributions);
  skill.supervised_score = model.SupervisedScore(skill.features);
  for (const Session& s : new_sessions.sessions) {
    skill.sessions.push_back(s.id);
    skill.points += s.q.rows();
  }
  if (model.supervised && std::isfinite(skill.supervised_score)) {
    skill.level = model.levels[model.ordinal.Predict(skill.supervised_score)];
  }
  for (std::size_t s = 0; s < new_sessions.sessions.size(); ++s) {
    SessionSkill k;
    k.id = new_sessions.sessions[s].id;
    k.demonstrator = result.demonstrator;
    k.rating = new_sessions.sessions[s].rating;
    k.features.resize(f);
    std::vector<double> row(f);
    for (int j = 0; j < f; ++j) {
      k.features[j] = fm.session(static_cast<Eigen::Index>(s), j);
      row[j] = model.features[j].per_session ? k.features[j] : skill.features[j];
    }
    k.score = model.Score(row, nullptr);
    result.sessions.push_back(std::move(k));
  }
  result.rank_among = 1;
  for (const auto& d : assessment.demonstrators) {
    if (std::isfinite(d.score) && d.score > skill.score) ++result.rank_among;
  }
  if (skill.level.empty()) {
    skill.level = "rank " + std::to_string(result.rank_among) + " of " +
                  std::to_string(assessment.demonstrators.size() + 1);
  }
  return result;
}

}  // namespace demoplan
