#ifndef DEMOPLAN_PIPELINE_STAGE_H_
#define DEMOPLAN_PIPELINE_STAGE_H_

#include <functional>
#include <string>
#include <type_traits>
#include <vector>

#include <nlohmann/json.hpp>

#include "schemas/artifact.h"
#include "schemas/error.h"
#include "schemas/params.h"
#include "schemas/reporter.h"

namespace demoplan {

// What the driver hands a stage: its input artifacts, in the order the
// stage declared them, and the dataset folder (for stages that read it).
struct StageInputs {
  std::vector<const Artifact*> artifacts;
  std::string dataset_dir;

  const Artifact& at(std::size_t i) const { return *artifacts.at(i); }
};

// A node of the stage graph, declared once: name, version, which stages it
// reads, the artifact type it writes, its parameters, and its function.
struct StageDef {
  std::string name;
  // Bump when the stage's output for the same inputs changes: it is part of
  // the cache key.
  int version = 1;
  std::vector<std::string> inputs;  // names of upstream stages
  std::string output_type;          // artifact type written
  bool reads_dataset = false;       // the dataset's files are an input
  std::vector<ParamDecl> params;
  std::string description;
  std::function<Artifact(const StageInputs&, const nlohmann::json& params, Reporter&)> run;
};

namespace internal {
template <class Options>
concept HasCheck = requires(const Options& o, std::string* e) {
  { o.Check(e) } -> std::convertible_to<bool>;
};
}  // namespace internal

// Binds a stage's ParamTable and its typed run function into a StageDef:
//
//   MakeStage<DenoiseOptions>("denoise", kDenoiseVersion, {"ingest"},
//       "trajectories", DenoiseParams(),
//       [](const StageInputs& in, const DenoiseOptions& o, Reporter& r) {
//         return Denoise(Trajectories::FromArtifact(in.at(0)), o, r).ToArtifact();
//       });
//
// The Options' own Check(std::string*) runs before the stage, and a failure
// is an InputError naming the stage's parameters.
template <class Options, class Fn>
StageDef MakeStage(std::string name, int version, std::vector<std::string> inputs,
                   std::string output_type, const ParamTable<Options>& table, Fn fn,
                   std::string description = "") {
  StageDef def;
  def.name = std::move(name);
  def.version = version;
  def.inputs = std::move(inputs);
  def.output_type = std::move(output_type);
  def.params = table.Decls();
  def.description = std::move(description);
  def.run = [&table, fn, stage = def.name](const StageInputs& in, const nlohmann::json& params,
                                            Reporter& reporter) -> Artifact {
    Options options = table.Parse(params);
    if constexpr (internal::HasCheck<Options>) {
      std::string error;
      if (!options.Check(&error)) throw InputError(stage + " parameters", error);
    }
    return fn(in, options, reporter);
  };
  return def;
}

}  // namespace demoplan

#endif  // DEMOPLAN_PIPELINE_STAGE_H_
