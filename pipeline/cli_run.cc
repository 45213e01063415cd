#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <thread>

#include "common/format.h"
#include "pipeline/cli.h"
#include "pipeline/cli_common.h"
#include "pipeline/driver.h"
#include "pipeline/log.h"

namespace demoplan {

namespace fs = std::filesystem;

std::string DefaultDatasetDir() {
  const fs::path here = "datasets/wam-touch3";
  if (fs::exists(here)) return here.string();
  const fs::path built = fs::path(DEMOPLAN_SOURCE_DIR) / "datasets" / "wam-touch3";
  if (fs::exists(built)) return built.string();
  return here.string();
}

namespace {

// Prints the run as it goes: one line per stage on `table` (standard
// output, or standard error when standard output carries JSON); on
// standard error, through the log, why each stage runs, the stages'
// warnings and, with --verbose, their own messages. Progress inside long
// stages is one line redrawn in place on a terminal; elsewhere it is kept
// for --verbose, where each update is a line of its own.
class ConsoleObserver : public RunObserver {
 public:
  ConsoleObserver(int stages, std::ostream& table)
      : stages_(stages), tty_(::isatty(2)), table_(table) {}
  void Message(const std::string& text) override {
    ClearLine();
    if (text.rfind("warning: ", 0) == 0) {
      Log().warn("{}", text);
    } else {
      Log().info("{}", text);
    }
  }
  void StageStarted(const std::string& stage, const std::string& reason) override {
    ClearLine();
    Log().info("{}: {}", stage, reason);
  }
  void StageInfo(const std::string& stage, const std::string& text) override {
    ClearLine();
    Log().debug("{}: {}", stage, text);
  }
  void StageProgress(const std::string& stage, double fraction, const std::string& what) override {
    char line[256];
    std::snprintf(line, sizeof(line), "  %s: %3.0f%% %s", stage.c_str(), 100.0 * fraction,
                  what.c_str());
    if (tty_ && Log().should_log(spdlog::level::info)) {
      std::cerr << "\r\033[K" << line << std::flush;
      pending_ = true;
    } else if (!tty_) {
      Log().debug("{}", line);
    }
  }
  void StageWarning(const std::string& stage, const std::string& text) override {
    ClearLine();
    Log().warn("{}: warning: {}", stage, text);
  }
  void StageFinished(const nlohmann::json& r) override {
    ClearLine();
    ++finished_;
    char head[128];
    const bool reused = r.value("reused", false);
    std::snprintf(head, sizeof(head), "[%2d/%d] %-19s %-8s %7.2f s", finished_, stages_,
                  r.value("name", "").c_str(), reused ? "reused" : "computed",
                  r.value("seconds", 0.0));
    table_ << head;
    const std::string summary = r.value("summary", "");
    if (!summary.empty()) table_ << "  " << summary;
    table_ << std::endl;
  }

 private:
  void ClearLine() {
    if (pending_) std::cerr << "\r\033[K";
    pending_ = false;
  }
  int stages_;
  bool tty_;
  std::ostream& table_;
  bool pending_ = false;
  int finished_ = 0;
};

}  // namespace

std::function<int()> SetupRun(CLI::App& app) {
  auto request = std::make_shared<RunRequest>();
  request->dataset_dir = "";
  request->workdir = kDefaultWorkdir;
  request->jobs = std::max(1u, std::thread::hardware_concurrency());
  app.add_option("--dataset", request->dataset_dir,
                 "dataset folder (with dataset.yaml, or session logs to infer one from), or one "
                 "HDF5 file or ROS bag; default datasets/wam-touch3");
  app.add_option("--workdir", request->workdir, "where the store, run records and report go")
      ->capture_default_str();
  app.add_option("--params", request->params.params_file,
                 "YAML file of parameters (`stage: {param: value}`)");
  app.add_option("--set", request->params.sets, "override one parameter: STAGE.PARAM=VALUE")
      ->allow_extra_args(false);
  app.add_option("--until", request->until, "run only this stage (or group: neighbours, embed) and the stages it needs");
  app.add_option("--jobs", request->jobs, "stages run in parallel")->capture_default_str();
  app.add_option("--allow-read", request->allow_read,
                 "a folder the dataset's robot model and meshes may also be read from (besides "
                 "datasets/robots and the dataset folder's parent); repeatable");
  app.add_option("--wait-lock", request->lock_wait_s,
                 "seconds to wait for another run on the same workdir (default: do not wait)");
  auto json = std::make_shared<bool>(false);
  app.add_flag("--json", *json, "print the run record (JSON) on standard output");
  auto pattern = std::make_shared<std::string>();
  app.add_option("--demonstrator-pattern", *pattern,
                 "without dataset.yaml: a regular expression whose first group (or match) in a "
                 "file name is its demonstrator (ingest.demonstrator_pattern)");
  return [request, json, pattern]() {
    if (request->dataset_dir.empty()) request->dataset_dir = DefaultDatasetDir();
    if (!pattern->empty()) request->params.sets.push_back("ingest.demonstrator_pattern=" + *pattern);
    const StageGraph graph = DefaultStageGraph();
    // Counted on the stages these parameters select (planning.embedding).
    const StageGraph bound = graph.Bind(ResolveParams(graph, request->params));
    const int count = static_cast<int>(
        request->until.empty() ? bound.stages().size() : bound.UpstreamOfTarget(request->until).size());
    ConsoleObserver observer(count, *json ? std::cerr : std::cout);
    Log().debug("demoplan run: dataset {}, workdir {}", request->dataset_dir, request->workdir);
    ShowInferredManifest(*request);
    const RunResult result = RunPipeline(graph, *request, observer);
    if (*json) {
      std::cout << result.record.dump(2) << "\n";
      return 0;
    }
    int computed = 0, reused = 0;
    for (const auto& s : result.record["stages"]) (s.value("reused", false) ? reused : computed)++;
    std::cout << "run " << result.run_id << ": " << computed << " computed, " << reused
              << " reused in " << Significant(result.record.value("seconds", 0.0), 3) << " s; record "
              << (fs::path(request->workdir) / "runs" / (result.run_id + ".json")).string()
              << "\n";
    const fs::path report = fs::path(request->workdir) / "report" / "index.html";
    if (fs::exists(report)) std::cout << "report: " << report.string() << "\n";
    return 0;
  };
}

std::function<int()> SetupStatus(CLI::App& app) {
  auto request = std::make_shared<RunRequest>();
  auto json = std::make_shared<bool>(false);
  request->workdir = kDefaultWorkdir;
  app.add_option("--workdir", request->workdir, "the workdir")->capture_default_str();
  app.add_option("--dataset", request->dataset_dir, "dataset folder; default datasets/wam-touch3");
  app.add_option("--allow-read", request->allow_read,
                 "a folder the robot model may also be read from (as for `run`)");
  app.add_option("--params", request->params.params_file, "YAML file of parameters");
  app.add_option("--set", request->params.sets, "parameter override STAGE.PARAM=VALUE");
  app.add_flag("--json", *json, "machine-readable output");
  auto exit_code = std::make_shared<bool>(false);
  app.add_flag("--exit-code", *exit_code,
               "exit 1 when a stage is stale, 0 when all are up to date (for scripts)");
  return [request, json, exit_code]() {
    if (request->dataset_dir.empty()) request->dataset_dir = DefaultDatasetDir();
    const nlohmann::json status = PipelineStatus(DefaultStageGraph(), *request);
    const bool up_to_date = status["up_to_date"].get<bool>();
    const int code = *exit_code && !up_to_date ? kStaleExitCode : 0;
    if (*json) {
      std::cout << status.dump(2) << "\n";
      return code;
    }
    std::cout << "workdir " << request->workdir << ": " << (up_to_date ? "up to date" : "stale")
              << "\n";
    for (const auto& s : status["stages"]) {
      std::printf("  %-19s %-10s %s\n", s["name"].get<std::string>().c_str(),
                  s["state"].get<std::string>().c_str(), s.value("reason", "").c_str());
    }
    return code;
  };
}

}  // namespace demoplan
