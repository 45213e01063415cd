#include "stages/assess/assess.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <numeric>

#include "schemas/error.h"

namespace demoplan {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kFloor = 1e-6;

std::string Fixed(double v, int decimals) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals, v);
  return buffer;
}

double Median(std::vector<double> v) {
  const std::size_t n = v.size();
  std::nth_element(v.begin(), v.begin() + n / 2, v.end());
  const double upper = v[n / 2];
  if (n % 2 == 1) return upper;
  return (upper + *std::max_element(v.begin(), v.begin() + n / 2)) / 2;
}

// A session's embedded path resampled at `samples` equal fractions of its
// duration (linear interpolation between embedded samples).
Eigen::MatrixXd Resample(const std::vector<double>& time, const Eigen::MatrixXd& path, int samples) {
  Eigen::MatrixXd out(samples, path.cols());
  const double t0 = time.front(), t1 = time.back();
  const double span = t1 > t0 ? t1 - t0 : 1.0;
  std::size_t j = 0;
  for (int k = 0; k < samples; ++k) {
    const double u = t0 + span * k / (samples - 1.0);
    while (j + 2 < time.size() && time[j + 1] < u) ++j;
    const double a = time[j], b = time[std::min(j + 1, time.size() - 1)];
    const double f = b > a ? std::clamp((u - a) / (b - a), 0.0, 1.0) : 0.0;
    out.row(k) = (1 - f) * path.row(j) + f * path.row(std::min(j + 1, time.size() - 1));
  }
  return out;
}

// Session subsets keep every field of the dataset but the other sessions.
Trajectories SessionsOf(const Trajectories& all, const std::vector<int>& sessions) {
  Trajectories t;
  t.dataset_name = all.dataset_name;
  t.channel_names = all.channel_names;
  t.channel_units = all.channel_units;
  t.lower = all.lower;
  t.upper = all.upper;
  t.velocity_limit = all.velocity_limit;
  t.robot_urdf = all.robot_urdf;
  for (int s : sessions) t.sessions.push_back(all.sessions[s]);
  return t;
}

}  // namespace

bool AssessOptions::Check(std::string* error) const {
  if (embedding != "svd" && embedding != "isomap" && embedding != "stisomap") {
    *error = "assess.embedding = " + embedding + ": must be svd, isomap or stisomap";
    return false;
  }
  if (dims < 1) {
    *error = "assess.dims = " + std::to_string(dims) + ": must be >= 1";
    return false;
  }
  if (samples < 2) {
    *error = "assess.samples = " + std::to_string(samples) + ": must be >= 2";
    return false;
  }
  if (!(residual_weight >= 0 && residual_weight <= 1)) {
    *error = "assess.residual_weight = " + Fixed(residual_weight, 3) + ": must be in [0, 1]";
    return false;
  }
  return true;
}

const ParamTable<AssessOptions>& AssessParams() {
  static const ParamTable<AssessOptions> table =
      ParamTable<AssessOptions>("assess")
          .Choice("embedding", &AssessOptions::embedding, {"svd", "isomap", "stisomap"},
                  "shared embedding in which the consistency of each demonstrator's sessions is measured")
          .Int("dims", &AssessOptions::dims, 1, 100,
               "coordinates of the shared embedding used for the consistency")
          .Int("samples", &AssessOptions::samples, 2, 10000,
               "points each session is resampled to (equal fractions of its duration)")
          .Double("residual_weight", &AssessOptions::residual_weight, 0, 1,
                  "weight of the residual variance in the skill score (the spread gets the rest)")
          .String("skilled_label", &AssessOptions::skilled_label,
                  "skill label counted as skilled in AUC and accuracy");
  return table;
}

std::vector<double> SessionSpread(const Trajectories& trajectories, const MethodEmbedding& shared,
                                  const std::vector<std::string>& demonstrators,
                                  const AssessOptions& options) {
  const int dims = options.dims;
  if (dims > shared.coords.cols()) {
    throw InputError("assess.dims", "= " + std::to_string(dims) + " but the shared embedding has " +
                                        std::to_string(shared.coords.cols()) + " coordinates");
  }
  const std::vector<int> session_of = trajectories.SessionOfSample();
  const std::vector<int> offsets = trajectories.SessionOffsets();
  const int sessions = static_cast<int>(trajectories.sessions.size());
  // The embedded samples of each session, in time order.
  std::vector<std::vector<std::pair<std::int64_t, Eigen::Index>>> members(sessions);
  for (Eigen::Index p = 0; p < static_cast<Eigen::Index>(shared.point_index.size()); ++p) {
    const std::int64_t row = shared.point_index[p];
    if (row < 0 || row >= static_cast<std::int64_t>(session_of.size())) {
      throw InputError("embedding", "point_index " + std::to_string(row) + " is not a sample of the trajectories");
    }
    members[session_of[row]].push_back({row, p});
  }
  const Eigen::MatrixXd y = shared.coords.leftCols(dims);
  const Eigen::RowVectorXd centre = y.colwise().mean();
  const double radius = std::sqrt((y.rowwise() - centre).rowwise().squaredNorm().mean());
  std::vector<Eigen::MatrixXd> paths(sessions);
  std::vector<bool> usable(sessions, false);
  for (int s = 0; s < sessions; ++s) {
    auto& m = members[s];
    if (m.size() < 2) continue;
    std::sort(m.begin(), m.end());
    std::vector<double> time;
    Eigen::MatrixXd path(static_cast<Eigen::Index>(m.size()), dims);
    for (std::size_t i = 0; i < m.size(); ++i) {
      time.push_back(trajectories.sessions[s].time_s(m[i].first - offsets[s]));
      path.row(static_cast<Eigen::Index>(i)) = y.row(m[i].second);
    }
    paths[s] = Resample(time, path, options.samples);
    usable[s] = true;
  }
  // The consensus: the median over sessions at each fraction.
  Eigen::MatrixXd consensus(options.samples, dims);
  for (int k = 0; k < options.samples; ++k) {
    for (int c = 0; c < dims; ++c) {
      std::vector<double> v;
      for (int s = 0; s < sessions; ++s) {
        if (usable[s]) v.push_back(paths[s](k, c));
      }
      consensus(k, c) = v.empty() ? kNaN : Median(v);
    }
  }
  std::vector<double> spread;
  for (const auto& who : demonstrators) {
    double sum = 0;
    int count = 0;
    for (int s = 0; s < sessions; ++s) {
      if (!usable[s] || trajectories.sessions[s].demonstrator != who) continue;
      sum += (paths[s] - consensus).rowwise().squaredNorm().mean();
      ++count;
    }
    spread.push_back(count > 0 && radius > 0 ? std::sqrt(sum / count) / radius : kNaN);
  }
  return spread;
}

ResidualCurve OwnResidualCurve(const Trajectories& sessions, const ReusedOptions& reused,
                               Reporter& reporter, std::string* note) {
  NeighboursOptions neighbours = reused.neighbours;
  std::vector<std::string> notes;
  if (neighbours.connect == "error") {
    neighbours.connect = "connect";
    notes.push_back("neighbours.connect = error replaced by connect for single demonstrators");
  }
  // ST-Isomap's K-1 correspondences join a point to its counterparts in other
  // repetitions. A demonstrator's own sessions offer sessions-1 of them; the
  // picks beyond would be points at least tvwin samples away in time, whose
  // distance / c_ctn short-circuits the geodesics along the motion.
  const int sessions_count = static_cast<int>(sessions.sessions.size());
  if (neighbours.st_K > sessions_count) {
    neighbours.st_K = std::max(1, sessions_count);
    notes.push_back("neighbours.st_K capped at the demonstrator's session count");
  }
  if (note != nullptr) {
    note->clear();
    for (const auto& n : notes) *note += (note->empty() ? "" : "; ") + n;
  }
  const Eigen::MatrixXd points = NeighbourSpace(sessions, neighbours);
  const NeighbourGraph graph = BuildStGraph(points, sessions.SessionOffsets(), neighbours, reporter);
  EmbedOptions embed = reused.embed;
  embed.dims = std::min(embed.dims, std::max(1, graph.vertices() - 1));
  const MethodEmbedding embedding = EmbedGraph(graph, embed, reporter, "stisomap");
  ResidualCurve curve = GraphResidualVariance(graph, embedding, reused.residual, reporter);
  // A demonstrator with fewer points than dmax gets a curve padded with its
  // last value, so every curve has dmax entries.
  if (!curve.r.empty()) {
    curve.r.resize(reused.embed.dims, curve.r.back());
    curve.standard_error.resize(reused.embed.dims, 0.0);
  }
  return curve;
}

// (x - mean) / standard deviation over the entries; false (and unchanged)
// when there are fewer than three or they do not vary.
static bool StandardiseInPlace(std::vector<double>* values) {
  const std::size_t n = values->size();
  if (n < 3) return false;
  const double mean = std::accumulate(values->begin(), values->end(), 0.0) / n;
  double ss = 0;
  for (double v : *values) ss += (v - mean) * (v - mean);
  const double sd = std::sqrt(ss / (n - 1));
  if (!(sd > 1e-12)) return false;
  for (double& v : *values) v = (v - mean) / sd;
  return true;
}

double RocAuc(const std::vector<double>& scores, const std::vector<bool>& positive) {
  double wins = 0;
  long pairs = 0;
  for (std::size_t i = 0; i < scores.size(); ++i) {
    if (!positive[i]) continue;
    for (std::size_t j = 0; j < scores.size(); ++j) {
      if (positive[j]) continue;
      ++pairs;
      wins += scores[i] > scores[j] ? 1.0 : scores[i] == scores[j] ? 0.5 : 0.0;
    }
  }
  return pairs > 0 ? wins / pairs : kNaN;
}

double FitThreshold(const std::vector<double>& scores, const std::vector<bool>& positive) {
  std::vector<double> sorted = scores;
  std::sort(sorted.begin(), sorted.end());
  sorted.erase(std::unique(sorted.begin(), sorted.end()), sorted.end());
  if (sorted.empty()) return kNaN;
  // Candidates: below every score, between neighbours, above every score.
  std::vector<double> candidates{sorted.front() - 1.0};
  for (std::size_t i = 0; i + 1 < sorted.size(); ++i) candidates.push_back((sorted[i] + sorted[i + 1]) / 2);
  candidates.push_back(sorted.back() + 1.0);
  std::vector<int> correct;
  for (double t : candidates) {
    int c = 0;
    for (std::size_t i = 0; i < scores.size(); ++i) c += (scores[i] >= t) == positive[i] ? 1 : 0;
    correct.push_back(c);
  }
  const int best = *std::max_element(correct.begin(), correct.end());
  std::vector<double> good;
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    if (correct[i] == best) good.push_back(candidates[i]);
  }
  return good[good.size() / 2];
}

Assessment RunAssess(const Trajectories& trajectories, const Embeddings& embeddings,
                     const ReusedOptions& reused, const AssessOptions& options, Reporter& reporter) {
  if (trajectories.sessions.empty()) throw InputError("trajectories", "has no sessions to assess");
  Assessment result;
  result.dmax = reused.embed.dims;
  result.embedding = options.embedding;
  const MethodEmbedding& shared = embeddings.Method(options.embedding);

  // Demonstrators in order of first appearance, with their sessions.
  std::vector<std::string> names;
  std::map<std::string, std::vector<int>> sessions_of;
  for (int s = 0; s < static_cast<int>(trajectories.sessions.size()); ++s) {
    const std::string& who = trajectories.sessions[s].demonstrator;
    if (!sessions_of.count(who)) names.push_back(who);
    sessions_of[who].push_back(s);
  }
  const std::vector<double> spread = SessionSpread(trajectories, shared, names, options);

  nlohmann::json notes = nlohmann::json::array();
  const double w = options.residual_weight;
  std::vector<double> log_retained, log_spread;
  for (std::size_t i = 0; i < names.size(); ++i) {
    reporter.Progress(static_cast<double>(i) / names.size(), "embedding " + names[i] + "'s sessions");
    if (reporter.Cancelled()) throw Cancelled();
    const Trajectories own = SessionsOf(trajectories, sessions_of[names[i]]);
    DemonstratorSkill d;
    d.demonstrator = names[i];
    std::map<std::string, int> label_votes;
    for (const auto& s : own.sessions) {
      d.sessions.push_back(s.id);
      if (!s.skill.empty()) ++label_votes[s.skill];
    }
    for (const auto& [label, votes] : label_votes) {
      if (d.label.empty() || votes > label_votes[d.label]) d.label = label;
    }
    if (label_votes.size() > 1) {
      notes.push_back(d.demonstrator + "'s sessions carry different skill labels; " + d.label +
                      " (the most common) is used");
    }
    d.points = own.TotalSamples();
    std::string note;
    const ResidualCurve curve = OwnResidualCurve(own, reused, reporter, &note);
    if (!note.empty() && std::find(notes.begin(), notes.end(), note) == notes.end()) notes.push_back(note);
    d.residual = curve.r;
    d.elbow = curve.elbow;
    d.residual_2d = d.residual.size() >= 2 ? d.residual[1] : d.residual.front();
    d.retained = d.residual.size() >= 2
                     ? std::accumulate(d.residual.begin() + 1, d.residual.end(), 0.0) /
                           static_cast<double>(d.residual.size() - 1)
                     : d.residual.front();
    d.spread = spread[i];
    log_retained.push_back(std::log10(std::max(d.retained, kFloor)));
    log_spread.push_back(std::log10(std::max(std::isfinite(d.spread) ? d.spread : 1.0, kFloor)));
    d.threshold = kNaN;
    result.demonstrators.push_back(std::move(d));
  }
  // Each term is standardised across the demonstrators assessed, so that
  // neither dominates by its scale: the residual's logarithm spans decades
  // where one demonstrator's curve happens to vanish, the spread's a
  // fraction of one.
  std::vector<double> z_retained = log_retained, z_spread = log_spread;
  const bool standardised = StandardiseInPlace(&z_retained) && StandardiseInPlace(&z_spread);
  if (standardised) {
    log_retained = z_retained;
    log_spread = z_spread;
  }
  for (std::size_t i = 0; i < result.demonstrators.size(); ++i) {
    result.demonstrators[i].score = -(w * log_retained[i] + (1 - w) * log_spread[i]);
  }
  reporter.Progress(1.0, "scoring");

  // Ranks: most skilled first (ties broken by name).
  auto& ds = result.demonstrators;
  std::sort(ds.begin(), ds.end(), [](const DemonstratorSkill& a, const DemonstratorSkill& b) {
    return a.score != b.score ? a.score > b.score : a.demonstrator < b.demonstrator;
  });
  const int m = static_cast<int>(ds.size());
  for (int i = 0; i < m; ++i) ds[i].rank = i + 1;

  // Against the labels, where there are some.
  std::vector<std::string> labels;
  for (const auto& d : ds) {
    if (!d.label.empty() && std::find(labels.begin(), labels.end(), d.label) == labels.end()) {
      labels.push_back(d.label);
    }
  }
  std::sort(labels.begin(), labels.end());
  const bool named = std::find(labels.begin(), labels.end(), options.skilled_label) != labels.end();
  const bool learned = !named && labels.size() == 2;
  // The label that scores higher on average among `members` (learned case).
  auto higher_label = [&](const std::vector<int>& members) -> std::string {
    std::map<std::string, std::pair<double, int>> sum;
    for (int i : members) {
      sum[ds[i].label].first += ds[i].score;
      sum[ds[i].label].second += 1;
    }
    if (sum.size() != 2) return "";
    const auto& a = *sum.begin();
    const auto& b = *std::next(sum.begin());
    return a.second.first / a.second.second >= b.second.first / b.second.second ? a.first : b.first;
  };
  std::vector<int> labelled;
  for (int i = 0; i < m; ++i) {
    if (!ds[i].label.empty()) labelled.push_back(i);
  }
  const std::string positive = named ? options.skilled_label : learned ? higher_label(labelled) : "";
  result.auc = kNaN;
  result.accuracy = kNaN;
  if (!positive.empty()) {
    result.positive_label = positive;
    auto negative_of = [&](const std::string& pos) {
      if (labels.size() == 2) return labels[0] == pos ? labels[1] : labels[0];
      return "not " + pos;
    };
    // Leave one demonstrator out: the threshold (and, when learned, which
    // label is skilled) comes from the others only.
    int correct = 0;
    for (int h : labelled) {
      std::vector<int> train;
      for (int i : labelled) {
        if (i != h) train.push_back(i);
      }
      const std::string pos = named ? positive : higher_label(train);
      std::vector<double> scores;
      std::vector<bool> is_pos;
      for (int i : train) {
        scores.push_back(ds[i].score);
        is_pos.push_back(ds[i].label == pos);
      }
      const bool both = std::count(is_pos.begin(), is_pos.end(), true) > 0 &&
                        std::count(is_pos.begin(), is_pos.end(), false) > 0;
      if (pos.empty() || !both) {
        ds[h].level = "not assessed (the others carry one label only)";
        continue;
      }
      ds[h].threshold = FitThreshold(scores, is_pos);
      const bool predicted = ds[h].score >= ds[h].threshold;
      ds[h].level = predicted ? pos : negative_of(pos);
      ++result.folds;
      correct += predicted == (ds[h].label == pos) ? 1 : 0;
    }
    if (result.folds > 0) result.accuracy = static_cast<double>(correct) / result.folds;
    std::vector<double> scores;
    std::vector<bool> is_pos;
    for (int i : labelled) {
      scores.push_back(ds[i].score);
      is_pos.push_back(ds[i].label == positive);
    }
    result.auc = RocAuc(scores, is_pos);
    // Demonstrators without a label get the threshold fitted on every
    // labelled one.
    const double all_threshold = FitThreshold(scores, is_pos);
    for (auto& d : ds) {
      if (!d.label.empty()) continue;
      d.threshold = all_threshold;
      d.level = d.score >= all_threshold ? positive : negative_of(positive);
    }
    if (learned) {
      notes.push_back("assess.skilled_label '" + options.skilled_label +
                      "' is no label of this dataset; the skilled one of the two labels is the one "
                      "whose other demonstrators score higher, fold by fold");
    }
  } else {
    for (auto& d : ds) d.level = "rank " + std::to_string(d.rank) + " of " + std::to_string(m);
    if (!labels.empty()) {
      notes.push_back("labels present but none is '" + options.skilled_label +
                      "' and there are not exactly two: ranking only");
    }
  }

  result.score_rule = std::string("score = -(") + Fixed(w, 2) + (standardised ? " z(log10 R) + " : " log10 R + ") +
                      Fixed(1 - w, 2) + (standardised ? " z(log10 spread))" : " log10 spread)") +
                      (standardised ? ", z = standardised across the demonstrators assessed" : "") +
                      ": R = mean residual variance R(d), d = 2.." +
                      std::to_string(result.dmax) +
                      ", of the demonstrator's sessions embedded alone with ST-Isomap; spread = "
                      "RMS distance of their sessions from the median path in the " +
                      options.embedding + " embedding (" + std::to_string(options.dims) +
                      " coordinates, sessions resampled at " + std::to_string(options.samples) +
                      " fractions of their duration) over that embedding's RMS radius; "
                      "higher = more skilled";
  result.info = {{"neighbours", NeighboursParams().ToJson(reused.neighbours)},
                 {"embed", EmbedParams().ToJson(reused.embed)},
                 {"residual", ResidualParams().ToJson(reused.residual)},
                 {"notes", notes}};
  if (result.labelled() && result.folds > 0) {
    const int correct = static_cast<int>(std::lround(result.accuracy * result.folds));
    result.summary = "assessed " + std::to_string(m) + " demonstrators against their labels: AUC " +
                     Fixed(result.auc, 2) + ", accuracy " + std::to_string(correct) + "/" +
                     std::to_string(result.folds) + " (leave-one-demonstrator-out); most skilled: " +
                     ds.front().demonstrator;
  } else {
    result.summary = "ranked " + std::to_string(m) + " demonstrators by skill score" +
                     (labels.empty() ? " (no skill labels)" : "") + "; most skilled: " +
                     ds.front().demonstrator;
  }
  return result;
}

}  // namespace demoplan
