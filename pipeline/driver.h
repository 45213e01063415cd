#ifndef DEMOPLAN_PIPELINE_DRIVER_H_
#define DEMOPLAN_PIPELINE_DRIVER_H_

#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "pipeline/stage_graph.h"

namespace demoplan {

// Parameters as the user gave them: a YAML file (nested `stage: {param: v}`
// or flat `stage.param: v`) and `--set stage.param=value` overrides.
struct ParamSources {
  std::string params_file;
  std::vector<std::string> sets;
};

// Every declared parameter of the graph with its resolved value (defaults,
// then the file, then --set), coerced to its declared type. Throws
// InputError for unknown names (with "did you mean"), wrong types, values
// out of range and malformed files.
nlohmann::json ResolveParams(const StageGraph& graph, const ParamSources& sources);

// The parameters of one stage (the ones it declared) out of the resolved set.
nlohmann::json StageParams(const StageDef& stage, const nlohmann::json& resolved);

// The files a run of `stage` reads outside the store, each with the SHA-256
// of its contents (absolute path -> hex digest); {} for a stage that reads
// none. Throws InputError for a file the stage may not read.
nlohmann::json StageFiles(const StageDef& stage, const StageFileContext& context);

// The cache key of a stage run: stage name, version, its canonical
// parameters, the content hashes of its inputs and the files it reads.
std::string CacheKey(const StageDef& stage, const nlohmann::json& stage_params,
                     const std::vector<std::string>& input_hashes, const nlohmann::json& files);

// "neighbours.k 8 -> 10" for each parameter of `stages` that differs
// between two resolved sets.
std::vector<std::string> ParamDiff(const StageGraph& graph, const std::vector<std::string>& stages,
                                   const nlohmann::json& before, const nlohmann::json& after);

// What the driver tells the person watching.
class RunObserver {
 public:
  virtual ~RunObserver() = default;
  virtual void Message(const std::string& text) { (void)text; }
  virtual void StageStarted(const std::string& stage, const std::string& reason) {
    (void)stage;
    (void)reason;
  }
  virtual void StageProgress(const std::string& stage, double fraction, const std::string& what) {
    (void)stage;
    (void)fraction;
    (void)what;
  }
  virtual void StageWarning(const std::string& stage, const std::string& text) {
    (void)stage;
    (void)text;
  }
  // A stage's own message (Reporter::Info): detail, such as its timings.
  virtual void StageInfo(const std::string& stage, const std::string& text) {
    Message(stage + ": " + text);
  }
  // `record` is the stage's entry of the run record.
  virtual void StageFinished(const nlohmann::json& record) { (void)record; }
};

struct RunRequest {
  std::string dataset_dir;
  std::string workdir;
  ParamSources params;
  std::string until;  // run only this stage and what it needs ("" = all)
  int jobs = 1;
  double lock_wait_s = 0;
  std::vector<std::string> allow_read;  // see StageInputs::allow_read
};

struct RunResult {
  std::string run_id;
  nlohmann::json record;  // as written to <workdir>/runs/<run_id>.json
};

// Runs the graph: reuses every artifact whose key is in the store, computes
// the rest (independent stages in parallel with `jobs`), stores outputs
// atomically, writes the run record and, when the report stage ran, the
// report folder. On failure the record is written with status "failed"
// and the error is rethrown.
RunResult RunPipeline(const StageGraph& graph, const RunRequest& request, RunObserver& observer);

// What `demoplan run` would do now, without doing it: per stage whether its
// artifact is up to date or stale, and why.
nlohmann::json PipelineStatus(const StageGraph& graph, const RunRequest& request);

// Writes the folder `target_dir` (a run's <workdir>/report/) from a report
// artifact (files/<path> datasets, meta summary_json), adding the run's
// `stages` section to summary.json and `comparison_html` (the "compared
// with the previous run" section) after index.html's title, and the run's
// own facts (run_facts.h) from `run_record`. Replaces the folder as a whole.
void ExportReport(const Artifact& report, const std::string& target_dir,
                  const nlohmann::json& stage_records, const std::string& comparison_html,
                  const nlohmann::json& run_record = nlohmann::json::object());

}  // namespace demoplan

#endif  // DEMOPLAN_PIPELINE_DRIVER_H_
