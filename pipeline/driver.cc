#include "pipeline/driver.h"

#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <mutex>
#include <set>

#include <tbb/task_arena.h>
#include <tbb/task_group.h>

#include "common/error.h"
#include "common/file_io.h"
#include "common/hash.h"
#include "common/interrupt.h"
#include "common/time.h"
#include "pipeline/lock.h"
#include "pipeline/run_compare.h"
#include "pipeline/run_facts.h"
#include "pipeline/store.h"

namespace demoplan {

namespace fs = std::filesystem;

namespace {

std::string RunId() {
  const auto now = std::chrono::system_clock::now();
  const auto ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  char suffix[32];
  std::snprintf(suffix, sizeof(suffix), "%03dZ-%d", static_cast<int>(ms), static_cast<int>(::getpid()));
  return CompactTimestamp(now) + suffix;
}

// CPU seconds (user + system) of the whole process so far, every thread.
double ProcessCpuSeconds() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_utime.tv_sec + usage.ru_utime.tv_usec * 1e-6 + usage.ru_stime.tv_sec +
         usage.ru_stime.tv_usec * 1e-6;
}

constexpr std::uint64_t kMaxParamsFileBytes = 16u << 20;

// What is quoted of a --set argument in messages.
std::string SetPlace(const std::string& set) { return "--set " + Excerpt(set, 80); }

std::string SummaryOf(const nlohmann::json& meta) {
  const auto it = meta.find("summary");
  return it != meta.end() && it->is_string() ? it->get<std::string>() : "";
}

// Forwards a stage's reports to the observer, throttling progress.
class StageReporter : public Reporter {
 public:
  StageReporter(std::string stage, RunObserver& observer, std::mutex& mutex)
      : stage_(std::move(stage)), observer_(observer), mutex_(mutex) {}
  void Progress(double fraction, std::string_view what) override {
    const auto now = std::chrono::steady_clock::now();
    if (now - last_ < std::chrono::milliseconds(500) && fraction < 1.0) return;
    last_ = now;
    std::lock_guard<std::mutex> lock(mutex_);
    observer_.StageProgress(stage_, fraction, std::string(what));
  }
  void Info(std::string_view message) override {
    std::lock_guard<std::mutex> lock(mutex_);
    observer_.StageInfo(stage_, std::string(message));
  }
  void Warn(std::string_view message) override {
    std::lock_guard<std::mutex> lock(mutex_);
    warnings_.emplace_back(message);
    observer_.StageWarning(stage_, std::string(message));
  }
  bool Cancelled() const override { return InterruptRequested(); }
  const std::vector<std::string>& warnings() const { return warnings_; }

 private:
  std::string stage_;
  RunObserver& observer_;
  std::mutex& mutex_;
  std::chrono::steady_clock::time_point last_{};
  std::vector<std::string> warnings_;
};

const nlohmann::json* FindStageRecord(const nlohmann::json& record, const std::string& name) {
  if (!record.contains("stages")) return nullptr;
  for (const auto& s : record.at("stages")) {
    if (s.value("name", "") == name) return &s;
  }
  return nullptr;
}

struct StageState {
  const StageDef* def = nullptr;
  bool started = false;
  bool done = false;
  std::string key;
  std::string content_hash;
  std::shared_ptr<const Artifact> artifact;  // loaded on demand
  std::mutex load_mutex;
  nlohmann::json meta;  // the artifact's meta, for the files of stages below
  nlohmann::json record;
};

}  // namespace

nlohmann::json ResolveParams(const StageGraph& graph, const ParamSources& sources) {
  nlohmann::json resolved = nlohmann::json::object();
  for (const auto& [name, decl] : graph.params()) resolved[name] = decl.default_value;

  if (!sources.params_file.empty()) {
    const std::string& file = sources.params_file;
    const nlohmann::json given = ParseParamsFile(
        ReadBoundedFile(file, kMaxParamsFileBytes, "the 16 MB limit of a parameters file",
                        "parameters file"),
        file, graph.params());
    for (const auto& [name, value] : given.items()) resolved[name] = value;
  }
  for (const auto& set : sources.sets) {
    const auto eq = set.find('=');
    const std::string where = SetPlace(set);
    if (eq == std::string::npos || eq == 0) {
      throw InputError(where, "expected STAGE.PARAM=VALUE");
    }
    const std::string name = set.substr(0, eq);
    const ParamDecl& decl = FindParamDecl(graph.params(), name, where);
    resolved[name] = ParseParamText(decl, set.substr(eq + 1), where);
  }
  return resolved;
}

nlohmann::json StageParams(const StageDef& stage, const nlohmann::json& resolved) {
  nlohmann::json declared = nlohmann::json::object();
  for (const auto& p : stage.params) declared[p.name] = resolved.at(p.name);
  if (!stage.reads_param) return declared;
  nlohmann::json params = nlohmann::json::object();
  for (const auto& [name, value] : declared.items()) {
    if (stage.reads_param(name, declared)) params[name] = value;
  }
  return params;
}

namespace {

// Every regular file of the dataset folder but hidden ones: what a stage
// that reads_dataset without listing its files may read.
std::vector<std::string> DatasetFolderFiles(const std::string& dataset_dir) {
  std::error_code ec;
  if (!fs::is_directory(dataset_dir, ec)) {
    throw InputError(dataset_dir, "no such dataset folder (expected a folder with dataset.yaml)");
  }
  const fs::path root = fs::absolute(dataset_dir).lexically_normal();
  std::vector<std::string> files;
  for (auto it = fs::recursive_directory_iterator(root, ec);
       !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (!name.empty() && name.front() == '.') {
      if (it->is_directory()) it.disable_recursion_pending();
      continue;
    }
    if (it->is_regular_file()) files.push_back(it->path().string());
  }
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace

nlohmann::json StageFiles(const StageDef& stage, const StageFileContext& context) {
  std::vector<std::string> paths;
  if (stage.files) {
    paths = stage.files(context);
  } else if (stage.reads_dataset) {
    paths = DatasetFolderFiles(context.dataset_dir);
  }
  nlohmann::json files = nlohmann::json::object();
  for (const auto& path : paths) {
    RequireRegularFile(path, "input file");
    files[path] = Sha256File(path);
  }
  return files;
}

std::string CacheKey(const StageDef& stage, const nlohmann::json& stage_params,
                     const std::vector<std::string>& input_hashes, const nlohmann::json& files) {
  return CacheKeyOf(stage.name, stage.version, stage_params, input_hashes, files);
}

std::vector<std::string> ParamDiff(const StageGraph& graph, const std::vector<std::string>& stages,
                                   const nlohmann::json& before, const nlohmann::json& after) {
  // A record written before a parameter existed lacks it: its default stands
  // in for deciding what the stages read, "(unset)" is shown.
  nlohmann::json before_full = after;
  for (const auto& [name, decl] : graph.params()) before_full[name] = decl.default_value;
  for (const auto& [name, value] : before.items()) before_full[name] = value;
  std::set<std::string> names;
  for (const auto& s : stages) {
    const StageDef& def = graph.Get(s);
    const nlohmann::json read_before = StageParams(def, before_full);
    const nlohmann::json read_after = StageParams(def, after);
    for (const auto& [name, _] : read_before.items()) names.insert(name);
    for (const auto& [name, _] : read_after.items()) names.insert(name);
  }
  std::vector<std::string> diff;
  for (const auto& name : names) {
    const bool had = before.contains(name);
    const nlohmann::json now = after.value(name, nlohmann::json());
    if (had && before.at(name) == now) continue;
    diff.push_back(name + " " + (had ? FormatParamValue(before.at(name)) : "(unset)") + " -> " +
                   FormatParamValue(now));
  }
  return diff;
}

namespace {

// Why a stage that is not in the store has to run: the parameter diff over
// the stage and its upstream stages against the previous run, and the
// sentence the run table and `status` both print.
struct StaleReason {
  std::vector<std::string> param_diff;
  std::string text;
};

std::string ChangedFiles(const nlohmann::json& before, const nlohmann::json& now) {
  std::vector<std::string> changed;
  for (const auto& [path, hash] : now.items()) {
    if (!before.contains(path)) {
      changed.push_back(path + " (new)");
    } else if (before.at(path) != hash) {
      changed.push_back(path);
    }
  }
  for (const auto& [path, hash] : before.items()) {
    if (!now.contains(path)) changed.push_back(path + " (no longer read)");
  }
  std::string text;
  for (std::size_t i = 0; i < changed.size() && i < 3; ++i) text += (i ? ", " : "") + changed[i];
  if (changed.size() > 3) text += " and " + std::to_string(changed.size() - 3) + " more";
  return text;
}

StaleReason WhyStale(const StageGraph& graph, const StageDef& def,
                     const std::optional<nlohmann::json>& previous, const nlohmann::json& resolved,
                     const std::string& key, const nlohmann::json& files) {
  if (!previous) return {{}, "not run before in this workdir"};
  StaleReason why;
  why.param_diff = ParamDiff(graph, graph.Upstream(def.name),
                             previous->value("params", nlohmann::json::object()), resolved);
  if (!why.param_diff.empty()) {
    std::string text;
    for (const auto& d : why.param_diff) text += (text.empty() ? "" : ", ") + d;
    why.text = "re-run (" + text + ")";
    return why;
  }
  const nlohmann::json* before = FindStageRecord(*previous, def.name);
  if (before == nullptr) {
    why.text = "not run before in this workdir";
  } else if (before->value("key", "") == key) {
    why.text = "its stored artifact was missing or corrupt";
  } else if (before->value("version", def.version) != def.version) {
    why.text = "stage version changed (v" + std::to_string(before->value("version", 0)) + " -> v" +
               std::to_string(def.version) + ")";
  } else if (const nlohmann::json files_before = before->value("files", nlohmann::json::object());
             files_before.is_object() && files_before != files) {
    why.text = "files changed: " + ChangedFiles(files_before, files);
  } else {
    why.text = "an input changed";
  }
  return why;
}

}  // namespace

void ExportReport(const Artifact& report, const std::string& target_dir,
                  const nlohmann::json& stage_records, const std::string& comparison_html,
                  const nlohmann::json& run_record) {
  const fs::path target(target_dir);
  const fs::path temporary = TemporaryPathFor(target.string());
  const fs::path old = TemporaryPathFor(target.string());
  TemporaryGuard remove_temporary(temporary.string());
  TemporaryGuard remove_old(old.string());
  fs::create_directories(temporary);
  const std::string prefix = "files/";
  for (const auto& [name, array] : report.arrays()) {
    if (name.rfind(prefix, 0) != 0) continue;
    const fs::path relative = fs::path(name.substr(prefix.size())).lexically_normal();
    if (relative.empty() || relative.is_absolute() || *relative.begin() == "..") {
      throw InputError(report.source(), "report artifact names a file outside the report: " +
                                            Excerpt(name));
    }
    const auto bytes = report.GetBytes(name);
    std::string content(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    if (relative == "index.html" && !comparison_html.empty()) {
      // Which run came before depends on the workdir, not on the report's
      // inputs, so the section is added here and not kept in the artifact.
      const std::string heading_end = "</h1>\n";
      const std::size_t at = content.find(heading_end);
      const std::size_t insert =
          at != std::string::npos ? at + heading_end.size() : content.rfind("</body>");
      if (insert != std::string::npos) content.insert(insert, comparison_html);
    }
    if (relative == "index.html" && !run_record.empty()) content = WithRunFacts(content, run_record);
    fs::create_directories((temporary / relative).parent_path());
    WriteOutputFile((temporary / relative).string(), content);
  }
  nlohmann::json summary = report.meta().value("summary_json", nlohmann::json::object());
  nlohmann::json stages = nlohmann::json::object();
  for (const auto& s : stage_records) {
    stages[s.at("name").get<std::string>()] = {{"key", s.value("key", "")},
                                               {"reused", s.value("reused", false)},
                                               {"seconds", s.value("seconds", 0.0)}};
  }
  summary["stages"] = stages;
  WriteOutputFile((temporary / "summary.json").string(), summary.dump(2) + "\n");
  if (fs::exists(fs::symlink_status(target))) fs::rename(target, old);
  fs::rename(temporary, target);
  remove_temporary.Release();
}

namespace {

// Every stage, or those `until` (a stage or a group) needs.
std::vector<std::string> SelectStages(const StageGraph& graph, const std::string& until) {
  if (!until.empty()) return graph.UpstreamOfTarget(until);  // throws with a suggestion
  std::vector<std::string> selected;
  for (const auto& s : graph.stages()) selected.push_back(s.name);
  return selected;
}

// The dataset's absolute path when a selected stage reads it ("" when none
// does); throws InputError when it names nothing.
std::string DatasetDirOf(const StageGraph& graph, const std::vector<std::string>& selected,
                         const std::string& dataset) {
  bool needs_dataset = false;
  for (const auto& name : selected) needs_dataset |= graph.Get(name).reads_dataset;
  if (!needs_dataset) return "";
  const std::string dataset_dir = fs::absolute(dataset).lexically_normal().string();
  std::error_code ec;
  // A session file (an HDF5 file, a bag) is a dataset of its own.
  if (!fs::is_directory(dataset_dir, ec) && !fs::is_regular_file(dataset_dir, ec)) {
    throw InputError(dataset, "no such dataset folder (expected a folder with dataset.yaml or "
                              "session logs, or a session file)");
  }
  return dataset_dir;
}

// Runs `process` on each selected stage once all its inputs are done, at
// most `jobs` stages at a time, as TBB tasks (a stage's own parallel loops
// share the same workers). After a failure no further stage starts; the
// first failure and its stage are returned.
void ScheduleStages(const std::vector<std::string>& selected,
                    const std::map<std::string, std::unique_ptr<StageState>>& states, int jobs,
                    const std::function<void(StageState&)>& process, std::exception_ptr* failure,
                    std::string* failed_stage) {
  std::mutex mutex;
  int running = 0;
  tbb::task_group group;
  std::function<void()> start_ready;  // under `mutex`
  start_ready = [&] {
    for (const auto& name : selected) {
      if (*failure || running >= jobs) return;
      StageState& s = *states.at(name);
      if (s.started) continue;
      bool ready = true;
      for (const auto& input : s.def->inputs) ready &= states.at(input)->done;
      if (!ready) continue;
      s.started = true;
      ++running;
      group.run([&, stage = &s] {
        std::exception_ptr error;
        // Isolated, so that a stage waiting in its own parallel loop does not
        // pick up another stage's task on its stack.
        tbb::this_task_arena::isolate([&] {
          try {
            process(*stage);
          } catch (...) {
            error = std::current_exception();
          }
        });
        std::lock_guard<std::mutex> lock(mutex);
        --running;
        if (error && !*failure) {
          *failure = error;
          *failed_stage = stage->def->name;
        }
        stage->done = !error;
        start_ready();
      });
    }
  };
  {
    std::lock_guard<std::mutex> lock(mutex);
    start_ready();
  }
  group.wait();
}

// The stage's output, its header saying where it came from.
Artifact RunStage(const StageDef& def, const StageInputs& inputs, const nlohmann::json& params,
                  const std::vector<std::string>& input_hashes, const nlohmann::json& files,
                  Reporter& reporter) {
  Artifact output = def.run(inputs, params, reporter);
  if (InterruptRequested()) throw Cancelled();
  if (output.type() != def.output_type) {
    throw std::logic_error("stage " + def.name + " returned a '" + output.type() +
                           "' artifact, declared '" + def.output_type + "'");
  }
  output.header().stage = def.name;
  output.header().stage_version = def.version;
  output.header().params = params;
  output.header().inputs = input_hashes;
  output.header().files = files;
  return output;
}

std::string ErrorText(const std::exception_ptr& failure) {
  try {
    std::rethrow_exception(failure);
  } catch (const std::exception& e) {
    return e.what();
  } catch (...) {
    return "unknown error";
  }
}

// When a run started, by the wall clock (its id and record) and by the
// steady and CPU clocks (its seconds).
struct RunStart {
  std::string run_id = RunId();
  std::string started = IsoTimestamp();
  std::chrono::steady_clock::time_point steady = std::chrono::steady_clock::now();
  double cpu_seconds = ProcessCpuSeconds();
};

// What the stages of one run share: the graph and its parameters, the
// store, the previous run's record, and each selected stage's state. Each
// stage either reuses its stored artifact or computes and stores it.
class StageRunner {
 public:
  StageRunner(const StageGraph& graph, const nlohmann::json& resolved, const RunRequest& request,
              Store& store, const std::optional<nlohmann::json>& previous, std::string dataset_dir,
              const std::vector<std::string>& selected, RunObserver& observer,
              std::mutex& observer_mutex)
      : graph_(graph),
        resolved_(resolved),
        request_(request),
        store_(store),
        previous_(previous),
        dataset_dir_(std::move(dataset_dir)),
        observer_(observer),
        observer_mutex_(observer_mutex) {
    for (const auto& name : selected) {
      states_[name] = std::make_unique<StageState>();
      states_[name]->def = &graph.Get(name);
    }
  }

  const std::map<std::string, std::unique_ptr<StageState>>& states() const { return states_; }

  // Fills the stage's key and record, from the store or by running it.
  void Process(StageState& state) {
    const StageDef& def = *state.def;
    const nlohmann::json params = StageParams(def, resolved_);
    std::vector<std::string> input_hashes;
    StageFileContext file_context;
    file_context.dataset_dir = dataset_dir_;
    file_context.params = params;
    file_context.allow_read = request_.allow_read;
    for (const auto& input : def.inputs) {
      input_hashes.push_back(states_.at(input)->content_hash);
      file_context.input_meta.push_back(states_.at(input)->meta);
    }
    const nlohmann::json files = StageFiles(def, file_context);
    state.key = CacheKey(def, params, input_hashes, files);
    nlohmann::json record = {{"name", def.name},
                             {"type", def.output_type},
                             {"version", def.version},
                             {"key", state.key},
                             {"params", params},
                             {"inputs", input_hashes},
                             {"files", files}};
    std::string problem;
    if (auto stored = store_.Load(def.output_type, state.key, &problem)) {
      Reuse(state, std::move(*stored), record);
    } else {
      Compute(state, params, input_hashes, files, problem, record);
    }
    record["content_hash"] = state.content_hash;
    state.record = record;
    std::lock_guard<std::mutex> guard(observer_mutex_);
    observer_.StageFinished(record);
  }

  // A stage's artifact, loaded from the store the first time it is asked for.
  std::shared_ptr<const Artifact> ArtifactOf(const std::string& name) {
    StageState& s = *states_.at(name);
    std::lock_guard<std::mutex> guard(s.load_mutex);
    if (!s.artifact) {
      s.artifact = std::make_shared<const Artifact>(store_.Get(s.def->output_type, s.key));
    }
    return s.artifact;
  }

 private:
  void Say(const std::string& text) {
    std::lock_guard<std::mutex> lock(observer_mutex_);
    observer_.Message(text);
  }

  static void Reuse(StageState& state, Artifact stored, nlohmann::json& record) {
    state.content_hash = stored.header().content_hash;
    state.meta = stored.meta();
    record["computed"] = false;
    record["reused"] = true;
    record["seconds"] = 0.0;
    record["cpu_seconds"] = 0.0;
    record["reason"] = "up to date";
    record["param_diff"] = nlohmann::json::array();
    record["summary"] = SummaryOf(stored.meta());
    std::lock_guard<std::mutex> guard(state.load_mutex);
    state.artifact = std::make_shared<const Artifact>(std::move(stored));
  }

  void Compute(StageState& state, const nlohmann::json& params,
               const std::vector<std::string>& input_hashes, const nlohmann::json& files,
               const std::string& problem, nlohmann::json& record) {
    const StageDef& def = *state.def;
    if (!problem.empty()) Say("warning: " + problem);
    const StaleReason why = WhyStale(graph_, def, previous_, resolved_, state.key, files);
    const std::string reason = problem.empty() ? why.text : "recomputed: " + problem;
    record["reason"] = reason;
    record["param_diff"] = why.param_diff;
    {
      std::lock_guard<std::mutex> guard(observer_mutex_);
      observer_.StageStarted(def.name, reason);
    }
    StageInputs inputs;
    inputs.dataset_dir = dataset_dir_;
    inputs.allow_read = request_.allow_read;
    std::vector<std::shared_ptr<const Artifact>> held;
    for (const auto& input : def.inputs) {
      held.push_back(ArtifactOf(input));
      inputs.artifacts.push_back(held.back().get());
    }
    StageReporter reporter(def.name, observer_, observer_mutex_);
    const auto t0 = std::chrono::steady_clock::now();
    const double cpu0 = ProcessCpuSeconds();
    Artifact output = RunStage(def, inputs, params, input_hashes, files, reporter);
    store_.Put(def.output_type, state.key, output);
    state.content_hash = output.header().content_hash;
    state.meta = output.meta();
    record["computed"] = true;
    record["reused"] = false;
    record["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    // The process's CPU time over the stage: with stages running side by
    // side (--jobs) it includes theirs too.
    record["cpu_seconds"] = ProcessCpuSeconds() - cpu0;
    record["summary"] = SummaryOf(output.meta());
    record["warnings"] = reporter.warnings();
    std::lock_guard<std::mutex> guard(state.load_mutex);
    state.artifact = std::make_shared<const Artifact>(std::move(output));
  }

  const StageGraph& graph_;
  const nlohmann::json& resolved_;
  const RunRequest& request_;
  Store& store_;
  const std::optional<nlohmann::json>& previous_;
  const std::string dataset_dir_;
  RunObserver& observer_;
  std::mutex& observer_mutex_;
  std::map<std::string, std::unique_ptr<StageState>> states_;
};

// The run record (<workdir>/runs/<run_id>.json) without its failure.
nlohmann::json RunRecord(const RunStart& start, const RunRequest& request,
                         const std::string& dataset_dir, const nlohmann::json& resolved,
                         const nlohmann::json& stage_records, bool failed) {
  return {{"run_id", start.run_id},
          {"status", failed ? "failed" : "ok"},
          {"started", start.started},
          {"finished", IsoTimestamp()},
          {"seconds",
           std::chrono::duration<double>(std::chrono::steady_clock::now() - start.steady).count()},
          {"cpu_seconds", ProcessCpuSeconds() - start.cpu_seconds},
          {"demoplan_version", DemoplanVersion()},
          {"dataset", dataset_dir},
          {"workdir", fs::absolute(request.workdir).lexically_normal().string()},
          {"until", request.until},
          {"jobs", request.jobs},
          {"params", resolved},
          {"set", request.params.sets},
          {"stages", stage_records}};
}

// <workdir>/report/ from the report stage's artifact and the run's record
// (its stages, its parameters), compared with the last earlier run that
// wrote a report.
void ExportRunReport(const Store& store, const RunRequest& request, const Artifact& report,
                     const nlohmann::json& record) {
  std::optional<RunSnapshot> previous;
  if (const auto id = PreviousRunWithReport(store, record.at("run_id").get<std::string>())) {
    previous = LoadRun(store, *id);
  }
  ExportReport(report, (fs::path(request.workdir) / "report").string(), record.at("stages"),
               ComparisonHtml(previous, record.at("params"),
                              report.meta().value("summary_json", nlohmann::json::object())),
               record);
}

}  // namespace

RunResult RunPipeline(const StageGraph& templated, const RunRequest& request, RunObserver& observer) {
  if (request.jobs < 1) throw InputError("--jobs", std::to_string(request.jobs) + ": must be >= 1");
  const nlohmann::json resolved = ResolveParams(templated, request.params);
  const StageGraph graph = templated.Bind(resolved);
  const std::vector<std::string> selected = SelectStages(graph, request.until);

  std::mutex observer_mutex;
  auto say = [&](const std::string& text) {
    std::lock_guard<std::mutex> lock(observer_mutex);
    observer.Message(text);
  };
  WorkdirLock lock(request.workdir, request.lock_wait_s, say);
  // Holding the lock, every temporary file in the workdir is one that a
  // killed run left.
  if (const int stale = RemoveStaleTemporaries(request.workdir); stale > 0) {
    say("warning: removed " + std::to_string(stale) + " temporary file" + (stale == 1 ? "" : "s") +
        " that an interrupted run left");
  }
  Store store(request.workdir);
  const std::optional<nlohmann::json> previous = store.LatestRunRecord();
  const std::string dataset_dir = DatasetDirOf(graph, selected, request.dataset_dir);

  const RunStart start;
  StageRunner runner(graph, resolved, request, store, previous, dataset_dir, selected, observer,
                     observer_mutex);
  std::exception_ptr failure;
  std::string failed_stage;
  ScheduleStages(
      selected, runner.states(), request.jobs, [&](StageState& s) { runner.Process(s); },
      &failure, &failed_stage);

  nlohmann::json stage_records = nlohmann::json::array();
  for (const auto& name : selected) {
    const nlohmann::json& stage_record = runner.states().at(name)->record;
    if (!stage_record.is_null()) stage_records.push_back(stage_record);
  }
  nlohmann::json record =
      RunRecord(start, request, dataset_dir, resolved, stage_records, failure != nullptr);
  if (failure) {
    record["failed_stage"] = failed_stage;
    record["error"] = ErrorText(failure);
    store.WriteRunRecord(start.run_id, record);
    std::rethrow_exception(failure);
  }
  if (runner.states().count("report")) {
    ExportRunReport(store, request, *runner.ArtifactOf("report"), record);
  }
  store.WriteRunRecord(start.run_id, record);
  return {start.run_id, record};
}

nlohmann::json PipelineStatus(const StageGraph& templated, const RunRequest& request) {
  const nlohmann::json resolved = ResolveParams(templated, request.params);
  const StageGraph graph = templated.Bind(resolved);
  Store store(request.workdir);
  const auto previous = store.LatestRunRecord();
  std::error_code ec;
  const std::string dataset_dir = fs::absolute(request.dataset_dir).lexically_normal().string();
  const bool dataset_known = fs::is_directory(dataset_dir, ec) || fs::is_regular_file(dataset_dir, ec);
  std::map<std::string, std::string> hashes;     // stage -> content hash, when up to date
  std::map<std::string, nlohmann::json> metas;  // stage -> meta, when up to date
  nlohmann::json stages = nlohmann::json::array();
  bool all_fresh = true;
  for (const auto& def : graph.stages()) {
    nlohmann::json entry = {{"name", def.name}, {"type", def.output_type}};
    std::string blocked;
    for (const auto& input : def.inputs) {
      if (!hashes.count(input)) blocked = input;
    }
    if (def.reads_dataset && !dataset_known) {
      entry["state"] = "stale";
      entry["reason"] = "dataset folder " + request.dataset_dir + " not found";
    } else if (!blocked.empty()) {
      entry["state"] = "stale";
      entry["reason"] = "upstream stage " + blocked + " is stale";
    } else {
      const nlohmann::json params = StageParams(def, resolved);
      std::vector<std::string> input_hashes;
      StageFileContext file_context;
      file_context.dataset_dir = dataset_dir;
      file_context.params = params;
      file_context.allow_read = request.allow_read;
      for (const auto& input : def.inputs) {
        input_hashes.push_back(hashes.at(input));
        file_context.input_meta.push_back(metas.at(input));
      }
      nlohmann::json files;
      std::string unreadable;
      try {
        files = StageFiles(def, file_context);
      } catch (const InputError& e) {
        unreadable = e.what();
      }
      std::string problem;
      std::optional<Artifact> stored;
      if (unreadable.empty()) {
        const std::string key = CacheKey(def, params, input_hashes, files);
        entry["key"] = key;
        stored = store.Load(def.output_type, key, &problem);
      }
      if (stored) {
        entry["state"] = "up to date";
        hashes[def.name] = stored->header().content_hash;
        metas[def.name] = stored->meta();
      } else {
        entry["state"] = "stale";
        const std::string reason = unreadable.empty() ? problem : unreadable;
        entry["reason"] =
            reason.empty() ? WhyStale(graph, def, previous, resolved, entry.value("key", ""), files).text
                           : reason;
      }
    }
    all_fresh &= entry["state"] == "up to date";
    stages.push_back(entry);
  }
  return {{"workdir", request.workdir},
          {"dataset", request.dataset_dir},
          {"up_to_date", all_fresh},
          {"last_run", previous ? previous->value("run_id", "") : ""},
          {"stages", stages}};
}

}  // namespace demoplan
