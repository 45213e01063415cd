#include "schemas/assessment.h"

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

}  // namespace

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
                    {"score", NumberOrNull(d.score)},
                    {"rank", d.rank},
                    {"level", d.level}});
  }
  return rows;
}

Artifact Assessment::ToArtifact() const {
  Artifact a(kType, CurrentSchemaVersion(kType));
  const auto m = static_cast<std::int64_t>(demonstrators.size());
  std::vector<std::string> names, labels, levels;
  std::vector<std::int64_t> points, elbows, ranks;
  std::vector<double> residual, residual_2d, retained, spread, score, threshold;
  nlohmann::json sessions = nlohmann::json::object();
  for (const auto& d : demonstrators) {
    if (static_cast<int>(d.residual.size()) != dmax) {
      throw std::logic_error("assessment: residual curve of " + d.demonstrator + " has " +
                             std::to_string(d.residual.size()) + " values, dmax is " +
                             std::to_string(dmax));
    }
    names.push_back(d.demonstrator);
    labels.push_back(d.label);
    levels.push_back(d.level);
    points.push_back(d.points);
    elbows.push_back(d.elbow);
    ranks.push_back(d.rank);
    residual.insert(residual.end(), d.residual.begin(), d.residual.end());
    residual_2d.push_back(d.residual_2d);
    retained.push_back(d.retained);
    spread.push_back(d.spread);
    score.push_back(d.score);
    threshold.push_back(d.threshold);
    sessions[d.demonstrator] = d.sessions;
  }
  a.PutStrings("demonstrator", names);
  a.PutStrings("label", labels);
  a.PutStrings("level", levels);
  a.PutInts("points", points);
  Array r;
  r.shape = {m, dmax};
  r.data = residual;
  a.Set("residual", std::move(r));
  a.PutInts("elbow", elbows);
  a.PutDoubles("residual_2d", residual_2d);
  a.PutDoubles("retained", retained);
  a.PutDoubles("spread", spread);
  a.PutDoubles("score", score);
  a.PutInts("rank", ranks);
  a.PutDoubles("threshold", threshold);
  a.meta()["dmax"] = dmax;
  a.meta()["embedding"] = embedding;
  a.meta()["score_rule"] = score_rule;
  a.meta()["positive_label"] = positive_label;
  a.meta()["auc"] = NumberOrNull(auc);
  a.meta()["accuracy"] = NumberOrNull(accuracy);
  a.meta()["folds"] = folds;
  a.meta()["sessions"] = sessions;
  a.meta()["info"] = info;
  a.meta()["summary"] = summary;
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
  result.positive_label = meta.value("positive_label", "");
  result.auc = NumberFrom(meta.value("auc", nlohmann::json()));
  result.accuracy = NumberFrom(meta.value("accuracy", nlohmann::json()));
  result.folds = meta.value("folds", 0);
  result.info = meta.value("info", nlohmann::json::object());
  result.summary = meta.value("summary", "");
  const auto names = a.GetStrings("demonstrator");
  const auto labels = a.GetStrings("label");
  const auto levels = a.GetStrings("level");
  const auto points = a.GetInts("points");
  const auto elbows = a.GetInts("elbow");
  const auto ranks = a.GetInts("rank");
  const auto residual = a.GetDoubles("residual");
  const auto residual_2d = a.GetDoubles("residual_2d");
  const auto retained = a.GetDoubles("retained");
  const auto spread = a.GetDoubles("spread");
  const auto score = a.GetDoubles("score");
  const auto threshold = a.GetDoubles("threshold");
  const std::size_t m = names.size();
  if (residual.size() != m * static_cast<std::size_t>(result.dmax)) {
    throw InputError(a.source(), "assessment: residual is not demonstrators x dmax");
  }
  const nlohmann::json sessions = meta.value("sessions", nlohmann::json::object());
  for (std::size_t i = 0; i < m; ++i) {
    DemonstratorSkill d;
    d.demonstrator = names[i];
    d.label = labels[i];
    d.level = levels[i];
    d.points = points[i];
    d.elbow = static_cast<int>(elbows[i]);
    d.rank = static_cast<int>(ranks[i]);
    d.residual.assign(residual.begin() + i * result.dmax, residual.begin() + (i + 1) * result.dmax);
    d.residual_2d = residual_2d[i];
    d.retained = retained[i];
    d.spread = spread[i];
    d.score = score[i];
    d.threshold = threshold[i];
    if (sessions.contains(d.demonstrator)) d.sessions = sessions[d.demonstrator].get<std::vector<std::string>>();
    result.demonstrators.push_back(std::move(d));
  }
  return result;
}

}  // namespace demoplan
