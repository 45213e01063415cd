#include "stages/assess/assess.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <numeric>
#include <set>
#include <sstream>
#include <stdexcept>

#include <Spectra/MatOp/DenseSymMatProd.h>
#include <Spectra/SymEigsSolver.h>

#include "common/error.h"
#include "common/format.h"
#include "stages/assess/model.h"

namespace demoplan {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::vector<std::string> SplitList(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    const auto first = item.find_first_not_of(" \t");
    const auto last = item.find_last_not_of(" \t");
    if (first != std::string::npos) out.push_back(item.substr(first, last - first + 1));
  }
  return out;
}

// The fixed features; Features() appends one path length per group.
const std::vector<FeatureDef>& FixedFeatures() {
  static const std::vector<FeatureDef> features = {
      {"residual", "", -1, true, false,
       "mean of R(d), d = 2..dmax, of the demonstrator's sessions embedded alone with ST-Isomap "
       "(the run's neighbours, embed and residual parameters; exact MDS; K capped at their session "
       "count), R(d) = 1 - rho^2(geodesic distances, distances in d dimensions) (Tenenbaum et al. "
       "2000): the variance their demonstrations retain beyond the planning space's dimensions "
       "(Melchior & Simmons, fig. 8). Of the demonstrator's set of sessions. Lower = more skilled. "
       "Not in the default score: one set of sessions per demonstrator gives no estimate of its "
       "reliability, and it did not order simulated skill groups (bench/assess_sweep); "
       "assess.score_features adds it"},
      {"residual_2d", "", -1, true, false,
       "R(2) of the same curve. Reported, not in the default score (it repeats `residual`)"},
      {"spread", "", -1, true, true,
       "distance from the group's median path in the shared embedding: each session's embedded "
       "path (the first assess.dims coordinates of assess.embedding) resampled at assess.samples "
       "equal fractions of its duration, its RMS distance from the coordinate-wise median over "
       "every session, over the embedding's RMS radius; a demonstrator's value is the RMS over "
       "their sessions. Lower = more skilled"},
      {"variability", "", -1, true, true,
       "consistency across one's own sessions: each session's active span in channel space (each "
       "channel group divided by its RMS radius over the dataset) resampled at assess.samples equal "
       "fractions of its active time, its RMS distance from the coordinate-wise median of the same "
       "demonstrator's sessions; a demonstrator's value is the RMS over their sessions. Needs two "
       "sessions. Lower = more skilled",
       false},
      {"task_time", "s", -1, true, true,
       "active time t_end - t_start: from the first to the last sample at which some channel group "
       "moves faster than assess.idle_fraction times its reference speed (the median over the "
       "dataset's sessions of each session's 95th-percentile speed of that group), on the denoised "
       "trajectory: idle head and tail are left out. Lower = more skilled"},
      {"idle_time", "s", -1, false, true,
       "hesitation time inside the active span: the total length of the pauses, runs in which "
       "every group moves slower than that idle speed for at least assess.idle_min_s. Lower = more "
       "skilled"},
      {"economy", "", +1, true, true,
       "economy of motion: the geometric mean over channel groups of L~_g / L_g, where L_g = "
       "sum |q_g(t+1) - q_g(t)| is the group's path length over the active span and L~_g the median "
       "of it over the dataset's sessions (the median demonstration); 1 = as long as the median "
       "demonstration, 0.5 = twice as long. Higher = more skilled"},
      {"sparc", "", +1, false, true,
       "smoothness, spectral arc length (Balasubramanian, Melendez-Calderon, Roby-Brami & Burdet "
       "2015) of each group's speed over the active span of the denoised trajectory: the magnitude "
       "spectrum (zero-padded to 2^(ceil(log2 n) + 4) points, normalised by its maximum) over "
       "0..assess.sparc_cutoff_hz up to the last frequency whose amplitude reaches "
       "assess.sparc_amplitude, SPARC = -sum sqrt((df / f_c)^2 + dV^2); mean over groups. Nearer "
       "0 = smoother = more skilled"},
      {"ldlj", "", +1, false, true,
       "smoothness, log dimensionless jerk (Hogan & Sternad 2009; Balasubramanian et al. 2015) of "
       "each group's velocity v over the active span: -ln( T^3 / v_peak^2 * integral "
       "|d^2 v / dt^2|^2 dt ); mean over groups. Higher = smoother = more skilled"},
      {"submovements", "", -1, false, true,
       "number of sub-movements: peaks of each group's speed over the active span whose prominence "
       "(scipy's definition) is at least assess.peak_prominence times the group's reference speed "
       "and whose height is above the idle speed, summed over groups. Lower = more skilled"},
      {"tremor", "", -1, true, true,
       "hand tremor while holding and positioning, on the logged (not denoised) samples of the "
       "active span at which the group moves slower than assess.tremor_slow_fraction times its "
       "reference speed: per channel group the median distance of those samples from their local "
       "trend (a quartic Savitzky-Golay fit over assess.tremor_window_s, which follows voluntary "
       "motion and leaves what is faster, the band denoising removes), over the median of that "
       "among the dataset's sessions; the geometric mean over groups. 1 = as much as the median "
       "session. Lower = more skilled"},
  };
  return features;
}

const char* kPathLengthFormula =
    "path length of channel group g over the active span, sum |q_g(t+1) - q_g(t)| in the group's "
    "units: rad for joints (channels in rad or deg, or with joint limits), m for a tool tip "
    "(channels <stem>_x, _y, _z with a length unit). Reported, not in the default score (economy "
    "holds it). Lower = more skilled";

bool KnownFeature(const std::string& name) {
  if (name.rfind("path_length:", 0) == 0) return name.size() > 12;
  for (const auto& f : FixedFeatures()) {
    if (f.name == name) return true;
  }
  return false;
}

// The level order of the labels; `note` explains when there is none.
std::vector<std::string> OrderLevels(const std::vector<std::string>& labels,
                                     const std::vector<std::string>& skill_levels,
                                     const std::string& skilled_label, std::string* note) {
  std::set<std::string> present(labels.begin(), labels.end());
  present.erase("");
  std::vector<std::string> levels;
  if (!skill_levels.empty()) {
    for (const auto& l : skill_levels) {
      if (present.count(l)) levels.push_back(l);
    }
    for (const auto& l : present) {
      if (std::find(skill_levels.begin(), skill_levels.end(), l) == skill_levels.end()) {
        *note = "label '" + l + "' is not in skill_levels; its demonstrators are not assessed against labels";
      }
    }
  } else if (present.size() == 2 && present.count(skilled_label)) {
    for (const auto& l : present) {
      if (l != skilled_label) levels.push_back(l);
    }
    levels.push_back(skilled_label);
  } else if (present.size() >= 2) {
    std::string list;
    for (const auto& l : present) list += (list.empty() ? "" : ", ") + l;
    *note = "the skill labels (" + list +
            ") have no order: add `skill_levels: [lowest, ..., highest]` to dataset.yaml (or set "
            "assess.skilled_label to one of two labels) to assess against them";
  }
  if (levels.size() < 2) levels.clear();
  return levels;
}

// The sentence on whether a combined score reaches the best single feature
// by one measure; "" when the measure is not available.
std::string CompareWithBest(const std::string& measure, double combined, double supervised,
                            const std::vector<FeatureAgreement>& agreement,
                            double FeatureAgreement::*field) {
  double best = -std::numeric_limits<double>::infinity();
  std::string best_name;
  for (const auto& a : agreement) {
    if (std::isfinite(a.*field) && a.*field > best) {
      best = a.*field;
      best_name = a.name;
    }
  }
  if (best_name.empty() || !std::isfinite(combined)) return "";
  auto judge = [&](double value) {
    return FixedOrDash(value, 3) + (value >= best - 1e-9 ? " is at least as good as " : " is NOT as good as ") +
           "the best single feature, " + best_name + " (" + FixedOrDash(best, 3) + ")";
  };
  std::string text = measure + ": the combined score's " + judge(combined);
  if (std::isfinite(supervised)) text += "; the supervised model's (held out) " + judge(supervised);
  return text;
}

}  // namespace

namespace {

// assess.score_features names at least one feature, each known.
bool CheckScoreFeatures(const std::vector<std::string>& features, std::string* error) {
  if (features.empty()) {
    return OptionRule(false, error, "assess.score_features is empty: name at least one feature");
  }
  for (const auto& name : features) {
    if (KnownFeature(name)) continue;
    std::string known;
    for (const auto& f : FixedFeatures()) known += (known.empty() ? "" : ", ") + f.name;
    return OptionRule(false, error, "assess.score_features: unknown feature '" + name +
                                        "' (known: " + known + ", path_length:<group>)");
  }
  return true;
}

}  // namespace

bool AssessOptions::Check(std::string* error) const {
  return AssessParams().Check(*this, error) && CheckScoreFeatures(ScoreFeatures(), error) &&
         OptionAtMost(error, "assess.prior_reliability", prior_reliability,
                      "assess.max_reliability", max_reliability);
}

KinematicsOptions AssessOptions::Kinematics() const {
  KinematicsOptions k;
  k.idle_fraction = idle_fraction;
  k.idle_min_s = idle_min_s;
  k.peak_prominence = peak_prominence;
  k.sparc_cutoff_hz = sparc_cutoff_hz;
  k.sparc_amplitude = sparc_amplitude;
  return k;
}

std::vector<std::string> AssessOptions::ScoreFeatures() const { return SplitList(score_features); }

const ParamTable<AssessOptions>& AssessParams() {
  using O = AssessOptions;
  static const ParamTable<O> table =
      ParamTable<O>("assess")
          .Choice("embedding", &O::embedding, PlanningEmbeddingChoices(),
                  "shared embedding in which the spread about the group's median path is measured")
          .Int("dims", &O::dims, 1, 100, "coordinates of the shared embedding used for the spread")
          .Int("samples", &O::samples, 2, 10000,
               "points each session is resampled to for the median paths (equal fractions of its duration)")
          .String("score_features", &O::score_features,
                  "features combined into the skill score, comma-separated (see the features below)")
          .Double("prior_reliability", &O::prior_reliability, 1e-6, 0.999,
                  "reliability assumed where it cannot be estimated (residual; one session per demonstrator)")
          .Double("max_reliability", &O::max_reliability, 0, 0.999,
                  "reliabilities above this count as this in the score's weights")
          .Double("clip", &O::clip, 0.5, 100, "standardised features are clipped to +-clip")
          .Double("idle_fraction", &O::idle_fraction, 0, 1,
                  "idle: every channel group slower than this fraction of its reference speed")
          .Double("idle_min_s", &O::idle_min_s, 0, 60, "shortest pause counted as idle time (s)")
          .Double("peak_prominence", &O::peak_prominence, 0, 10,
                  "a sub-movement's speed peak rises this fraction of the reference speed above its surroundings")
          .Double("sparc_cutoff_hz", &O::sparc_cutoff_hz, 0.1, 1000, "SPARC: highest frequency considered (Hz)")
          .Double("sparc_amplitude", &O::sparc_amplitude, 0, 1,
                  "SPARC: amplitude threshold of the adaptive cutoff frequency")
          .Double("tremor_window_s", &O::tremor_window_s, 0.01, 10,
                  "tremor: width of the local quartic trend the logged samples are compared with (s)")
          .Double("tremor_slow_fraction", &O::tremor_slow_fraction, 0, 10,
                  "tremor: measured where a group moves slower than this fraction of its reference speed")
          .Int("max_points", &O::max_points, 0, 100000000,
               "points of a demonstrator's own ST-Isomap embedding beyond which sessions are thinned (0: never)")
          .String("skilled_label", &O::skilled_label,
                  "with two skill labels and no skill_levels in dataset.yaml: the skilled one")
          .Bool("supervised", &O::supervised,
                "fit the ordinal model to ordered skill labels (evaluated leave-one-demonstrator-out)")
          .Bool("signed_weights", &O::signed_weights,
                "the supervised model's weights keep each feature's meaning (no feature counts the wrong way)");
  return table;
}

std::vector<FeatureDef> Features(const std::vector<ChannelGroup>& groups) {
  std::vector<FeatureDef> features = FixedFeatures();
  for (const auto& g : groups) {
    features.push_back({"path_length:" + g.name, g.unit, -1, true, true, kPathLengthFormula});
  }
  return features;
}

std::string FeatureDocumentation() {
  std::string text;
  for (const auto& f : FixedFeatures()) {
    text += f.name + (f.unit.empty() ? "" : " [" + f.unit + "]") + ": " + f.formula + ".\n";
  }
  text += std::string("path_length:<group>: ") + kPathLengthFormula + ".\n";
  text +=
      "score: z_j = (T(x_j) - median) / (1.4826 MAD) over the demonstrators (T = log for ratio "
      "scales), clipped to +-assess.clip; w_j = sqrt(r_j) / (1 - r_j) with r_j the reliability of a "
      "demonstrator's mean, ICC(1,k) = 1 - MS_within / MS_between over their sessions (capped at "
      "assess.max_reliability; assess.prior_reliability where not estimable); score = sum_j w_j s_j "
      "z_j / sum_j w_j over the features measured, s_j = +1 where higher means more skilled, -1 "
      "where lower does. Higher = more skilled.\n";
  text +=
      "supervised: where the labels are ordered, a proportional-odds logistic model P(level <= k) = "
      "sigma(theta_k - sum_j w_j s_j z_j) with penalty (lambda / 2)|w|^2, w >= 0 "
      "(assess.signed_weights), lambda from {0.01, 0.1, 1, 10, 100} by an inner cross-validation "
      "(held-out log loss), evaluated leave-one-demonstrator-out: AUC of the highest level against "
      "the lowest, Spearman's rho against the level order and the ratings, accuracy of the "
      "predicted levels.\n";
  return text;
}

std::vector<EmbeddedPath> EmbeddedPaths(const Trajectories& trajectories, const MethodEmbedding& shared,
                                        int dims) {
  if (dims > shared.coords.cols()) {
    throw InputError("assess.dims", "= " + std::to_string(dims) + " but the shared embedding has " +
                                        std::to_string(shared.coords.cols()) + " coordinates");
  }
  const std::vector<int> session_of = trajectories.SessionOfSample();
  const std::vector<int> offsets = trajectories.SessionOffsets();
  const int sessions = static_cast<int>(trajectories.sessions.size());
  std::vector<std::vector<std::pair<std::int64_t, Eigen::Index>>> members(sessions);
  for (Eigen::Index p = 0; p < static_cast<Eigen::Index>(shared.point_index.size()); ++p) {
    const std::int64_t row = shared.point_index[p];
    if (row < 0 || row >= static_cast<std::int64_t>(session_of.size())) {
      throw InputError("embedding", "point_index " + std::to_string(row) + " is not a sample of the trajectories");
    }
    members[session_of[row]].push_back({row, p});
  }
  std::vector<EmbeddedPath> paths(sessions);
  for (int s = 0; s < sessions; ++s) {
    auto& m = members[s];
    std::sort(m.begin(), m.end());
    EmbeddedPath& path = paths[s];
    path.coords.resize(static_cast<Eigen::Index>(m.size()), dims);
    for (std::size_t i = 0; i < m.size(); ++i) {
      path.time_s.push_back(trajectories.sessions[s].time_s(m[i].first - offsets[s]));
      path.coords.row(static_cast<Eigen::Index>(i)) = shared.coords.row(m[i].second).head(dims);
    }
  }
  return paths;
}

std::vector<double> SessionSpread(const Trajectories& trajectories, const MethodEmbedding& shared,
                                  const std::vector<std::string>& demonstrators,
                                  const AssessOptions& options) {
  const std::vector<EmbeddedPath> paths = EmbeddedPaths(trajectories, shared, options.dims);
  SkillModel model;
  model.samples = options.samples;
  model.dims = options.dims;
  SetReferences(trajectories, nullptr, paths, &model);
  std::vector<double> spread;
  for (const auto& who : demonstrators) {
    double sum = 0;
    int count = 0;
    for (std::size_t s = 0; s < paths.size(); ++s) {
      if (paths[s].coords.rows() < 2 || trajectories.sessions[s].demonstrator != who) continue;
      sum += std::pow(RmsDistance(ResampleByTime(paths[s].time_s, paths[s].coords, model.samples),
                                  model.consensus),
                      2);
      ++count;
    }
    spread.push_back(count > 0 && model.embedding_radius > 0 ? std::sqrt(sum / count) / model.embedding_radius
                                                             : kNaN);
  }
  return spread;
}

MdsResult TopEigenpairsMds(const GeodesicMatrix& distances, int dims, Reporter& reporter) {
  const int n = distances.size();
  if (n > kDenseMdsLimit || dims + 2 >= n) return ClassicalMds(distances, dims, reporter);
  const Eigen::MatrixXd b = CentredGram(distances);
  Spectra::DenseSymMatProd<double> op(b);
  const int ncv = std::min(n, std::max(2 * dims + 1, 20));
  Spectra::SymEigsSolver<Spectra::DenseSymMatProd<double>> eigs(op, dims, ncv);
  eigs.init();
  // Spectra 1.0's restarted Lanczos can throw from its tridiagonal QR on
  // some finite symmetric matrices (yixuan/spectra#122, #149; seen here on a
  // single session's geodesics); the dense solver decides then.
  try {
    eigs.compute(Spectra::SortRule::LargestAlge, 1000, 1e-10);
  } catch (const std::runtime_error&) {
    return ClassicalMds(distances, dims, reporter);
  }
  if (eigs.info() != Spectra::CompInfo::Successful) return ClassicalMds(distances, dims, reporter);
  return MdsFromEigenpairs(eigs.eigenvalues(), eigs.eigenvectors(), dims,
                           "spectra (top " + std::to_string(dims) + " eigenpairs, dense B)");
}

ResidualCurve OwnResidualCurve(const Trajectories& sessions, const ReusedOptions& reused, int thin,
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
  Trajectories own = sessions;
  if (thin > 1) {
    // Every thin-th sample, with the temporal windows (in samples) shrunk
    // alike so that they span the same time.
    for (Session& s : own.sessions) {
      const Eigen::Index kept = (s.q.rows() + thin - 1) / thin;
      Eigen::VectorXd time(kept);
      Eigen::MatrixXd q(kept, s.q.cols());
      for (Eigen::Index i = 0; i < kept; ++i) {
        time[i] = s.time_s[i * thin];
        q.row(i) = s.q.row(i * thin);
      }
      s.time_s = std::move(time);
      s.q = std::move(q);
    }
    neighbours.st_window = std::max(1, static_cast<int>(std::lround(neighbours.st_window / double(thin))));
    neighbours.st_trivial_window =
        std::max(1, static_cast<int>(std::lround(neighbours.st_trivial_window / double(thin))));
    notes.push_back("each demonstrator's sessions thinned to every " + std::to_string(thin) +
                    "th sample for their own embedding (assess.max_points), ST windows shrunk alike");
  }
  if (note != nullptr) {
    note->clear();
    for (const auto& n : notes) *note += (note->empty() ? "" : "; ") + n;
  }
  const Eigen::MatrixXd points = NeighbourSpace(own, neighbours);
  const NeighbourGraph graph = BuildStGraph(points, own.SessionOffsets(), neighbours, reporter);
  RequireConnected(graph, "stisomap (one demonstrator)");
  const int dims = std::min(reused.embed.dims, std::max(1, graph.vertices() - 1));
  // Exact: the geodesic matrix serves both the MDS and the residual.
  const GeodesicMatrix geodesics = AllPairsGeodesics(graph, "stisomap", reporter);
  const MdsResult mds = TopEigenpairsMds(geodesics, dims, reporter);
  ResidualCurve curve = ResidualVariance(MatrixDistances(geodesics), mds.coords, reused.residual, reporter);
  // A demonstrator with fewer points than dmax gets a curve padded with its
  // last value, so every curve has dmax entries.
  if (!curve.r.empty()) {
    curve.r.resize(reused.embed.dims, curve.r.back());
    curve.standard_error.resize(reused.embed.dims, 0.0);
    curve.elbow = ElbowDimension(curve.r, reused.residual.elbow_drop);
  }
  return curve;
}

namespace {

// The run's notes in the order they arose, each once.
class RunNotes {
 public:
  void Add(const std::string& text) {
    if (!text.empty() && std::find(notes_.begin(), notes_.end(), text) == notes_.end()) notes_.push_back(text);
  }
  const nlohmann::json& json() const { return notes_; }

 private:
  nlohmann::json notes_ = nlohmann::json::array();
};

// The demonstrators in order of first appearance, with their sessions.
struct Cohort {
  std::vector<std::string> names;
  std::vector<std::vector<int>> members;  // session indices per demonstrator
  std::vector<int> demonstrator_of;       // per session
  int size() const { return static_cast<int>(names.size()); }
};

Cohort GroupByDemonstrator(const Trajectories& trajectories) {
  Cohort cohort;
  std::map<std::string, int> index_of;
  for (int s = 0; s < static_cast<int>(trajectories.sessions.size()); ++s) {
    const std::string& who = trajectories.sessions[s].demonstrator;
    auto it = index_of.find(who);
    if (it == index_of.end()) {
      it = index_of.emplace(who, cohort.size()).first;
      cohort.names.push_back(who);
      cohort.members.emplace_back();
    }
    cohort.members[it->second].push_back(s);
    cohort.demonstrator_of.push_back(it->second);
  }
  return cohort;
}

// The model's options, references and features, and the thinning that
// keeps every demonstrator's own embedding within assess.max_points.
SkillModel MakeSkillModel(const Trajectories& trajectories, const Trajectories* raw,
                          const std::vector<EmbeddedPath>& paths, const Cohort& cohort,
                          const AssessOptions& options) {
  SkillModel model;
  model.kinematics = options.Kinematics();
  model.samples = options.samples;
  model.embedding = options.embedding;
  model.dims = options.dims;
  model.clip = options.clip;
  model.tremor_window_s = options.tremor_window_s;
  model.tremor_slow_fraction = options.tremor_slow_fraction;
  SetReferences(trajectories, raw, paths, &model);
  model.features = Features(model.groups);
  int most_points = 0;
  for (const auto& own : cohort.members) {
    int points = 0;
    for (int s : own) points += static_cast<int>(trajectories.sessions[s].q.rows());
    most_points = std::max(most_points, points);
  }
  model.thin = options.max_points > 0 ? std::max(1, (most_points + options.max_points - 1) / options.max_points) : 1;
  return model;
}

std::vector<std::string> FeatureNames(const SkillModel& model) {
  std::vector<std::string> names;
  for (const auto& def : model.features) names.push_back(def.name);
  return names;
}

// Which features assess.score_features puts in the score; a name that is
// not a feature of this dataset (a path length of an absent group) is an
// input error.
std::vector<bool> ScoreColumns(const SkillModel& model, const std::vector<std::string>& feature_names,
                               const AssessOptions& options) {
  const int f = static_cast<int>(feature_names.size());
  std::vector<bool> in_score(f, false);
  for (const auto& name : options.ScoreFeatures()) {
    const int j = static_cast<int>(std::find(feature_names.begin(), feature_names.end(), name) -
                                   feature_names.begin());
    if (j >= f) {
      std::string groups;
      for (const auto& g : model.groups) groups += (groups.empty() ? "" : ", ") + g.name;
      throw InputError("assess.score_features", "'" + name + "' is not a feature of this dataset (channel groups: " +
                                                    groups + ")");
    }
    in_score[j] = true;
  }
  return in_score;
}

// The score's standardisation and reliability weights: each feature's
// robust scale over the demonstrators, its reliability across their
// sessions, and w = sqrt(r) / (1 - r) for the score features.
void WeighFeatures(const FeatureMatrix& fm, const Cohort& cohort, const std::vector<bool>& in_score,
                   const AssessOptions& options, SkillModel* model, RunNotes* notes) {
  const int f = static_cast<int>(model->features.size());
  const int m = cohort.size();
  model->scale.resize(f);
  model->reliability.assign(f, kNaN);
  model->weight.assign(f, 0.0);
  bool prior_used = false;
  for (int j = 0; j < f; ++j) {
    std::vector<double> values;
    for (int d = 0; d < m; ++d) values.push_back(model->Transformed(j, fm.demonstrator(d, j)));
    model->scale[j] = RobustLocationScale(values);
    if (model->features[j].per_session && model->features[j].replicated) {
      std::vector<double> session_values;
      for (Eigen::Index s = 0; s < fm.session.rows(); ++s) {
        session_values.push_back(model->Transformed(j, fm.session(s, j)));
      }
      model->reliability[j] = MeanReliability(session_values, cohort.demonstrator_of, m);
    }
    if (!in_score[j]) continue;
    double r = model->reliability[j];
    if (!std::isfinite(r)) {
      r = options.prior_reliability;
      prior_used = true;
    }
    r = std::min(r, options.max_reliability);
    model->weight[j] = std::sqrt(r) / (1 - r);
  }
  double total_weight = 0;
  for (int j = 0; j < f; ++j) total_weight += model->weight[j];
  if (!(total_weight > 0)) {
    for (int j = 0; j < f; ++j) model->weight[j] = in_score[j] ? 1.0 : 0.0;
    notes->Add("no score feature separates demonstrators more than it varies between their sessions; the "
               "score features are weighted equally");
  }
  if (prior_used) {
    notes->Add("reliability not estimable for some score features (a demonstrator's set of sessions, or one "
               "session each): assess.prior_reliability = " + Fixed(options.prior_reliability, 2) + " used");
  }
}

// Demonstrator d's sessions, majority label, mean rating, features and
// score (not yet ranked).
DemonstratorSkill ScoreDemonstrator(int d, const Trajectories& trajectories, const Cohort& cohort,
                                    const FeatureMatrix& fm, const SkillModel& model, int dmax, RunNotes* notes) {
  DemonstratorSkill skill;
  skill.demonstrator = cohort.names[d];
  std::map<std::string, int> votes;
  std::vector<double> ratings;
  for (int s : cohort.members[d]) {
    const Session& session = trajectories.sessions[s];
    skill.sessions.push_back(session.id);
    skill.points += session.q.rows();
    if (!session.skill.empty()) ++votes[session.skill];
    ratings.push_back(session.rating);
  }
  for (const auto& [label, count] : votes) {
    if (skill.label.empty() || count > votes[skill.label]) skill.label = label;
  }
  if (votes.size() > 1) {
    notes->Add(skill.demonstrator + "'s sessions carry different skill labels; " + skill.label +
               " (the most common) is used");
  }
  double rating_sum = 0;
  int rated = 0;
  for (double r : ratings) {
    if (std::isfinite(r)) rating_sum += r, ++rated;
  }
  skill.rating = rated > 0 ? rating_sum / rated : kNaN;
  skill.residual = fm.curves[d].r;
  if (skill.residual.empty()) skill.residual.assign(dmax, kNaN);
  skill.elbow = fm.curves[d].elbow;
  const int f = static_cast<int>(model.features.size());
  skill.features.resize(f);
  for (int j = 0; j < f; ++j) skill.features[j] = fm.demonstrator(d, j);
  skill.residual_2d = skill.features[kResidual2d];
  skill.retained = skill.features[kResidual];
  skill.spread = skill.features[kSpread];
  skill.score = model.Score(skill.features, &skill.contributions);
  skill.supervised_score = kNaN;
  return skill;
}

// Each session's own features; its score takes a set's features at its
// demonstrator's value.
std::vector<SessionSkill> ScoreSessions(const Trajectories& trajectories, const Cohort& cohort,
                                        const FeatureMatrix& fm, const SkillModel& model) {
  const int f = static_cast<int>(model.features.size());
  std::vector<SessionSkill> sessions;
  for (Eigen::Index s = 0; s < fm.session.rows(); ++s) {
    SessionSkill k;
    const Session& session = trajectories.sessions[s];
    k.id = session.id;
    k.demonstrator = session.demonstrator;
    k.rating = session.rating;
    k.features.resize(f);
    std::vector<double> row(f);
    for (int j = 0; j < f; ++j) {
      k.features[j] = fm.session(s, j);
      row[j] = model.features[j].per_session ? fm.session(s, j) : fm.demonstrator(cohort.demonstrator_of[s], j);
    }
    k.score = model.Score(row, nullptr);
    sessions.push_back(std::move(k));
  }
  return sessions;
}

// The demonstrators against the level order and the ratings: the measures
// every feature and score is judged by.
struct LevelAgreement {
  int k_levels = 0;
  std::vector<int> level_of;        // per demonstrator; -1: no level
  std::vector<double> level_value;  // level_of as a number; NaN: none
  std::vector<double> rating;
  std::vector<bool> extreme;        // at the lowest or the highest level
  std::vector<bool> highest;

  // AUC of the highest level against the lowest, over those two only.
  double Auc(const std::vector<double>& values) const {
    if (k_levels < 2) return kNaN;
    std::vector<double> v;
    std::vector<bool> positive;
    for (std::size_t d = 0; d < values.size(); ++d) {
      if (!extreme[d]) continue;
      v.push_back(values[d]);
      positive.push_back(highest[d]);
    }
    return RocAuc(v, positive);
  }
  double LevelRho(const std::vector<double>& values) const {
    return k_levels < 2 ? kNaN : Spearman(values, level_value);
  }
  int labelled() const {
    return static_cast<int>(std::count_if(level_of.begin(), level_of.end(), [](int l) { return l >= 0; }));
  }
};

LevelAgreement MatchLevels(const Assessment& result) {
  const int m = static_cast<int>(result.demonstrators.size());
  LevelAgreement levels;
  levels.k_levels = static_cast<int>(result.levels.size());
  levels.level_of.assign(m, -1);
  for (int d = 0; d < m; ++d) {
    const auto it = std::find(result.levels.begin(), result.levels.end(), result.demonstrators[d].label);
    if (it != result.levels.end()) levels.level_of[d] = static_cast<int>(it - result.levels.begin());
  }
  levels.level_value.assign(m, kNaN);
  levels.rating.assign(m, kNaN);
  levels.extreme.assign(m, false);
  levels.highest.assign(m, false);
  const int k = levels.k_levels;
  for (int d = 0; d < m; ++d) {
    const int level = levels.level_of[d];
    if (level >= 0) levels.level_value[d] = level;
    levels.extreme[d] = level == 0 || (k > 0 && level == k - 1);
    levels.highest[d] = k > 0 && level == k - 1;
    levels.rating[d] = result.demonstrators[d].rating;
  }
  return levels;
}

// Baselines: every feature alone, its sign fixed by its meaning; then the
// combined score, by demonstrator and by session.
void MeasureAgreement(const FeatureMatrix& fm, const SkillModel& model, const std::vector<bool>& in_score,
                      const LevelAgreement& levels, Assessment* result) {
  const int m = static_cast<int>(result->demonstrators.size());
  for (int j = 0; j < static_cast<int>(result->feature_names.size()); ++j) {
    FeatureAgreement a;
    a.name = result->feature_names[j];
    a.in_score = in_score[j];
    a.reliability = model.reliability[j];
    a.weight = model.weight[j];
    a.supervised_weight = kNaN;
    std::vector<double> signed_values(m);
    for (int d = 0; d < m; ++d) signed_values[d] = model.features[j].better * fm.demonstrator(d, j);
    a.auc = levels.Auc(signed_values);
    a.spearman_level = levels.LevelRho(signed_values);
    a.spearman_rating = Spearman(signed_values, levels.rating);
    result->agreement.push_back(a);
  }
  std::vector<double> scores(m);
  for (int d = 0; d < m; ++d) scores[d] = result->demonstrators[d].score;
  result->auc = levels.Auc(scores);
  result->spearman_level = levels.LevelRho(scores);
  result->spearman_rating = Spearman(scores, levels.rating);
  std::vector<double> session_scores, session_ratings;
  for (const auto& s : result->sessions) {
    session_scores.push_back(s.score);
    session_ratings.push_back(s.rating);
  }
  const double rho = Spearman(session_scores, session_ratings);
  if (std::isfinite(rho)) result->info["session_spearman_rating"] = rho;
}

// The supervised model on the score features, evaluated leave one
// demonstrator out; the unlabelled demonstrators get the model fitted on
// every labelled one.
void FitSupervisedModel(const FeatureMatrix& fm, const std::vector<bool>& in_score, const LevelAgreement& levels,
                        const AssessOptions& options, Reporter& reporter, SkillModel* model, Assessment* result) {
  reporter.Progress(0.96, "supervised model, leave one demonstrator out");
  for (int j = 0; j < static_cast<int>(in_score.size()); ++j) {
    if (in_score[j]) model->supervised_columns.push_back(j);
  }
  const SupervisedResult sup = EvaluateSupervised(*model, fm.demonstrator, levels.level_of, options.signed_weights);
  model->supervised = true;
  model->ordinal = sup.final_model;
  model->supervised_scale = sup.final_scale;
  const int m = static_cast<int>(result->demonstrators.size());
  int correct = 0;
  std::vector<double> held(m, kNaN);
  for (int d = 0; d < m; ++d) {
    DemonstratorSkill& skill = result->demonstrators[d];
    if (levels.level_of[d] >= 0) {
      held[d] = sup.held_out_score[d];
      skill.supervised_score = held[d];
      if (sup.held_out_level[d] >= 0) {
        skill.level = result->levels[sup.held_out_level[d]];
        correct += sup.held_out_level[d] == levels.level_of[d] ? 1 : 0;
      } else {
        skill.level = "not assessed (the others carry one level only)";
      }
    } else {
      skill.supervised_score = model->SupervisedScore(skill.features);
      skill.level = result->levels[model->ordinal.Predict(skill.supervised_score)];
    }
  }
  result->folds = sup.folds;
  if (sup.folds > 0) result->accuracy = static_cast<double>(correct) / sup.folds;
  result->supervised_auc = levels.Auc(held);
  result->supervised_spearman_level = levels.LevelRho(held);
  result->supervised_spearman_rating = Spearman(held, levels.rating);
  for (std::size_t k = 0; k < model->supervised_columns.size(); ++k) {
    result->agreement[model->supervised_columns[k]].supervised_weight = model->ordinal.weights[k];
  }
  std::map<double, int> chosen;
  for (double l : sup.lambdas) ++chosen[l];
  nlohmann::json lambdas = nlohmann::json::object();
  for (const auto& [l, count] : chosen) lambdas[FixedOrDash(l, 2)] = count;
  result->info["supervised_lambdas"] = lambdas;
  result->info["supervised_final_lambda"] = model->ordinal.lambda;
}

// The verdict: the combined scores against the best single feature.
std::string Verdict(const Assessment& result) {
  const int k_levels = static_cast<int>(result.levels.size());
  std::vector<std::string> lines;
  for (const auto& line :
       {CompareWithBest("AUC (highest level against lowest)", result.auc, result.supervised_auc, result.agreement,
                        &FeatureAgreement::auc),
        // With two levels Spearman's rho against them is the AUC rescaled
        // (up to ties among the scores): only AUC is judged.
        k_levels > 2 ? CompareWithBest("Spearman against the level order", result.spearman_level,
                                       result.supervised_spearman_level, result.agreement,
                                       &FeatureAgreement::spearman_level)
                     : std::string(),
        CompareWithBest("Spearman against the ratings", result.spearman_rating, result.supervised_spearman_rating,
                        result.agreement, &FeatureAgreement::spearman_rating)}) {
    if (!line.empty()) lines.push_back(line);
  }
  std::string verdict;
  for (std::size_t i = 0; i < lines.size(); ++i) verdict += (i ? ". " : "") + lines[i];
  if (!verdict.empty()) verdict += ".";
  return verdict;
}

// Most skilled first (no score last), ties by name; the rank stands in
// for a level where none was assessed.
void RankDemonstrators(std::vector<DemonstratorSkill>* demonstrators) {
  auto& ds = *demonstrators;
  std::sort(ds.begin(), ds.end(), [](const DemonstratorSkill& a, const DemonstratorSkill& b) {
    const double sa = std::isfinite(a.score) ? a.score : -1e300, sb = std::isfinite(b.score) ? b.score : -1e300;
    return sa != sb ? sa > sb : a.demonstrator < b.demonstrator;
  });
  const int m = static_cast<int>(ds.size());
  for (int i = 0; i < m; ++i) {
    ds[i].rank = i + 1;
    if (ds[i].level.empty()) ds[i].level = "rank " + std::to_string(i + 1) + " of " + std::to_string(m);
  }
}

std::string ScoreRule(const SkillModel& model, const std::vector<bool>& in_score, const AssessOptions& options) {
  std::string weights;
  for (std::size_t j = 0; j < model.features.size(); ++j) {
    if (in_score[j]) {
      weights += (weights.empty() ? "" : ", ") + model.features[j].name + " " + FixedOrDash(model.weight[j], 2);
    }
  }
  return "score = sum_j w_j s_j z_j / sum_j w_j over the features measured: z_j the feature standardised "
         "across the demonstrators (median, 1.4826 MAD; log scale for ratio scales; clipped to +-" +
         FixedOrDash(options.clip, 1) + "), s_j its sign by meaning, w_j = sqrt(r_j) / (1 - r_j) from its "
         "reliability r_j across each demonstrator's sessions; weights: " + weights +
         "; higher = more skilled";
}

// The parameters used, the feature formulas and the notes.
void DescribeRun(const SkillModel& model, const ReusedOptions& reused, const RunNotes& notes, Assessment* result) {
  nlohmann::json feature_docs = nlohmann::json::object();
  for (const auto& def : model.features) feature_docs[def.name] = def.formula;
  result->info["neighbours"] = NeighboursParams().ToJson(reused.neighbours);
  result->info["embed"] = EmbedParams().ToJson(reused.embed);
  result->info["residual"] = ResidualParams().ToJson(reused.residual);
  result->info["features"] = feature_docs;
  result->info["notes"] = notes.json();
}

// One line: who was assessed on what, how well the scores agree with the
// labels, and who is most skilled.
std::string Summary(const Assessment& result, long long sessions, const AssessOptions& options) {
  const auto& ds = result.demonstrators;
  const int m = static_cast<int>(ds.size());
  std::string best_name;
  double best_auc = -1;
  for (const auto& a : result.agreement) {
    if (std::isfinite(a.auc) && a.auc > best_auc) best_auc = a.auc, best_name = a.name;
  }
  const std::string who = Counted(m, "demonstrator", "demonstrators") + " (" +
                          Counted(sessions, "session", "sessions") + ") on " +
                          Counted(static_cast<long long>(options.ScoreFeatures().size()), "feature", "features");
  if (!result.labelled()) {
    bool any_label = false;
    for (const auto& d : ds) any_label = any_label || !d.label.empty();
    return "ranked " + who + (any_label ? "" : " (no skill labels)") + "; most skilled: " + ds.front().demonstrator;
  }
  std::string summary = "assessed " + who + " against " + std::to_string(result.levels.size()) + " levels: AUC " +
                        FixedOrDash(result.auc, 2) + ", Spearman " + FixedOrDash(result.spearman_level, 2);
  if (result.folds > 0) {
    const int correct = static_cast<int>(std::lround(result.accuracy * result.folds));
    summary += "; supervised (leave-one-demonstrator-out) AUC " + FixedOrDash(result.supervised_auc, 2) +
               ", accuracy " + std::to_string(correct) + "/" + std::to_string(result.folds);
  }
  if (!best_name.empty()) summary += "; best single feature " + best_name + " (AUC " + FixedOrDash(best_auc, 2) + ")";
  return summary + "; most skilled: " + ds.front().demonstrator;
}

}  // namespace

Assessment RunAssess(const Trajectories& trajectories, const Embeddings& embeddings,
                     const ReusedOptions& reused, const AssessOptions& options, Reporter& reporter,
                     const Trajectories* raw) {
  if (trajectories.sessions.empty()) throw InputError("trajectories", "has no sessions to assess");
  std::string check;
  if (!options.Check(&check)) throw InputError("assess parameters", check);
  Assessment result;
  result.dmax = reused.embed.dims;
  result.embedding = options.embedding;
  RunNotes notes;
  const Cohort cohort = GroupByDemonstrator(trajectories);

  // The model's references and every feature.
  const std::vector<EmbeddedPath> paths =
      EmbeddedPaths(trajectories, embeddings.Method(options.embedding), options.dims);
  SkillModel model = MakeSkillModel(trajectories, raw, paths, cohort, options);
  const FeatureMatrix fm = MeasureFeatures(model, trajectories, raw, paths, cohort.members, reused, reporter);
  if (raw == nullptr) notes.Add("no logged sessions given: tremor not measured");
  for (const auto& n : fm.notes) notes.Add(n);
  result.feature_names = FeatureNames(model);

  // The score: standardised, signed, weighted by reliability.
  const std::vector<bool> in_score = ScoreColumns(model, result.feature_names, options);
  WeighFeatures(fm, cohort, in_score, options, &model, &notes);
  for (int d = 0; d < cohort.size(); ++d) {
    result.demonstrators.push_back(ScoreDemonstrator(d, trajectories, cohort, fm, model, result.dmax, &notes));
  }
  result.sessions = ScoreSessions(trajectories, cohort, fm, model);

  // The level order, and every feature and score against it.
  std::vector<std::string> labels;
  for (const auto& d : result.demonstrators) labels.push_back(d.label);
  std::string order_note;
  result.levels = OrderLevels(labels, trajectories.skill_levels, options.skilled_label, &order_note);
  notes.Add(order_note);
  model.levels = result.levels;
  const LevelAgreement levels = MatchLevels(result);
  MeasureAgreement(fm, model, in_score, levels, &result);

  result.accuracy = result.supervised_auc = result.supervised_spearman_level =
      result.supervised_spearman_rating = kNaN;
  if (options.supervised && levels.k_levels >= 2 && levels.labelled() >= 3) {
    FitSupervisedModel(fm, in_score, levels, options, reporter, &model, &result);
  } else if (options.supervised && levels.k_levels >= 2) {
    notes.Add("fewer than three labelled demonstrators: no supervised model");
  }
  result.verdict = Verdict(result);
  RankDemonstrators(&result.demonstrators);
  result.positive_label = levels.k_levels >= 2 ? result.levels.back() : "";

  result.score_rule = ScoreRule(model, in_score, options);
  DescribeRun(model, reused, notes, &result);
  result.model = model.ToJson();
  result.summary = Summary(result, static_cast<long long>(trajectories.sessions.size()), options);
  reporter.Progress(1.0, "scored");
  return result;
}

}  // namespace demoplan
