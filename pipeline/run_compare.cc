#include "pipeline/run_compare.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <set>

#include "common/error.h"
#include "common/file_io.h"
#include "common/format.h"
#include "common/params.h"
#include "reports/html.h"

namespace demoplan {

namespace fs = std::filesystem;

namespace {

std::string RunIdOf(const std::string& record_path) { return fs::path(record_path).stem().string(); }

std::string NewestRunsHint(const std::vector<std::string>& runs) {
  if (runs.empty()) return "this workdir has no finished run";
  std::string hint = "the newest: ";
  const std::size_t shown = std::min<std::size_t>(runs.size(), 5);
  for (std::size_t i = 0; i < shown; ++i) {
    hint += (i ? ", " : "") + runs[runs.size() - 1 - i];
  }
  return hint;
}

// Text shorter than this is a label worth comparing ("experienced",
// "stisomap"); longer text is prose (a score rule) and is left out.
constexpr std::size_t kMaxLabelChars = 40;

void Flatten(const std::string& name, const nlohmann::json& value,
             std::vector<std::pair<std::string, nlohmann::json>>* out) {
  if (value.is_object()) {
    for (const auto& [key, item] : value.items()) {
      Flatten(name.empty() ? key : name + "." + key, item, out);
    }
  } else if (value.is_array()) {
    // Residual variance R(d), d = 1, 2, ...: each dimension is a figure of
    // its own. Other lists (one value per plan) are not headline figures.
    const bool residual = name.rfind("residual_variance", 0) == 0;
    if (!residual) return;
    for (std::size_t d = 0; d < value.size(); ++d) {
      if (value[d].is_number()) {
        out->emplace_back(name + ".R(" + std::to_string(d + 1) + ")", value[d]);
      }
    }
  } else if (value.is_number() || value.is_boolean()) {
    out->emplace_back(name, value);
  } else if (value.is_string() && value.get_ref<const std::string&>().size() <= kMaxLabelChars) {
    out->emplace_back(name, value);
  }
}

bool IsInteger(const nlohmann::json& v) { return v.is_number_integer() || v.is_number_unsigned(); }

std::string Header(const RunSnapshot& run) {
  return run.run_id + " (" + run.record.value("dataset", std::string("?")) + ")";
}

}  // namespace

std::vector<std::string> FinishedRuns(const Store& store) {
  std::vector<std::string> runs;
  for (const auto& path : store.RunRecords()) {
    const nlohmann::json record = store.ReadRunRecord(path);
    if (record.at("status") == "ok") runs.push_back(RunIdOf(path));
  }
  return runs;
}

std::string ResolveRun(const Store& store, const std::string& given) {
  const std::vector<std::string> runs = FinishedRuns(store);
  std::vector<std::string> matches;
  for (const auto& id : runs) {
    if (id == given) return id;
    if (!given.empty() && id.rfind(given, 0) == 0) matches.push_back(id);
  }
  if (matches.size() == 1) return matches.front();
  if (matches.empty()) {
    throw InputError(Excerpt(given), "no finished run of workdir " + store.workdir() +
                                         " has this id or starts with it; " +
                                         NewestRunsHint(runs));
  }
  throw InputError(Excerpt(given), std::to_string(matches.size()) +
                                       " runs start with this; give more of the id (" +
                                       NewestRunsHint(matches) + ")");
}

std::string ReportKeyOf(const nlohmann::json& record) {
  for (const auto& s : record.at("stages")) {
    if (s.at("name") == "report" && s.contains("key") && s.at("key").is_string()) {
      return s.at("key").get<std::string>();
    }
  }
  return "";
}

nlohmann::json ReadRun(const Store& store, const std::string& run_id) {
  return store.ReadRunRecord((fs::path(store.workdir()) / "runs" / (run_id + ".json")).string());
}

RunSnapshot LoadRun(const Store& store, const std::string& run_id) {
  RunSnapshot run;
  run.run_id = run_id;
  run.record = ReadRun(store, run_id);
  run.report_key = ReportKeyOf(run.record);
  if (run.report_key.empty()) {
    run.summary_problem = "the run made no report (it stopped before the report stage)";
    return run;
  }
  std::string problem;
  if (const auto report = store.Load("report", run.report_key, &problem)) {
    run.summary = report->meta().value("summary_json", nlohmann::json::object());
  } else {
    run.summary_problem = problem.empty() ? "its report is no longer in the store" : problem;
  }
  return run;
}

std::optional<std::string> PreviousRunWithReport(const Store& store, const std::string& run_id) {
  const std::vector<std::string> runs = FinishedRuns(store);
  for (auto it = runs.rbegin(); it != runs.rend(); ++it) {
    if (*it >= run_id) continue;  // ids start with a UTC time stamp
    if (!ReportKeyOf(ReadRun(store, *it)).empty()) return *it;
  }
  return std::nullopt;
}

std::vector<ValueChange> DiffParams(const nlohmann::json& before, const nlohmann::json& after) {
  std::set<std::string> names;
  for (const auto& [name, value] : before.items()) names.insert(name);
  for (const auto& [name, value] : after.items()) names.insert(name);
  std::vector<ValueChange> changes;
  for (const auto& name : names) {
    const nlohmann::json a = before.value(name, nlohmann::json());
    const nlohmann::json b = after.value(name, nlohmann::json());
    if (a != b) changes.push_back({name, a, b});
  }
  return changes;
}

std::vector<std::pair<std::string, nlohmann::json>> HeadlineMetrics(
    const nlohmann::json& summary) {
  std::vector<std::pair<std::string, nlohmann::json>> metrics;
  if (!summary.is_object()) return metrics;
  for (const auto& [key, value] : summary.items()) {
    // Timings differ on every run; the spread of the residual variance
    // over landmark draws is not a headline figure.
    if (key == "stages" || key == "residual_variance_stderr") continue;
    if (key == "assessment" && value.is_array()) {
      for (const auto& row : value) {
        if (!row.is_object() || !row.contains("demonstrator")) continue;
        const std::string who = row.at("demonstrator").is_string()
                                    ? row.at("demonstrator").get<std::string>()
                                    : row.at("demonstrator").dump();
        for (const char* field : {"score", "rank", "level"}) {
          if (row.contains(field)) {
            metrics.emplace_back("assessment." + who + "." + field, row.at(field));
          }
        }
      }
      continue;
    }
    Flatten(key, value, &metrics);
  }
  return metrics;
}

std::vector<ValueChange> DiffMetrics(const nlohmann::json& before, const nlohmann::json& after,
                                     bool all) {
  const auto a = HeadlineMetrics(before);
  const auto b = HeadlineMetrics(after);
  std::vector<ValueChange> rows;
  std::set<std::string> seen;
  auto find = [](const auto& list, const std::string& name) {
    for (const auto& [n, v] : list) {
      if (n == name) return v;
    }
    return nlohmann::json();
  };
  // In the order of the newer run, then what only the older one had.
  for (const auto* list : {&b, &a}) {
    for (const auto& [name, value] : *list) {
      if (!seen.insert(name).second) continue;
      ValueChange row{name, find(a, name), find(b, name)};
      if (all || row.before != row.after) rows.push_back(std::move(row));
    }
  }
  return rows;
}

std::string FormatMetric(const nlohmann::json& value) {
  if (value.is_null()) return "-";
  if (IsInteger(value)) return WithThousands(value.get<long long>());
  if (value.is_number()) return Decimal(value.get<double>());
  if (value.is_string()) return value.get<std::string>();
  return value.dump();
}

std::string FormatChange(const nlohmann::json& before, const nlohmann::json& after) {
  if (!before.is_number() || !after.is_number()) return "";
  if (IsInteger(before) && IsInteger(after)) {
    const long long change = after.get<long long>() - before.get<long long>();
    return (change > 0 ? "+" : "") + WithThousands(change);
  }
  return Decimal(after.get<double>() - before.get<double>(), 4, true);
}

nlohmann::json RunDiffJson(const RunSnapshot& a, const RunSnapshot& b, bool all) {
  nlohmann::json out = {{"a", {{"run", a.run_id}, {"dataset", a.record.value("dataset", "")}}},
                        {"b", {{"run", b.run_id}, {"dataset", b.record.value("dataset", "")}}}};
  nlohmann::json params = nlohmann::json::object();
  for (const auto& c : DiffParams(a.record.value("params", nlohmann::json::object()),
                                  b.record.value("params", nlohmann::json::object()))) {
    params[c.name] = {{"a", c.before}, {"b", c.after}};
  }
  out["params"] = params;
  nlohmann::json metrics = nlohmann::json::object();
  if (a.summary && b.summary) {
    for (const auto& c : DiffMetrics(*a.summary, *b.summary, all)) {
      nlohmann::json row = {{"a", c.before}, {"b", c.after}};
      if (c.before.is_number() && c.after.is_number()) {
        row["change"] = c.after.get<double>() - c.before.get<double>();
      }
      metrics[c.name] = row;
    }
    out["metrics"] = metrics;
  } else {
    out["metrics"] = nullptr;
    out["metrics_missing"] = !a.summary ? a.run_id + ": " + a.summary_problem
                                        : b.run_id + ": " + b.summary_problem;
  }
  return out;
}

namespace {

// Rows padded to each column's widest cell; numbers right-aligned.
std::string Columns(const std::vector<std::vector<std::string>>& rows) {
  std::vector<std::size_t> width;
  for (const auto& row : rows) {
    width.resize(std::max(width.size(), row.size()), 0);
    for (std::size_t c = 0; c < row.size(); ++c) width[c] = std::max(width[c], row[c].size());
  }
  std::string text;
  for (const auto& row : rows) {
    std::string line = "  ";
    for (std::size_t c = 0; c < row.size(); ++c) {
      const std::string pad(width[c] - row[c].size(), ' ');
      line += c == 0 ? row[c] + pad : "  " + pad + row[c];
    }
    while (!line.empty() && line.back() == ' ') line.pop_back();
    text += line + "\n";
  }
  return text;
}

}  // namespace

std::string RunDiffText(const RunSnapshot& a, const RunSnapshot& b, bool all) {
  std::string text = "a: run " + Header(a) + "\nb: run " + Header(b) + "\n";
  const auto params = DiffParams(a.record.value("params", nlohmann::json::object()),
                                 b.record.value("params", nlohmann::json::object()));
  if (params.empty()) {
    text += "parameters: none differ\n";
  } else {
    std::vector<std::vector<std::string>> rows = {{"parameter", "a", "b"}};
    for (const auto& c : params) {
      rows.push_back({c.name, c.before.is_null() ? "(unset)" : FormatParamValue(c.before),
                      c.after.is_null() ? "(unset)" : FormatParamValue(c.after)});
    }
    text += "parameters:\n" + Columns(rows);
  }
  if (!a.summary || !b.summary) {
    text += "metrics: not compared: " +
            (!a.summary ? a.run_id + ": " + a.summary_problem : b.run_id + ": " + b.summary_problem) +
            "\n";
    return text;
  }
  const auto metrics = DiffMetrics(*a.summary, *b.summary, all);
  if (metrics.empty()) {
    text += "metrics: none differ\n";
    return text;
  }
  std::vector<std::vector<std::string>> rows = {{"metric", "a", "b", "change"}};
  for (const auto& c : metrics) {
    rows.push_back({c.name, FormatMetric(c.before), FormatMetric(c.after),
                    FormatChange(c.before, c.after)});
  }
  text += std::string(all ? "metrics:\n" : "metrics that moved:\n") + Columns(rows);
  return text;
}

std::string ComparisonHtml(const std::optional<RunSnapshot>& previous,
                           const nlohmann::json& current_params,
                           const nlohmann::json& current_summary) {
  HtmlPage section("");
  section.Heading(2, "Compared with the previous run", "comparison");
  if (!previous) {
    section.Paragraph("This is the first report of this workdir: there is no earlier run to "
                      "compare with.");
    return section.Body();
  }
  section.Paragraph("Previous run: " + Header(*previous) +
                    ". `demoplan diff` prints the same comparison, and `demoplan report " +
                    previous->run_id + " --out DIR` exports that run's report.");
  const auto params =
      DiffParams(previous->record.value("params", nlohmann::json::object()), current_params);
  std::vector<std::vector<std::string>> rows;
  for (const auto& c : params) {
    rows.push_back({c.name, c.before.is_null() ? "(unset)" : FormatParamValue(c.before),
                    c.after.is_null() ? "(unset)" : FormatParamValue(c.after)});
  }
  if (rows.empty()) {
    section.Paragraph("No parameter differs.");
  } else {
    section.Table({"parameter", "previous", "this run"}, rows, {false, true, true},
                  "Parameters that differ");
  }
  if (!previous->summary) {
    section.Note("Metrics not compared: " + previous->summary_problem + ".");
    return section.Body();
  }
  rows.clear();
  for (const auto& c : DiffMetrics(*previous->summary, current_summary, false)) {
    rows.push_back({c.name, FormatMetric(c.before), FormatMetric(c.after),
                    FormatChange(c.before, c.after)});
  }
  if (rows.empty()) {
    section.Paragraph("No metric moved.");
  } else {
    section.Table({"metric", "previous", "this run", "change"}, rows, {false, true, true, true},
                  "Metrics that moved");
  }
  return section.Body();
}

}  // namespace demoplan
