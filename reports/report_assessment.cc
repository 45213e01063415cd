#include "reports/report_assessment.h"

#include <cmath>
#include <string>
#include <vector>

#include "common/format.h"

namespace demoplan {
namespace {

std::vector<int> ScoreColumns(const Assessment& a) {
  std::vector<int> columns;
  for (std::size_t j = 0; j < a.agreement.size(); ++j) {
    if (a.agreement[j].in_score) columns.push_back(static_cast<int>(j));
  }
  return columns;
}

}  // namespace

void WriteAssessmentSection(const Assessment& a, HtmlPage& page) {
  const auto columns = ScoreColumns(a);
  const bool supervised = a.folds > 0;
  {
    std::vector<std::string> header{"rank", "demonstrator", "sessions", "label", "assessed level", "score"};
    if (supervised) header.push_back("supervised score (held out)");
    for (int j : columns) header.push_back(a.feature_names[j]);
    std::vector<bool> numeric(header.size(), true);
    numeric[1] = numeric[3] = numeric[4] = false;
    std::vector<std::vector<std::string>> rows;
    for (const auto& d : a.demonstrators) {
      std::vector<std::string> row{std::to_string(d.rank), d.demonstrator, std::to_string(d.sessions.size()),
                                   d.label.empty() ? "-" : d.label, d.level, FixedOrDash(d.score)};
      if (supervised) row.push_back(FixedOrDash(d.supervised_score));
      for (int j : columns) row.push_back(ConvertedOrDash(d.features[j], "%.4g"));
      rows.push_back(row);
    }
    page.Table(header, rows, numeric, "Demonstrators, most skilled first, with the features of the score");
  }
  {
    std::vector<std::string> header{"demonstrator", "score"};
    for (int j : columns) header.push_back(a.feature_names[j]);
    std::vector<bool> numeric(header.size(), true);
    numeric[0] = false;
    std::vector<std::vector<std::string>> rows;
    for (const auto& d : a.demonstrators) {
      std::vector<std::string> row{d.demonstrator, FixedOrDash(d.score)};
      for (int j : columns) row.push_back(ConvertedOrDash(d.contributions[j], "%+.3f"));
      rows.push_back(row);
    }
    page.Table(header, rows, numeric, "Each feature's share of each demonstrator's score (the shares add up to it)");
  }
  {
    std::vector<std::vector<std::string>> rows;
    for (const auto& g : a.agreement) {
      rows.push_back({g.name, g.in_score ? "yes" : "-", FixedOrDash(g.reliability), g.in_score ? FixedOrDash(g.weight) : "-",
                      FixedOrDash(g.auc), FixedOrDash(g.spearman_level), FixedOrDash(g.spearman_rating), FixedOrDash(g.supervised_weight)});
    }
    rows.push_back({"combined score", "", "", "", FixedOrDash(a.auc), FixedOrDash(a.spearman_level), FixedOrDash(a.spearman_rating), ""});
    if (supervised) {
      rows.push_back({"supervised model (held out)", "", "", "", FixedOrDash(a.supervised_auc),
                      FixedOrDash(a.supervised_spearman_level), FixedOrDash(a.supervised_spearman_rating), ""});
    }
    const std::string against =
        a.labelled() ? " (AUC: " + a.positive_label + " against " + a.levels.front() + ")" : "";
    page.Table({"feature", "in score", "reliability", "weight", "AUC", "Spearman, level", "Spearman, rating",
                "supervised weight"},
               rows, {false, false, true, true, true, true, true, true},
               "Every feature alone, its sign fixed by its meaning, and the combined scores" + against);
  }
  page.Paragraph(a.summary + ".");
  if (supervised) {
    page.Paragraph("Supervised: a proportional-odds logistic model of the levels, evaluated leave one demonstrator "
                   "out: accuracy " + FixedOrDash(a.accuracy) + " over " + std::to_string(a.folds) +
                   " held-out demonstrators.");
  }
  if (!a.verdict.empty()) page.Paragraph(a.verdict);
  page.Note(a.score_rule + ".");
  const nlohmann::json formulas = a.info.value("features", nlohmann::json::object());
  if (!formulas.empty()) {
    std::string html = "<dl class=\"features\">\n";
    for (const auto& [name, formula] : formulas.items()) {
      html += "<dt>" + HtmlEscape(name) + "</dt><dd>" + HtmlEscape(formula.get<std::string>()) + "</dd>\n";
    }
    page.Raw(html + "</dl>\n");
  }
  for (const auto& note : a.info.value("notes", nlohmann::json::array())) page.Note(note.get<std::string>());
}

AssessmentFeaturesData AssessmentFeaturesOf(const Assessment& a) {
  AssessmentFeaturesData data;
  data.levels = a.levels;
  for (const auto& d : a.demonstrators) data.labels.push_back(d.label);
  auto titled = [&](const std::string& name, double auc) {
    return std::isfinite(auc) ? name + ", AUC " + ConvertedOrDash(auc, "%.2f") : name;
  };
  for (int j : ScoreColumns(a)) {
    FeaturePanel panel;
    const FeatureAgreement& g = a.agreement[j];
    panel.title = titled(g.name, g.auc);
    for (const auto& d : a.demonstrators) panel.values.push_back(d.features[j]);
    data.panels.push_back(panel);
  }
  FeaturePanel combined{titled("combined score", a.auc), {}};
  for (const auto& d : a.demonstrators) combined.values.push_back(d.score);
  data.panels.push_back(combined);
  if (a.folds > 0) {
    FeaturePanel held{titled("supervised (held out)", a.supervised_auc), {}};
    for (const auto& d : a.demonstrators) held.values.push_back(d.supervised_score);
    data.panels.push_back(held);
  }
  return data;
}

nlohmann::json AssessmentMetricsJson(const Assessment& a) {
  nlohmann::json j = a.Metrics();
  j["features"] = a.AgreementTable();
  return j;
}

}  // namespace demoplan
