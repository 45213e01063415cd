#ifndef DEMOPLAN_PIPELINE_RUN_COMPARE_H_
#define DEMOPLAN_PIPELINE_RUN_COMPARE_H_

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pipeline/store.h"

namespace demoplan {

// A finished run as `diff` and `report` see it: its record and, while the
// store still holds its report artifact, the content of its summary.json.
struct RunSnapshot {
  std::string run_id;
  nlohmann::json record;
  std::optional<nlohmann::json> summary;
  std::string summary_problem;  // why `summary` is absent
  // The key of the run's report artifact ("" when the run made none).
  std::string report_key;
};

// The ids of the workdir's successful runs, oldest first.
std::vector<std::string> FinishedRuns(const Store& store);
// A run named by its id or by a unique prefix of it. Exit 2 naming the
// newest runs when there is no such run, or several.
std::string ResolveRun(const Store& store, const std::string& given);
// A run's record (exit 2 naming the file when it is malformed).
nlohmann::json ReadRun(const Store& store, const std::string& run_id);
// The key of the report a run record names ("" when it made none).
std::string ReportKeyOf(const nlohmann::json& record);
RunSnapshot LoadRun(const Store& store, const std::string& run_id);
// The newest successful run older than `run_id` that made a report.
std::optional<std::string> PreviousRunWithReport(const Store& store, const std::string& run_id);

// Values are JSON; null stands for "not set" or "not reported".
struct ValueChange {
  std::string name;
  nlohmann::json before;
  nlohmann::json after;
};

// Every parameter whose resolved value differs, by name.
std::vector<ValueChange> DiffParams(const nlohmann::json& before, const nlohmann::json& after);

// The headline figures of a summary.json under stable, readable names:
// residual variance per method and dimension ("residual_variance.isomap.R(2)"),
// elbows, regions, plans, the assessment per demonstrator and its metrics.
// Lists of per-plan values, stage timings and long prose are left out.
std::vector<std::pair<std::string, nlohmann::json>> HeadlineMetrics(
    const nlohmann::json& summary);

// The headline metrics of both summaries in order; `all` keeps the equal
// ones too.
std::vector<ValueChange> DiffMetrics(const nlohmann::json& before, const nlohmann::json& after,
                                     bool all);

// A value for people: integers as they are, other numbers to four
// significant digits, "-" for null.
std::string FormatMetric(const nlohmann::json& value);
// after - before for two numbers ("+0.0164", "-1"), else "".
std::string FormatChange(const nlohmann::json& before, const nlohmann::json& after);

// `demoplan diff` in its three forms.
nlohmann::json RunDiffJson(const RunSnapshot& a, const RunSnapshot& b, bool all);
std::string RunDiffText(const RunSnapshot& a, const RunSnapshot& b, bool all);
// The report's "compared with the previous run" section (an HTML fragment);
// `previous` is absent for a workdir's first report.
std::string ComparisonHtml(const std::optional<RunSnapshot>& previous,
                           const nlohmann::json& current_params,
                           const nlohmann::json& current_summary);

}  // namespace demoplan

#endif  // DEMOPLAN_PIPELINE_RUN_COMPARE_H_
