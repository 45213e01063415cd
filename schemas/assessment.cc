#include "schemas/assessment.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "schemas/error.h"
#include "schemas/schema.h"

namespace demoplan {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// JSON has no NaN: a missing number is null.
nlohmann::json NumberOrNull(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }
double NumberFrom(const nlohmann::json& j) { return j.is_number() ? j.get<double>() : kNaN; }
double MetaNumber(const nlohmann::json& meta, const char* key) {
  return NumberFrom(meta.value(key, nlohmann::json()));
}

nlohmann::json ByName(const std::vector<std::string>& names, const std::vector<double>& values) {
  nlohmann::json out = nlohmann::json::object();
  for (std::size_t f = 0; f < names.size() && f < values.size(); ++f) out[names[f]] = NumberOrNull(values[f]);
  return out;
}

Array Matrix(std::int64_t rows, std::int64_t cols, std::vector<double> data) {
  Array a;
  a.shape = {rows, cols};
  a.data = std::move(data);
  return a;
}

}  // namespace

int Assessment::FeatureIndex(const std::string& name) const {
  const auto it = std::find(feature_names.begin(), feature_names.end(), name);
  return it == feature_names.end() ? -1 : static_cast<int>(it - feature_names.begin());
}

nlohmann::json Assessment::Table() const {
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& d : demonstrators) {
    rows.push_back({{"demonstrator", d.demonstrator},
                    {"sessions", static_cast<int>(d.sessions.size())},
                    {"session_ids", d.sessions},
                    {"label", d.label},
                    {"residual_2d", NumberOrNull(d.residual_2d)},
                    {"retained", NumberOrNull(d.retained)},
                    {"spread", NumberOrNull(d.spread)},
                    {"rating", NumberOrNull(d.rating)},
                    {"score", NumberOrNull(d.score)},
                    {"supervised_score", NumberOrNull(d.supervised_score)},
                    {"rank", d.rank},
                    {"level", d.level},
                    {"features", ByName(feature_names, d.features)},
                    {"contributions", ByName(feature_names, d.contributions)}});
  }
  return rows;
}

nlohmann::json Assessment::SessionTable() const {
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& s : sessions) {
    rows.push_back({{"session", s.id},
                    {"demonstrator", s.demonstrator},
                    {"score", NumberOrNull(s.score)},
                    {"rating", NumberOrNull(s.rating)},
                    {"features", ByName(feature_names, s.features)}});
  }
  return rows;
}

nlohmann::json Assessment::AgreementTable() const {
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& a : agreement) {
    rows.push_back({{"feature", a.name},
                    {"in_score", a.in_score},
                    {"reliability", NumberOrNull(a.reliability)},
                    {"weight", NumberOrNull(a.weight)},
                    {"supervised_weight", NumberOrNull(a.supervised_weight)},
                    {"auc", NumberOrNull(a.auc)},
                    {"spearman_level", NumberOrNull(a.spearman_level)},
                    {"spearman_rating", NumberOrNull(a.spearman_rating)}});
  }
  return rows;
}

nlohmann::json Assessment::Metrics() const {
  return {{"levels", levels},
          {"positive_label", positive_label},
          {"auc", NumberOrNull(auc)},
          {"spearman_level", NumberOrNull(spearman_level)},
          {"spearman_rating", NumberOrNull(spearman_rating)},
          {"supervised",
           {{"auc", NumberOrNull(supervised_auc)},
            {"spearman_level", NumberOrNull(supervised_spearman_level)},
            {"spearman_rating", NumberOrNull(supervised_spearman_rating)},
            {"accuracy", NumberOrNull(accuracy)},
            {"folds", folds}}},
          // The pre-existing names, kept for scripts that read them.
          {"accuracy", NumberOrNull(accuracy)},
          {"folds", folds},
          {"verdict", verdict},
          {"score_rule", score_rule}};
}

Artifact Assessment::ToArtifact() const {
  Artifact a(kType, CurrentSchemaVersion(kType));
  const auto m = static_cast<std::int64_t>(demonstrators.size());
  const auto f = static_cast<std::int64_t>(feature_names.size());
  std::vector<std::string> names, labels, level_names;
  std::vector<std::int64_t> points, elbows, ranks;
  std::vector<double> residual, residual_2d, retained, spread, rating, score, supervised, features,
      contributions;
  nlohmann::json session_ids = nlohmann::json::object();
  for (const auto& d : demonstrators) {
    if (static_cast<int>(d.residual.size()) != dmax) {
      throw std::logic_error("assessment: residual curve of " + d.demonstrator + " has " +
                             std::to_string(d.residual.size()) + " values, dmax is " +
                             std::to_string(dmax));
    }
    if (static_cast<std::int64_t>(d.features.size()) != f ||
        static_cast<std::int64_t>(d.contributions.size()) != f) {
      throw std::logic_error("assessment: " + d.demonstrator + " lacks features");
    }
    names.push_back(d.demonstrator);
    labels.push_back(d.label);
    level_names.push_back(d.level);
    points.push_back(d.points);
    elbows.push_back(d.elbow);
    ranks.push_back(d.rank);
    residual.insert(residual.end(), d.residual.begin(), d.residual.end());
    residual_2d.push_back(d.residual_2d);
    retained.push_back(d.retained);
    spread.push_back(d.spread);
    rating.push_back(d.rating);
    score.push_back(d.score);
    supervised.push_back(d.supervised_score);
    features.insert(features.end(), d.features.begin(), d.features.end());
    contributions.insert(contributions.end(), d.contributions.begin(), d.contributions.end());
    session_ids[d.demonstrator] = d.sessions;
  }
  a.PutStrings("demonstrator", names);
  a.PutStrings("label", labels);
  a.PutStrings("level", level_names);
  a.PutInts("points", points);
  a.Set("residual", Matrix(m, dmax, residual));
  a.PutInts("elbow", elbows);
  a.PutDoubles("residual_2d", residual_2d);
  a.PutDoubles("retained", retained);
  a.PutDoubles("spread", spread);
  a.PutDoubles("rating", rating);
  a.PutDoubles("score", score);
  a.PutDoubles("supervised_score", supervised);
  a.PutInts("rank", ranks);
  a.PutStrings("feature_names", feature_names);
  a.Set("features", Matrix(m, f, features));
  a.Set("contributions", Matrix(m, f, contributions));
  std::vector<std::string> sid, sdem;
  std::vector<double> sfeatures, sscore, srating;
  for (const auto& s : sessions) {
    if (static_cast<std::int64_t>(s.features.size()) != f) {
      throw std::logic_error("assessment: session " + s.id + " lacks features");
    }
    sid.push_back(s.id);
    sdem.push_back(s.demonstrator);
    sfeatures.insert(sfeatures.end(), s.features.begin(), s.features.end());
    sscore.push_back(s.score);
    srating.push_back(s.rating);
  }
  a.PutStrings("session_id", sid);
  a.PutStrings("session_demonstrator", sdem);
  a.Set("session_features", Matrix(static_cast<std::int64_t>(sessions.size()), f, sfeatures));
  a.PutDoubles("session_score", sscore);
  a.PutDoubles("session_rating", srating);
  nlohmann::json& meta = a.meta();
  meta["dmax"] = dmax;
  meta["embedding"] = embedding;
  meta["score_rule"] = score_rule;
  meta["levels"] = levels;
  meta["positive_label"] = positive_label;
  meta["auc"] = NumberOrNull(auc);
  meta["spearman_level"] = NumberOrNull(spearman_level);
  meta["spearman_rating"] = NumberOrNull(spearman_rating);
  meta["accuracy"] = NumberOrNull(accuracy);
  meta["supervised_auc"] = NumberOrNull(supervised_auc);
  meta["supervised_spearman_level"] = NumberOrNull(supervised_spearman_level);
  meta["supervised_spearman_rating"] = NumberOrNull(supervised_spearman_rating);
  meta["folds"] = folds;
  meta["agreement"] = AgreementTable();
  meta["verdict"] = verdict;
  meta["model"] = model;
  meta["sessions"] = session_ids;
  meta["info"] = info;
  meta["summary"] = summary;
  return a;
}

Assessment Assessment::FromArtifact(const Artifact& a) {
  if (a.type() != kType) {
    throw InputError(a.source(), "is a '" + a.type() + "' artifact, expected 'assessment'");
  }
  Assessment result;
  const nlohmann::json& meta = a.meta();
  result.dmax = meta.at("dmax").get<int>();
  result.embedding = meta.value("embedding", "");
  result.score_rule = meta.value("score_rule", "");
  result.levels = meta.value("levels", std::vector<std::string>{});
  result.positive_label = meta.value("positive_label", "");
  result.auc = MetaNumber(meta, "auc");
  result.spearman_level = MetaNumber(meta, "spearman_level");
  result.spearman_rating = MetaNumber(meta, "spearman_rating");
  result.accuracy = MetaNumber(meta, "accuracy");
  result.supervised_auc = MetaNumber(meta, "supervised_auc");
  result.supervised_spearman_level = MetaNumber(meta, "supervised_spearman_level");
  result.supervised_spearman_rating = MetaNumber(meta, "supervised_spearman_rating");
  result.folds = meta.value("folds", 0);
  result.verdict = meta.value("verdict", "");
  result.model = meta.value("model", nlohmann::json::object());
  result.info = meta.value("info", nlohmann::json::object());
  result.summary = meta.value("summary", "");
  for (const auto& row : meta.value("agreement", nlohmann::json::array())) {
    FeatureAgreement g;
    g.name = row.value("feature", "");
    g.in_score = row.value("in_score", false);
    g.reliability = NumberFrom(row.value("reliability", nlohmann::json()));
    g.weight = NumberFrom(row.value("weight", nlohmann::json()));
    g.supervised_weight = NumberFrom(row.value("supervised_weight", nlohmann::json()));
    g.auc = NumberFrom(row.value("auc", nlohmann::json()));
    g.spearman_level = NumberFrom(row.value("spearman_level", nlohmann::json()));
    g.spearman_rating = NumberFrom(row.value("spearman_rating", nlohmann::json()));
    result.agreement.push_back(g);
  }
  result.feature_names = a.GetStrings("feature_names");
  const std::size_t f = result.feature_names.size();
  const auto names = a.GetStrings("demonstrator");
  const auto labels = a.GetStrings("label");
  const auto level_names = a.GetStrings("level");
  const auto points = a.GetInts("points");
  const auto elbows = a.GetInts("elbow");
  const auto ranks = a.GetInts("rank");
  const auto residual = a.GetDoubles("residual");
  const auto residual_2d = a.GetDoubles("residual_2d");
  const auto retained = a.GetDoubles("retained");
  const auto spread = a.GetDoubles("spread");
  const auto rating = a.GetDoubles("rating");
  const auto score = a.GetDoubles("score");
  const auto supervised = a.GetDoubles("supervised_score");
  const auto features = a.GetDoubles("features");
  const auto contributions = a.GetDoubles("contributions");
  const std::size_t m = names.size();
  if (residual.size() != m * static_cast<std::size_t>(result.dmax)) {
    throw InputError(a.source(), "assessment: residual is not demonstrators x dmax");
  }
  const nlohmann::json session_ids = meta.value("sessions", nlohmann::json::object());
  for (std::size_t i = 0; i < m; ++i) {
    DemonstratorSkill d;
    d.demonstrator = names[i];
    d.label = labels[i];
    d.level = level_names[i];
    d.points = points[i];
    d.elbow = static_cast<int>(elbows[i]);
    d.rank = static_cast<int>(ranks[i]);
    d.residual.assign(residual.begin() + i * result.dmax, residual.begin() + (i + 1) * result.dmax);
    d.residual_2d = residual_2d[i];
    d.retained = retained[i];
    d.spread = spread[i];
    d.rating = rating[i];
    d.score = score[i];
    d.supervised_score = supervised[i];
    d.features.assign(features.begin() + i * f, features.begin() + (i + 1) * f);
    d.contributions.assign(contributions.begin() + i * f, contributions.begin() + (i + 1) * f);
    if (session_ids.contains(d.demonstrator)) {
      d.sessions = session_ids[d.demonstrator].get<std::vector<std::string>>();
    }
    result.demonstrators.push_back(std::move(d));
  }
  const auto sid = a.GetStrings("session_id");
  const auto sdem = a.GetStrings("session_demonstrator");
  const auto sfeatures = a.GetDoubles("session_features");
  const auto sscore = a.GetDoubles("session_score");
  const auto srating = a.GetDoubles("session_rating");
  for (std::size_t s = 0; s < sid.size(); ++s) {
    SessionSkill k;
    k.id = sid[s];
    k.demonstrator = sdem[s];
    k.features.assign(sfeatures.begin() + s * f, sfeatures.begin() + (s + 1) * f);
    k.score = sscore[s];
    k.rating = srating[s];
    result.sessions.push_back(std::move(k));
  }
  return result;
}

}  // namespace demoplan
