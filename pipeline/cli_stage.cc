// `demoplan stage NAME --in A.h5 ... --out OUT.h5`: one stage outside the
// driver, for external workflow engines. Same function, same artifacts.
#include <algorithm>
#include <filesystem>
#include <iostream>
#include <memory>

#include "common/error.h"
#include "common/file_io.h"
#include "common/interrupt.h"
#include "common/reporter.h"
#include "pipeline/cli.h"
#include "pipeline/cli_common.h"
#include "pipeline/driver.h"
#include "pipeline/log.h"

namespace demoplan {

namespace {

std::string ExpectedInputs(const StageGraph& graph, const StageDef& def) {
  std::string expected;
  for (const auto& i : def.inputs) {
    expected += (expected.empty() ? "" : ", ") + i + "=FILE (" + graph.Get(i).output_type + ")";
  }
  return expected.empty() ? "no inputs" : expected;
}

// `--in ROLE=FILE`, ROLE the upstream stage ("denoise") or, where only one
// input has it, its artifact type ("trajectories"): the stage's inputs in
// its own order, whatever order they were given in. Plain `--in FILE`
// values are taken in `demoplan dag` order.
std::vector<std::string> OrderInputs(const StageGraph& graph, const StageDef& def,
                                     const std::vector<std::string>& given) {
  auto role_of = [&](const std::string& role) -> int {
    int found = -1;
    for (std::size_t i = 0; i < def.inputs.size(); ++i) {
      if (def.inputs[i] == role) return static_cast<int>(i);
    }
    for (std::size_t i = 0; i < def.inputs.size(); ++i) {
      if (graph.Get(def.inputs[i]).output_type != role) continue;
      if (found >= 0) {
        throw InputError("--in " + Excerpt(role) + "=...",
                         "stage " + def.name + " takes more than one " + role +
                             " artifact; name the stage it comes from (" +
                             ExpectedInputs(graph, def) + ")");
      }
      found = static_cast<int>(i);
    }
    return found;
  };
  std::vector<std::string> files(def.inputs.size());
  std::vector<std::string> positional;
  for (const auto& value : given) {
    const std::size_t eq = value.find('=');
    const int role = eq == std::string::npos ? -1 : role_of(value.substr(0, eq));
    if (role < 0) {
      positional.push_back(value);
      continue;
    }
    if (!files[static_cast<std::size_t>(role)].empty()) {
      throw InputError("--in " + Excerpt(value), "input " + def.inputs[static_cast<std::size_t>(role)] +
                                                     " of stage " + def.name + " given twice");
    }
    files[static_cast<std::size_t>(role)] = value.substr(eq + 1);
  }
  const bool named = positional.size() < given.size();
  if (named && !positional.empty()) {
    throw InputError("--in " + Excerpt(positional.front()),
                     "give every input of stage " + def.name + " as ROLE=FILE once one is named (" +
                         ExpectedInputs(graph, def) + ")");
  }
  if (!named) files = positional;
  const bool complete =
      files.size() == def.inputs.size() &&
      std::none_of(files.begin(), files.end(), [](const std::string& f) { return f.empty(); });
  if (!complete) {
    throw InputError("--in", "stage " + def.name + " takes " + std::to_string(def.inputs.size()) +
                                 " inputs: " + ExpectedInputs(graph, def) + "; got " +
                                 std::to_string(given.size()));
  }
  return files;
}

}  // namespace

std::function<int()> SetupStage(CLI::App& app) {
  struct Args {
    std::string name;
    std::vector<std::string> in;
    std::string out;
    std::string dataset;
    std::vector<std::string> allow_read;
    ParamSources params;
  };
  auto args = std::make_shared<Args>();
  app.add_option("NAME", args->name, "the stage")->required();
  app.add_option("--in", args->in,
                 "an input artifact as ROLE=FILE, ROLE the stage it comes from (or its type "
                 "where that is unique); plain FILEs are taken in `demoplan dag` order");
  app.add_option("--out", args->out, "the artifact to write")->required();
  app.add_option("--dataset", args->dataset, "dataset folder, for stages that read one");
  app.add_option("--allow-read", args->allow_read,
                 "a folder the robot model may also be read from (as for `run`)");
  app.add_option("--params", args->params.params_file, "YAML file of parameters");
  app.add_option("--set", args->params.sets, "parameter override STAGE.PARAM=VALUE");
  return [args]() {
    const StageGraph templated = DefaultStageGraph();
    templated.Get(args->name);  // an unknown stage is named before any parameter problem
    const nlohmann::json resolved = ResolveParams(templated, args->params);
    // The inputs a parameter selects (planning.embedding) are those of the
    // parameters given.
    const StageGraph graph = templated.Bind(resolved);
    const StageDef& def = graph.Get(args->name);
    const std::vector<std::string> in_files = OrderInputs(graph, def, args->in);
    const nlohmann::json params = StageParams(def, resolved);
    std::vector<Artifact> loaded;
    std::vector<std::string> hashes;
    for (std::size_t i = 0; i < in_files.size(); ++i) {
      ReadOptions options;
      options.expected_type = graph.Get(def.inputs[i]).output_type;
      loaded.push_back(ReadArtifactFile(in_files[i], options));
      hashes.push_back(loaded.back().header().content_hash);
    }
    StageInputs inputs;
    for (const auto& a : loaded) inputs.artifacts.push_back(&a);
    inputs.allow_read = args->allow_read;
    if (def.reads_dataset || def.files) {
      if (args->dataset.empty()) args->dataset = DefaultDatasetDir();
      inputs.dataset_dir =
          std::filesystem::absolute(args->dataset).lexically_normal().string();
    }
    StageFileContext file_context;
    file_context.dataset_dir = inputs.dataset_dir;
    file_context.params = params;
    file_context.allow_read = args->allow_read;
    for (const auto& a : loaded) file_context.input_meta.push_back(a.meta());
    const nlohmann::json files = StageFiles(def, file_context);
    CheckOutputFile(args->out);
    LogReporter reporter(def.name);
    Artifact output = def.run(inputs, params, reporter);
    if (InterruptRequested()) throw Cancelled();
    output.header().stage = def.name;
    output.header().stage_version = def.version;
    output.header().params = params;
    output.header().inputs = hashes;
    output.header().files = files;
    output.header().key = CacheKey(def, params, hashes, files);
    WriteArtifactFile(output, args->out);
    std::cout << def.name << ": wrote " << args->out << " (" << output.type() << ", key "
              << output.header().key.substr(0, 12) << ", content "
              << output.header().content_hash.substr(0, 12) << ")";
    const std::string summary = output.meta().value("summary", "");
    if (!summary.empty()) std::cout << ": " << summary;
    std::cout << "\n";
    return 0;
  };
}

}  // namespace demoplan
