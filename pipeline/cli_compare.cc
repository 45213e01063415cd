// `demoplan diff` and `demoplan report`: any two runs of a workdir compared,
// and any run's report exported again from the store.
#include <filesystem>
#include <iostream>
#include <memory>

#include "common/error.h"
#include "common/file_io.h"
#include "pipeline/cli.h"
#include "pipeline/cli_common.h"
#include "pipeline/driver.h"
#include "pipeline/run_compare.h"
#include "pipeline/store.h"

namespace demoplan {

namespace fs = std::filesystem;

namespace {

// A folder `report --out` may replace as a whole: absent, empty, or an
// earlier export (index.html and summary.json in it). Anything else is a
// person's folder and is left alone.
void CheckReportTarget(const fs::path& out) {
  std::error_code ec;
  const fs::file_status status = fs::symlink_status(out, ec);
  if (ec || !fs::exists(status)) return;
  if (fs::is_symlink(status)) {
    throw InputError(out.string(), "is a symbolic link; demoplan does not write through links "
                                   "(give the path of the folder itself)");
  }
  if (!fs::is_directory(status)) {
    throw InputError(out.string(), "exists and is not a folder; --out names the folder the "
                                   "report is written to");
  }
  if (fs::is_empty(out)) return;
  if (fs::is_regular_file(out / "index.html") && fs::is_regular_file(out / "summary.json")) return;
  throw InputError(out.string(), "is a folder that holds other files than a demoplan report; "
                                 "give a new or empty folder (the report replaces it as a whole)");
}

}  // namespace

std::function<int()> SetupDiff(CLI::App& app) {
  struct Args {
    std::string workdir = kDefaultWorkdir;
    std::vector<std::string> runs;
    bool json = false;
    bool all = false;
  };
  auto args = std::make_shared<Args>();
  app.add_option("--workdir", args->workdir, "the workdir")->capture_default_str();
  app.add_option("runs", args->runs,
                 "RUN_A RUN_B: two run ids, or unique prefixes of them (default: the two newest "
                 "finished runs; one id: that run against the newest)")
      ->expected(0, 2);
  app.add_flag("--json", args->json, "machine-readable output");
  app.add_flag("--all", args->all, "list every metric, also those that did not move");
  return [args]() -> int {
    const Store store(args->workdir);
    std::string a, b;
    if (args->runs.size() == 2) {
      a = ResolveRun(store, args->runs[0]);
      b = ResolveRun(store, args->runs[1]);
    } else {
      const std::vector<std::string> runs = FinishedRuns(store);
      if (args->runs.size() == 1) {
        if (runs.empty()) throw InputError(args->workdir, "no finished run in this workdir");
        a = ResolveRun(store, args->runs[0]);
        b = runs.back();
      } else {
        if (runs.size() < 2) {
          throw InputError(args->workdir,
                           std::to_string(runs.size()) +
                               " finished run(s) in this workdir; `demoplan diff` needs two "
                               "(run again with other parameters, or name two runs)");
        }
        a = runs[runs.size() - 2];
        b = runs.back();
      }
    }
    const RunSnapshot run_a = LoadRun(store, a);
    const RunSnapshot run_b = LoadRun(store, b);
    if (args->json) {
      std::cout << RunDiffJson(run_a, run_b, args->all).dump(2) << "\n";
    } else {
      std::cout << RunDiffText(run_a, run_b, args->all);
    }
    return 0;
  };
}

std::function<int()> SetupReport(CLI::App& app) {
  struct Args {
    std::string workdir = kDefaultWorkdir;
    std::string run;
    std::string out;
  };
  auto args = std::make_shared<Args>();
  app.add_option("--workdir", args->workdir, "the workdir")->capture_default_str();
  app.add_option("run", args->run,
                 "a run id, or a unique prefix of one (default: the newest run with a report)");
  app.add_option("--out", args->out, "folder to write index.html, its figures and summary.json")
      ->required();
  return [args]() -> int {
    const Store store(args->workdir);
    std::string id;
    if (!args->run.empty()) {
      id = ResolveRun(store, args->run);
    } else {
      const std::vector<std::string> runs = FinishedRuns(store);
      for (auto it = runs.rbegin(); it != runs.rend() && id.empty(); ++it) {
        if (!ReportKeyOf(ReadRun(store, *it)).empty()) id = *it;
      }
      if (id.empty()) throw InputError(args->workdir, "no run of this workdir made a report");
    }
    const RunSnapshot run = LoadRun(store, id);
    if (run.report_key.empty()) throw InputError(id, run.summary_problem);
    std::string problem;
    const auto report = store.Load("report", run.report_key, &problem);
    if (!report) {
      throw InputError(id, "its report artifact " + store.PathFor("report", run.report_key) +
                               " cannot be used: " +
                               (problem.empty() ? "it is no longer in the store" : problem));
    }
    CheckReportTarget(args->out);
    std::optional<RunSnapshot> previous;
    if (const auto before = PreviousRunWithReport(store, id)) previous = LoadRun(store, *before);
    ExportReport(*report, args->out, run.record.at("stages"),
                 ComparisonHtml(previous, run.record.value("params", nlohmann::json::object()),
                                report->meta().value("summary_json", nlohmann::json::object())),
                 run.record);
    std::cout << "report of run " << id << ": " << (fs::path(args->out) / "index.html").string()
              << "\n";
    return 0;
  };
}

}  // namespace demoplan
