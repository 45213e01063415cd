#include "schemas/assessment.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "schemas/archive.h"

namespace demoplan {
namespace {

double MetaNumber(const nlohmann::json& meta, const char* key) {
  return NumberFrom(meta.value(key, nlohmann::json()));
}

nlohmann::json ByName(const std::vector<std::string>& names, const std::vector<double>& values) {
  nlohmann::json out = nlohmann::json::object();
  for (std::size_t f = 0; f < names.size() && f < values.size(); ++f) out[names[f]] = NumberOrNull(values[f]);
  return out;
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

const char* const Assessment::kDescription =
    "Skill assessment of each of M demonstrators (most skilled first) and each of S sessions: F "
    "skill features (feature_names; their formulas in meta info.features), the unsupervised "
    "combined score with each feature's contribution, the leave-one-demonstrator-out supervised "
    "model where labels are ordered, and each feature's own agreement with the labels (meta "
    "agreement).";

template <class Archive>
void Assessment::Serialize(Archive& ar) {
  using D = DemonstratorSkill;
  using S = SessionSkill;
  const auto f = static_cast<std::int64_t>(feature_names.size());
  const auto& m = demonstrators;
  ar.Data("demonstrator", ColumnOf(m, &D::demonstrator), {"M"}, "demonstrator id");
  ar.Data("label", ColumnOf(m, &D::label), {"M"}, "skill label from the manifest, empty when none");
  ar.Data("level", ColumnOf(m, &D::level), {"M"},
          "assessed level: predicted leave-one-demonstrator-out, or 'rank k of n'");
  ar.Data("points", ColumnOf(m, &D::points), {"M"}, "samples of the demonstrator's sessions");
  ar.Data("residual", RowsOf(m, &D::residual, dmax), {"M", "D"},
          "R(d) of the demonstrator's sessions embedded alone (ST-Isomap)");
  ar.Data("elbow", ColumnOf(m, &D::elbow), {"M"}, "intrinsic dimension at the elbow of that curve");
  ar.Data("residual_2d", ColumnOf(m, &D::residual_2d), {"M"}, "R(2) of that curve");
  ar.Data("retained", ColumnOf(m, &D::retained), {"M"}, "mean of R(d) over d = 2..D");
  ar.Data("spread", ColumnOf(m, &D::spread), {"M"},
          "RMS distance of the sessions from the consensus path in the shared embedding, relative "
          "to the embedding's RMS radius");
  ar.Data("rating", ColumnOf(m, &D::rating), {"M"},
          "mean manifest rating of the demonstrator's sessions (NaN: unrated)");
  ar.Data("score", ColumnOf(m, &D::score), {"M"},
          "unsupervised combined skill score, higher = more skilled (meta score_rule)");
  ar.Data("supervised_score", ColumnOf(m, &D::supervised_score), {"M"},
          "supervised model's latent score, fitted without the demonstrator (NaN: no supervised "
          "model)");
  ar.Data("rank", ColumnOf(m, &D::rank), {"M"}, "1 = most skilled by score");
  ar.Data("feature_names", feature_names, {"F"}, "the skill features");
  ar.Data("features", RowsOf(m, &D::features, f), {"M", "F"},
          "each demonstrator's features (NaN: not measured)");
  ar.Data("contributions", RowsOf(m, &D::contributions, f), {"M", "F"},
          "each feature's share of the demonstrator's score (they add up to the score)");
  ar.Data("session_id", ColumnOf(sessions, &S::id), {"S"}, "session id");
  ar.Data("session_demonstrator", ColumnOf(sessions, &S::demonstrator), {"S"},
          "the session's demonstrator");
  ar.Data("session_features", RowsOf(sessions, &S::features, f), {"S", "F"},
          "each session's features (NaN for features of a demonstrator's set of sessions)");
  ar.Data("session_score", ColumnOf(sessions, &S::score), {"S"},
          "combined score of the session's own features");
  ar.Data("session_rating", ColumnOf(sessions, &S::rating), {"S"}, "manifest rating (NaN: unrated)");
  ar.Meta("dmax", dmax, "largest dimension of the residual curves");
  ar.Meta("embedding", embedding, "the shared embedding the spread is measured in");
  ar.Meta("score_rule", score_rule, "the combined score's definition");
  ar.Meta("levels", levels, "ordered skill levels, lowest first, assessed against; empty when none");
  ar.Meta("positive_label", positive_label, "the highest level; empty when no labels");
  ar.Meta("auc", OrNull(auc),
          "AUC of the combined score, highest level against lowest (null without labels)");
  ar.Meta("spearman_level", OrNull(spearman_level),
          "Spearman's rho of the combined score against the level order");
  ar.Meta("spearman_rating", OrNull(spearman_rating),
          "Spearman's rho of the combined score against the mean rating");
  ar.Meta("accuracy", OrNull(accuracy),
          "leave-one-demonstrator-out accuracy of the supervised model's levels");
  ar.Meta("supervised_auc", OrNull(supervised_auc), "AUC of the held-out supervised scores");
  ar.Meta("supervised_spearman_level", OrNull(supervised_spearman_level),
          "Spearman's rho of the held-out supervised scores against the level order");
  ar.Meta("supervised_spearman_rating", OrNull(supervised_spearman_rating),
          "the same against the mean rating");
  ar.Meta("folds", folds, "held-out demonstrators assessed");
  ar.Meta("agreement", Convert([this] { return AgreementTable(); },
                               [this](const nlohmann::json& rows) {
                                 for (const auto& row : rows) {
                                   FeatureAgreement g;
                                   g.name = row.value("feature", "");
                                   g.in_score = row.value("in_score", false);
                                   g.reliability = MetaNumber(row, "reliability");
                                   g.weight = MetaNumber(row, "weight");
                                   g.supervised_weight = MetaNumber(row, "supervised_weight");
                                   g.auc = MetaNumber(row, "auc");
                                   g.spearman_level = MetaNumber(row, "spearman_level");
                                   g.spearman_rating = MetaNumber(row, "spearman_rating");
                                   agreement.push_back(g);
                                 }
                               }),
          "per feature: in_score, reliability, weight, supervised_weight, auc, spearman_level, "
          "spearman_rating");
  ar.Meta("verdict", verdict,
          "whether the combined scores are at least as good as the best single feature");
  ar.Meta("model", model, "what scoring a new session against this assessment needs");
  // Read after the demonstrator datasets, whose names it keys.
  ar.Meta("sessions",
          Convert(
              [this] {
                nlohmann::json ids = nlohmann::json::object();
                for (const auto& d : demonstrators) ids[d.demonstrator] = d.sessions;
                return ids;
              },
              [this](const nlohmann::json& ids) {
                for (auto& d : demonstrators) {
                  if (ids.contains(d.demonstrator)) {
                    d.sessions = ids[d.demonstrator].get<std::vector<std::string>>();
                  }
                }
              }),
          "demonstrator -> session ids");
  ar.Meta("info", info, "parameters of the run used, feature formulas, notes");
  ar.Meta("summary", summary, "one line on what the stage did");
}

SchemaSpec Assessment::Schema() { return DescribeFields<Assessment>(); }

Artifact Assessment::ToArtifact() const { return WriteFields(*this); }

Assessment Assessment::FromArtifact(const Artifact& a) {
  Assessment result = ReadFields<Assessment>(a);
  for (const auto& d : result.demonstrators) {
    if (static_cast<int>(d.residual.size()) != result.dmax) {
      throw InputError(a.source(), "assessment: residual is not demonstrators x dmax");
    }
  }
  return result;
}

}  // namespace demoplan
