#include "stages/assess/model.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <map>
#include <mutex>

#include <tbb/parallel_for.h>

#include "common/error.h"

namespace demoplan {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

nlohmann::json Num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }
double FromNum(const nlohmann::json& j) { return j.is_number() ? j.get<double>() : kNaN; }

std::vector<double> Doubles(const nlohmann::json& j) {
  std::vector<double> out;
  for (const auto& v : j) out.push_back(FromNum(v));
  return out;
}
nlohmann::json JsonArray(const std::vector<double>& v) {
  nlohmann::json out = nlohmann::json::array();
  for (double x : v) out.push_back(Num(x));
  return out;
}

// Forwards cancellation only: the work inside a parallel loop reports
// through the loop's own progress.
class QuietReporter : public Reporter {
 public:
  explicit QuietReporter(Reporter& parent) : parent_(parent) {}
  bool Cancelled() const override { return parent_.Cancelled(); }

 private:
  Reporter& parent_;
};

// Progress of a parallel loop over `total` items.
class LoopProgress {
 public:
  LoopProgress(Reporter& reporter, int total, double from, double to, std::string what)
      : reporter_(reporter), total_(std::max(1, total)), from_(from), to_(to), what_(std::move(what)) {}
  void Done() {
    const int done = ++done_;
    std::lock_guard<std::mutex> lock(mutex_);
    reporter_.Progress(from_ + (to_ - from_) * done / total_,
                       what_ + " (" + std::to_string(done) + " of " + std::to_string(total_) + ")");
  }

 private:
  Reporter& reporter_;
  int total_;
  double from_, to_;
  std::string what_;
  std::atomic<int> done_{0};
  std::mutex mutex_;
};


double RootMeanSquare(const std::vector<double>& v) {
  double sum = 0;
  int count = 0;
  for (double x : v) {
    if (!std::isfinite(x)) continue;
    sum += x * x;
    ++count;
  }
  return count > 0 ? std::sqrt(sum / count) : kNaN;
}

double Mean(const std::vector<double>& v) {
  double sum = 0;
  int count = 0;
  for (double x : v) {
    if (!std::isfinite(x)) continue;
    sum += x;
    ++count;
  }
  return count > 0 ? sum / count : kNaN;
}

}  // namespace

double SkillModel::Transformed(int column, double value) const {
  if (!std::isfinite(value)) return kNaN;
  return features[column].log_scale ? std::log(std::max(value, 1e-12)) : value;
}

double SkillModel::Score(const std::vector<double>& row, std::vector<double>* contributions) const {
  const int f = static_cast<int>(features.size());
  std::vector<double> terms(f, 0.0);
  double total_weight = 0, sum = 0;
  for (int j = 0; j < f; ++j) {
    if (!(weight[j] > 0) || !std::isfinite(row[j])) continue;
    terms[j] = weight[j] * features[j].better * scale[j].Z(Transformed(j, row[j]), clip);
    sum += terms[j];
    total_weight += weight[j];
  }
  if (contributions != nullptr) contributions->assign(f, 0.0);
  if (!(total_weight > 0)) return kNaN;
  if (contributions != nullptr) {
    for (int j = 0; j < f; ++j) (*contributions)[j] = terms[j] / total_weight;
  }
  return sum / total_weight;
}

double SkillModel::SupervisedScore(const std::vector<double>& row) const {
  if (!supervised) return kNaN;
  double eta = 0;
  for (std::size_t k = 0; k < supervised_columns.size(); ++k) {
    const int j = supervised_columns[k];
    const double z = supervised_scale[k].Z(Transformed(j, row[j]), clip);
    if (std::isfinite(z)) eta += ordinal.weights[k] * features[j].better * z;
  }
  return eta;
}

nlohmann::json SkillModel::ToJson() const {
  nlohmann::json j;
  nlohmann::json g = nlohmann::json::array();
  for (std::size_t i = 0; i < groups.size(); ++i) {
    g.push_back({{"name", groups[i].name},
                 {"unit", groups[i].unit},
                 {"channels", groups[i].channels},
                 {"to_unit", groups[i].to_unit},
                 {"reference_speed", Num(reference_speed[i])},
                 {"scale", Num(group_scale[i])},
                 {"median_path_length", Num(median_path_length[i])},
                 {"median_tremor", Num(median_tremor[i])}});
  }
  j["groups"] = g;
  j["kinematics"] = {{"idle_fraction", kinematics.idle_fraction},
                     {"idle_min_s", kinematics.idle_min_s},
                     {"peak_prominence", kinematics.peak_prominence},
                     {"sparc_cutoff_hz", kinematics.sparc_cutoff_hz},
                     {"sparc_amplitude", kinematics.sparc_amplitude},
                     {"sparc_padding", kinematics.sparc_padding}};
  j["tremor_window_s"] = tremor_window_s;
  j["tremor_slow_fraction"] = tremor_slow_fraction;
  j["samples"] = samples;
  j["embedding"] = embedding;
  j["dims"] = dims;
  nlohmann::json consensus_rows = nlohmann::json::array();
  for (Eigen::Index r = 0; r < consensus.rows(); ++r) {
    std::vector<double> row(consensus.cols());
    for (Eigen::Index c = 0; c < consensus.cols(); ++c) row[c] = consensus(r, c);
    consensus_rows.push_back(JsonArray(row));
  }
  j["consensus"] = consensus_rows;
  j["embedding_radius"] = Num(embedding_radius);
  j["thin"] = thin;
  j["clip"] = clip;
  nlohmann::json f = nlohmann::json::array();
  for (std::size_t i = 0; i < features.size(); ++i) {
    f.push_back({{"name", features[i].name},
                 {"unit", features[i].unit},
                 {"better", features[i].better},
                 {"log_scale", features[i].log_scale},
                 {"per_session", features[i].per_session},
                 {"replicated", features[i].replicated},
                 {"centre", Num(scale[i].centre)},
                 {"scale", Num(scale[i].scale)},
                 {"reliability", Num(reliability[i])},
                 {"weight", Num(weight[i])}});
  }
  j["features"] = f;
  j["levels"] = levels;
  j["supervised"] = supervised;
  if (supervised) {
    nlohmann::json columns = nlohmann::json::array();
    for (std::size_t k = 0; k < supervised_columns.size(); ++k) {
      columns.push_back({{"feature", features[supervised_columns[k]].name},
                         {"centre", Num(supervised_scale[k].centre)},
                         {"scale", Num(supervised_scale[k].scale)},
                         {"weight", ordinal.weights[k]}});
    }
    j["supervised_model"] = {
        {"columns", columns},
        {"thresholds", std::vector<double>(ordinal.thresholds.data(),
                                           ordinal.thresholds.data() + ordinal.thresholds.size())},
        {"lambda", ordinal.lambda}};
  }
  return j;
}

SkillModel SkillModel::FromJson(const nlohmann::json& j) {
  SkillModel m;
  try {
    for (const auto& g : j.at("groups")) {
      ChannelGroup group;
      group.name = g.at("name").get<std::string>();
      group.unit = g.at("unit").get<std::string>();
      group.channels = g.at("channels").get<std::vector<int>>();
      group.to_unit = g.at("to_unit").get<double>();
      m.groups.push_back(group);
      m.reference_speed.push_back(FromNum(g.at("reference_speed")));
      m.group_scale.push_back(FromNum(g.at("scale")));
      m.median_path_length.push_back(FromNum(g.at("median_path_length")));
      m.median_tremor.push_back(FromNum(g.at("median_tremor")));
    }
    const auto& k = j.at("kinematics");
    m.kinematics.idle_fraction = k.at("idle_fraction").get<double>();
    m.kinematics.idle_min_s = k.at("idle_min_s").get<double>();
    m.kinematics.peak_prominence = k.at("peak_prominence").get<double>();
    m.kinematics.sparc_cutoff_hz = k.at("sparc_cutoff_hz").get<double>();
    m.kinematics.sparc_amplitude = k.at("sparc_amplitude").get<double>();
    m.kinematics.sparc_padding = k.at("sparc_padding").get<int>();
    m.tremor_window_s = j.at("tremor_window_s").get<double>();
    m.tremor_slow_fraction = j.at("tremor_slow_fraction").get<double>();
    m.samples = j.at("samples").get<int>();
    m.embedding = j.at("embedding").get<std::string>();
    m.dims = j.at("dims").get<int>();
    const auto& rows = j.at("consensus");
    m.consensus.resize(static_cast<Eigen::Index>(rows.size()), m.dims);
    for (std::size_t r = 0; r < rows.size(); ++r) {
      const auto row = Doubles(rows[r]);
      for (int c = 0; c < m.dims; ++c) m.consensus(static_cast<Eigen::Index>(r), c) = row.at(c);
    }
    m.embedding_radius = FromNum(j.at("embedding_radius"));
    m.thin = j.at("thin").get<int>();
    m.clip = j.at("clip").get<double>();
    for (const auto& f : j.at("features")) {
      FeatureDef def;
      def.name = f.at("name").get<std::string>();
      def.unit = f.at("unit").get<std::string>();
      def.better = f.at("better").get<int>();
      def.log_scale = f.at("log_scale").get<bool>();
      def.per_session = f.at("per_session").get<bool>();
      def.replicated = f.at("replicated").get<bool>();
      m.features.push_back(def);
      m.scale.push_back({FromNum(f.at("centre")), FromNum(f.at("scale"))});
      m.reliability.push_back(FromNum(f.at("reliability")));
      m.weight.push_back(FromNum(f.at("weight")));
    }
    m.levels = j.at("levels").get<std::vector<std::string>>();
    m.supervised = j.at("supervised").get<bool>();
    if (m.supervised) {
      const auto& s = j.at("supervised_model");
      std::vector<double> weights;
      for (const auto& c : s.at("columns")) {
        const std::string name = c.at("feature").get<std::string>();
        int column = -1;
        for (std::size_t i = 0; i < m.features.size(); ++i) {
          if (m.features[i].name == name) column = static_cast<int>(i);
        }
        if (column < 0) throw InputError("assessment model", "supervised feature " + name + " is not a feature");
        m.supervised_columns.push_back(column);
        m.supervised_scale.push_back({FromNum(c.at("centre")), FromNum(c.at("scale"))});
        weights.push_back(c.at("weight").get<double>());
      }
      const auto thresholds = s.at("thresholds").get<std::vector<double>>();
      m.ordinal.weights = Eigen::Map<const Eigen::VectorXd>(weights.data(), weights.size());
      m.ordinal.thresholds = Eigen::Map<const Eigen::VectorXd>(thresholds.data(), thresholds.size());
      m.ordinal.lambda = s.at("lambda").get<double>();
    }
  } catch (const nlohmann::json::exception& e) {
    throw InputError("assessment model", std::string("incomplete: ") + e.what() +
                                             " (re-run `demoplan assess` to rebuild it)");
  }
  return m;
}

std::vector<const Session*> MatchRawSessions(const Trajectories& trajectories, const Trajectories* raw) {
  std::vector<const Session*> matched(trajectories.sessions.size(), nullptr);
  if (raw == nullptr) return matched;
  std::map<std::string, const Session*> by_id;
  for (const auto& s : raw->sessions) by_id[s.id] = &s;
  for (std::size_t i = 0; i < matched.size(); ++i) {
    const auto it = by_id.find(trajectories.sessions[i].id);
    if (it != by_id.end()) matched[i] = it->second;
  }
  return matched;
}

void SetReferences(const Trajectories& t, const Trajectories* raw, const std::vector<EmbeddedPath>& paths,
                   SkillModel* model) {
  model->groups = ChannelGroups(t);
  const int g_count = static_cast<int>(model->groups.size());
  model->reference_speed.assign(g_count, 0.0);
  model->group_scale.assign(g_count, 0.0);
  model->median_path_length.assign(g_count, kNaN);
  for (int g = 0; g < g_count; ++g) {
    const ChannelGroup& group = model->groups[g];
    std::vector<double> scales;
    for (const auto& s : t.sessions) scales.push_back(SpeedScale(GroupSpeed(s.time_s, s.q, group)));
    model->reference_speed[g] = Median(scales);
    // RMS radius of the group's samples about their mean.
    Eigen::VectorXd mean = Eigen::VectorXd::Zero(group.channels.size());
    long n = 0;
    for (const auto& s : t.sessions) {
      for (std::size_t c = 0; c < group.channels.size(); ++c) mean[c] += s.q.col(group.channels[c]).sum();
      n += s.q.rows();
    }
    if (n == 0) continue;
    mean /= static_cast<double>(n);
    double ss = 0;
    for (const auto& s : t.sessions) {
      for (std::size_t c = 0; c < group.channels.size(); ++c) {
        ss += (s.q.col(group.channels[c]).array() - mean[c]).square().sum();
      }
    }
    model->group_scale[g] = group.to_unit * std::sqrt(ss / n);
  }
  const std::vector<const Session*> logged = MatchRawSessions(t, raw);
  std::vector<std::vector<double>> lengths(g_count), tremor(g_count);
  for (std::size_t i = 0; i < t.sessions.size(); ++i) {
    const Session& s = t.sessions[i];
    const SessionKinematics k = MeasureSession(s, model->groups, model->reference_speed, model->kinematics);
    for (int g = 0; g < g_count; ++g) {
      lengths[g].push_back(k.path_length[g]);
      if (logged[i] != nullptr) {
        tremor[g].push_back(TremorLevel(*logged[i], s, k.active_begin, k.active_end, model->groups[g],
                                        model->tremor_slow_fraction * model->reference_speed[g],
                                        model->tremor_window_s));
      }
    }
  }
  model->median_tremor.assign(g_count, kNaN);
  for (int g = 0; g < g_count; ++g) {
    model->median_path_length[g] = Median(lengths[g]);
    model->median_tremor[g] = Median(tremor[g]);
  }
  // The consensus path through the shared embedding, and its scale.
  std::vector<Eigen::MatrixXd> resampled;
  std::vector<const Eigen::MatrixXd*> usable;
  resampled.reserve(paths.size());
  Eigen::RowVectorXd sum = Eigen::RowVectorXd::Zero(model->dims);
  double count = 0;
  for (const auto& p : paths) {
    if (p.coords.rows() > 0) sum += p.coords.colwise().sum(), count += p.coords.rows();
  }
  double ss = 0;
  if (count > 0) {
    const Eigen::RowVectorXd centre = sum / count;
    for (const auto& p : paths) ss += (p.coords.rowwise() - centre).rowwise().squaredNorm().sum();
  }
  model->embedding_radius = count > 0 ? std::sqrt(ss / count) : 0.0;
  for (const auto& p : paths) {
    if (p.coords.rows() < 2) continue;
    resampled.push_back(ResampleByTime(p.time_s, p.coords, model->samples));
  }
  for (const auto& r : resampled) usable.push_back(&r);
  model->consensus = usable.empty() ? Eigen::MatrixXd::Constant(model->samples, model->dims, kNaN)
                                    : MedianPath(usable);
}

namespace {

// Economy of motion: the geometric mean over groups of the median path
// length over the session's.
double Economy(const SessionKinematics& k, const SkillModel& model) {
  double log_ratio = 0;
  int ratios = 0;
  for (std::size_t g = 0; g < model.groups.size(); ++g) {
    if (k.path_length[g] > 0 && model.median_path_length[g] > 0) {
      log_ratio += std::log(model.median_path_length[g] / k.path_length[g]);
      ++ratios;
    }
  }
  return ratios > 0 ? std::exp(log_ratio / ratios) : kNaN;
}

// Tremor: the geometric mean over groups of the logged session's tremor
// level over the median one.
double Tremor(const Session& logged, const Session& session, const SessionKinematics& k, const SkillModel& model) {
  double log_tremor = 0;
  int tremors = 0;
  for (std::size_t g = 0; g < model.groups.size(); ++g) {
    const double level = TremorLevel(logged, session, k.active_begin, k.active_end, model.groups[g],
                                     model.tremor_slow_fraction * model.reference_speed[g], model.tremor_window_s);
    if (level > 0 && model.median_tremor[g] > 0) {
      log_tremor += std::log(level / model.median_tremor[g]);
      ++tremors;
    }
  }
  return tremors > 0 ? std::exp(log_tremor / tremors) : kNaN;
}

// Session s's own features (row s of `features`): the kinematic measures,
// the tremor where it was logged, and the spread about the consensus.
// Returns its normalised path, for the variability.
Eigen::MatrixXd MeasureOneSession(const SkillModel& model, const Session& session, const Session* logged,
                                  const EmbeddedPath& path, int s, Eigen::MatrixXd* features) {
  const SessionKinematics k = MeasureSession(session, model.groups, model.reference_speed, model.kinematics);
  Eigen::MatrixXd& out = *features;
  out(s, kTaskTime) = k.task_time_s;
  out(s, kIdleTime) = k.idle_time_s;
  out(s, kSparc) = k.sparc;
  out(s, kLdlj) = k.ldlj;
  out(s, kSubmovements) = k.submovements;
  for (std::size_t g = 0; g < model.groups.size(); ++g) out(s, kPathLength + g) = k.path_length[g];
  out(s, kEconomy) = Economy(k, model);
  if (logged != nullptr) out(s, kTremor) = Tremor(*logged, session, k, model);
  if (path.coords.rows() >= 2 && model.embedding_radius > 0) {
    out(s, kSpread) =
        RmsDistance(ResampleByTime(path.time_s, path.coords, model.samples), model.consensus) / model.embedding_radius;
  }
  return NormalisedPath(session, k.active_begin, k.active_end, model.groups, model.group_scale, model.samples);
}

// Per demonstrator with two sessions or more: each session's variability
// about their own median path.
void MeasureVariability(const std::vector<std::vector<int>>& members, const std::vector<Eigen::MatrixXd>& normalised,
                        Eigen::MatrixXd* features) {
  for (const auto& own : members) {
    if (own.size() < 2) continue;
    std::vector<const Eigen::MatrixXd*> own_paths;
    for (int s : own) own_paths.push_back(&normalised[s]);
    const Eigen::MatrixXd median = MedianPath(own_paths);
    for (int s : own) (*features)(s, kVariability) = RmsDistance(normalised[s], median);
  }
}

// Each demonstrator's residual curve from their own embedding, the
// expensive part: in parallel, each small. Their notes once each.
void MeasureOwnEmbeddings(const SkillModel& model, const Trajectories& t, const std::vector<std::vector<int>>& members,
                          const ReusedOptions& reused, Reporter& reporter, FeatureMatrix* out) {
  const int demonstrators = static_cast<int>(members.size());
  LoopProgress progress(reporter, demonstrators, 0.2, 0.95, "embedded demonstrators alone");
  std::vector<std::string> notes(demonstrators);
  QuietReporter quiet(reporter);
  tbb::parallel_for(0, demonstrators, [&](int d) {
    if (reporter.Cancelled()) return;
    out->curves[d] = OwnResidualCurve(SessionSubset(t, members[d]), reused, model.thin, quiet, &notes[d]);
    progress.Done();
  });
  if (reporter.Cancelled()) throw Cancelled();
  for (const auto& n : notes) {
    if (!n.empty() && std::find(out->notes.begin(), out->notes.end(), n) == out->notes.end()) {
      out->notes.push_back(n);
    }
  }
}

// Demonstrator values: the residuals from their curve, means of session
// values, the spreads as root mean squares (a distance over all their
// sessions).
void DemonstratorValues(const SkillModel& model, const std::vector<std::vector<int>>& members, FeatureMatrix* out) {
  for (int d = 0; d < static_cast<int>(members.size()); ++d) {
    const ResidualCurve& curve = out->curves[d];
    if (!curve.r.empty()) {
      out->demonstrator(d, kResidual2d) = curve.r.size() >= 2 ? curve.r[1] : curve.r.front();
      double sum = 0;
      for (std::size_t i = 1; i < curve.r.size(); ++i) sum += curve.r[i];
      out->demonstrator(d, kResidual) =
          curve.r.size() >= 2 ? sum / static_cast<double>(curve.r.size() - 1) : curve.r.front();
    }
    for (int j = 0; j < static_cast<int>(model.features.size()); ++j) {
      if (!model.features[j].per_session) continue;
      std::vector<double> values;
      for (int s : members[d]) values.push_back(out->session(s, j));
      out->demonstrator(d, j) = (j == kSpread || j == kVariability) ? RootMeanSquare(values) : Mean(values);
    }
  }
}

}  // namespace

FeatureMatrix MeasureFeatures(const SkillModel& model, const Trajectories& t, const Trajectories* raw,
                              const std::vector<EmbeddedPath>& paths,
                              const std::vector<std::vector<int>>& members, const ReusedOptions& reused,
                              Reporter& reporter) {
  const int sessions = static_cast<int>(t.sessions.size());
  const int demonstrators = static_cast<int>(members.size());
  const int f = static_cast<int>(model.features.size());
  FeatureMatrix out;
  out.session = Eigen::MatrixXd::Constant(sessions, f, kNaN);
  out.demonstrator = Eigen::MatrixXd::Constant(demonstrators, f, kNaN);
  out.curves.resize(demonstrators);

  const std::vector<const Session*> logged = MatchRawSessions(t, raw);
  std::vector<Eigen::MatrixXd> normalised(sessions);
  {
    LoopProgress progress(reporter, sessions, 0.0, 0.2, "measured sessions");
    tbb::parallel_for(0, sessions, [&](int s) {
      if (reporter.Cancelled()) return;
      normalised[s] = MeasureOneSession(model, t.sessions[s], logged[s], paths[s], s, &out.session);
      progress.Done();
    });
    if (reporter.Cancelled()) throw Cancelled();
  }
  MeasureVariability(members, normalised, &out.session);
  MeasureOwnEmbeddings(model, t, members, reused, reporter, &out);
  DemonstratorValues(model, members, &out);
  return out;
}

Trajectories SessionSubset(const Trajectories& all, const std::vector<int>& sessions) {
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

}  // namespace demoplan
