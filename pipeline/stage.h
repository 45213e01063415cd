#ifndef DEMOPLAN_PIPELINE_STAGE_H_
#define DEMOPLAN_PIPELINE_STAGE_H_

#include <functional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/error.h"
#include "common/params.h"
#include "common/reporter.h"
#include "schemas/artifact.h"

namespace demoplan {

// What the driver hands a stage: its input artifacts, in the order the
// stage declared them, and the dataset folder (for stages that read it).
struct StageInputs {
  std::vector<const Artifact*> artifacts;
  std::string dataset_dir;
  // Folders the user allowed reading from besides the dataset's own
  // (`--allow-read`): where a robot model outside the dataset may live.
  std::vector<std::string> allow_read;

  const Artifact& at(std::size_t i) const { return *artifacts.at(i); }
};

// What a stage's `files` function is told to list the files it will read.
struct StageFileContext {
  std::string dataset_dir;
  nlohmann::json params;                 // the stage's own, resolved
  std::vector<nlohmann::json> input_meta;  // each input artifact's meta
  std::vector<std::string> allow_read;
};

// A node of the stage graph, declared once: name, version, which stages it
// reads, the artifact type it writes, its parameters, and its function.
struct StageDef {
  std::string name;
  // Bump when the stage's output for the same inputs changes: it is part of
  // the cache key.
  int version = 1;
  // Names of upstream stages. An input may name its stage through one of
  // the stage's own choice parameters, as "embed.{planning.embedding}": the
  // driver reads the stage that the parameter's value names, and only that
  // one (DVC's templated dependencies, Snakemake's input functions).
  std::vector<std::string> inputs;
  std::string output_type;          // artifact type written
  bool reads_dataset = false;       // the dataset's files are an input
  // The files outside the store that a run of the stage reads, resolved
  // and checked (throwing InputError for one it may not read). Each one's
  // contents are hashed into the cache key. Unset for a stage that
  // reads_dataset: every file in the dataset folder.
  std::function<std::vector<std::string>(const StageFileContext&)> files;
  std::vector<ParamDecl> params;
  // Whether the stage reads a declared parameter given the values of all of
  // them (the ST-Isomap graph reads neighbours.k only with spatial edges).
  // A parameter it does not read is left out of its parameters, its cache
  // key and its header, so changing it re-runs nothing here. Unset: it
  // reads every one.
  std::function<bool(const std::string& name, const nlohmann::json& params)> reads_param;
  std::string description;
  // More on what the stage computes (its formulas), printed after its
  // parameters by `demoplan params STAGE`; "" when none.
  std::string reference;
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
    if constexpr (std::is_invocable_v<Fn, const StageInputs&, const Options&,
                                      const nlohmann::json&, Reporter&>) {
      return fn(in, options, params, reporter);  // reads parameters of other groups too
    } else {
      return fn(in, options, reporter);
    }
  };
  return def;
}

// Narrows a stage made from a whole ParamTable to the parameters it reads
// (`names`, in the table's order); the others keep their defaults in its
// Options and stay out of its key.
inline void KeepParams(StageDef* def, const std::vector<std::string>& names) {
  std::vector<ParamDecl> kept;
  for (const auto& p : def->params) {
    for (const auto& n : names) {
      if (p.name == n) kept.push_back(p);
    }
  }
  if (kept.size() != names.size()) {
    throw std::logic_error("stage " + def->name + ": KeepParams names an undeclared parameter");
  }
  def->params = std::move(kept);
}

}  // namespace demoplan

#endif  // DEMOPLAN_PIPELINE_STAGE_H_
