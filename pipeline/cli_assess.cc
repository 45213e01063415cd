// `demoplan assess`: the skill assessment of the newest run, as a table or
// as JSON.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "pipeline/cli.h"
#include "pipeline/cli_common.h"
#include "pipeline/store.h"
#include "schemas/assessment.h"

namespace demoplan {

namespace {

std::string Number(double v, const char* format) {
  if (!std::isfinite(v)) return "-";
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, format, v);
  return buffer;
}

void PrintTable(const Assessment& a, std::ostream& out) {
  std::size_t name_width = 12, label_width = 5, level_width = 5;
  for (const auto& d : a.demonstrators) {
    name_width = std::max(name_width, d.demonstrator.size());
    label_width = std::max(label_width, d.label.size());
    level_width = std::max(level_width, d.level.size());
  }
  char line[512];
  std::snprintf(line, sizeof line, "%-4s  %-*s  %8s  %-*s  %8s  %8s  %8s  %-*s\n", "rank",
                static_cast<int>(name_width), "demonstrator", "sessions",
                static_cast<int>(label_width), "label", "R(2)", "spread", "score",
                static_cast<int>(level_width), "level");
  out << line;
  for (const auto& d : a.demonstrators) {
    std::snprintf(line, sizeof line, "%-4d  %-*s  %8zu  %-*s  %8s  %8s  %8s  %-*s\n", d.rank,
                  static_cast<int>(name_width), d.demonstrator.c_str(), d.sessions.size(),
                  static_cast<int>(label_width), d.label.empty() ? "-" : d.label.c_str(),
                  Number(d.residual_2d, "%.4f").c_str(), Number(d.spread, "%.4f").c_str(),
                  Number(d.score, "%.3f").c_str(), static_cast<int>(level_width), d.level.c_str());
    out << line;
  }
  out << a.summary << "\n";
  if (a.labelled()) {
    out << "against the labels (skilled: " << a.positive_label << "): AUC "
        << Number(a.auc, "%.3f") << ", accuracy " << Number(a.accuracy, "%.3f") << " over "
        << a.folds << " held-out demonstrators\n";
  }
  out << a.score_rule << "\n";
}

}  // namespace

std::function<int()> SetupAssess(CLI::App& app) {
  auto workdir = std::make_shared<std::string>(kDefaultWorkdir);
  auto json = std::make_shared<bool>(false);
  app.add_option("--workdir", *workdir, "the workdir of a finished run");
  app.add_flag("--json", *json, "print the assessment as JSON");
  return [workdir, json]() {
    const Assessment a = Assessment::FromArtifact(LatestStageArtifact(*workdir, "assess"));
    if (*json) {
      nlohmann::json out = {{"demonstrators", a.Table()},
                            {"positive_label", a.positive_label},
                            {"auc", std::isfinite(a.auc) ? nlohmann::json(a.auc) : nlohmann::json()},
                            {"accuracy", std::isfinite(a.accuracy) ? nlohmann::json(a.accuracy)
                                                                   : nlohmann::json()},
                            {"folds", a.folds},
                            {"score_rule", a.score_rule},
                            {"summary", a.summary}};
      std::cout << out.dump(2) << "\n";
    } else {
      PrintTable(a, std::cout);
    }
    return 0;
  };
}

}  // namespace demoplan
