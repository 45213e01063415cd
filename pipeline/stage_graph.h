#ifndef DEMOPLAN_PIPELINE_STAGE_GRAPH_H_
#define DEMOPLAN_PIPELINE_STAGE_GRAPH_H_

#include <map>
#include <string>
#include <vector>

#include "pipeline/stage.h"

namespace demoplan {

// The stages and how they are wired. Checks on construction that every
// input names a known stage, that there is no cycle, and that a parameter
// declared by several stages (planning.embedding) is declared alike.
class StageGraph {
 public:
  explicit StageGraph(std::vector<StageDef> stages);

  const std::vector<StageDef>& stages() const { return stages_; }  // topological order
  const StageDef& Get(const std::string& name) const;             // throws InputError
  bool Has(const std::string& name) const { return index_.count(name) > 0; }
  // `name` and every stage it depends on, in topological order.
  std::vector<std::string> Upstream(const std::string& name) const;
  // What `--until target` runs: Upstream of a stage, or of every stage of a
  // group ("neighbours": neighbours.isomap and neighbours.stisomap). Throws
  // InputError for a name that is neither.
  std::vector<std::string> UpstreamOfTarget(const std::string& target) const;
  // Every stage that depends on `name` (not including it).
  std::vector<std::string> Downstream(const std::string& name) const;
  // Every declared parameter, by full name.
  const std::map<std::string, ParamDecl>& params() const { return params_; }
  // The graph with every templated input ("embed.{planning.embedding}")
  // replaced by the stage its resolved parameter names. Before binding,
  // Upstream and Downstream follow every stage a template can name.
  StageGraph Bind(const nlohmann::json& resolved) const;
  bool bound() const { return bound_; }

 private:
  std::vector<StageDef> stages_;
  std::map<std::string, std::size_t> index_;
  std::map<std::string, ParamDecl> params_;
  bool bound_ = true;
};

// The parameter a templated input names ("planning.embedding" of
// "embed.{planning.embedding}"), or "" for a plain input.
std::string InputTemplateParam(const std::string& input);
// A templated input with its parameter replaced by `value`.
std::string BindInput(const std::string& input, const std::string& value);

// demoplan's own pipeline: ingest, denoise, neighbours.isomap,
// neighbours.stisomap, embed.svd, embed.isomap, embed.stisomap, residual,
// assess, lift, safeset, regions, plan, report. The planning stages read the
// embedding that planning.embedding names, and assess the one that
// assess.embedding names.
StageGraph DefaultStageGraph();

}  // namespace demoplan

#endif  // DEMOPLAN_PIPELINE_STAGE_GRAPH_H_
