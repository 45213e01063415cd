// `demoplan init DIR`: the dataset.yaml ingest would infer for DIR, written
// for editing; and what `run` says about a dataset it infers one for.

#include <filesystem>
#include <iostream>
#include <memory>

#include "common/error.h"
#include "common/file_io.h"
#include "pipeline/cli.h"
#include "pipeline/cli_common.h"
#include "pipeline/driver.h"
#include "pipeline/log.h"
#include "pipeline/stage_graph.h"
#include "stages/ingest/ingest.h"

namespace demoplan {

namespace fs = std::filesystem;

namespace {

std::string Inferred(const std::string& dataset, const ParamSources& params) {
  const nlohmann::json resolved = ResolveParams(DefaultStageGraph(), params);
  return InferredManifestYaml(dataset, IngestParams().Parse(resolved));
}

}  // namespace

void ShowInferredManifest(const RunRequest& request) {
  if (HasManifest(request.dataset_dir)) return;
  std::error_code ec;
  if (!fs::is_directory(request.dataset_dir, ec) && !fs::is_regular_file(request.dataset_dir, ec)) {
    return;  // the driver names the missing dataset
  }
  const std::string yaml = Inferred(request.dataset_dir, request.params);
  const std::string path = (fs::path(request.workdir) / "dataset.inferred.yaml").string();
  fs::create_directories(request.workdir);
  WriteOutputFile(path, yaml);
  std::string_view shown = yaml;  // the log ends each message with its own newline
  if (!shown.empty() && shown.back() == '\n') shown.remove_suffix(1);
  // A warning: what the run does with the logs rests on these guesses.
  Log().warn("{} has no dataset.yaml; the manifest inferred (written to {}, `demoplan init` "
             "writes it for editing):\n{}",
             request.dataset_dir, path, shown);
}

std::function<int()> SetupInit(CLI::App& app) {
  auto dataset = std::make_shared<std::string>();
  auto params = std::make_shared<ParamSources>();
  auto pattern = std::make_shared<std::string>();
  app.add_option("DIR", *dataset, "a folder of session logs (CSV, HDF5, ROS bags)")->required();
  app.add_option("--demonstrator-pattern", *pattern,
                 "a regular expression whose first group (or match) in a file name is its "
                 "demonstrator; default: one demonstrator per file");
  app.add_option("--set", params->sets, "parameter override STAGE.PARAM=VALUE (ingest.*)");
  return [dataset, params, pattern]() {
    if (!pattern->empty()) params->sets.push_back("ingest.demonstrator_pattern=" + *pattern);
    if (!fs::is_directory(*dataset)) throw InputError(*dataset, "not a folder");
    const fs::path out = fs::path(*dataset) / "dataset.yaml";
    if (fs::exists(out)) {
      throw InputError(out.string(), "exists already; init writes a new manifest only");
    }
    const std::string yaml = Inferred(*dataset, *params);
    WriteOutputFile(out.string(), yaml);
    std::cout << yaml;
    Log().info("wrote {}", out.string());
    return 0;
  };
}

}  // namespace demoplan
