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
  // Every stage that depends on `name` (not including it).
  std::vector<std::string> Downstream(const std::string& name) const;
  // Every declared parameter, by full name.
  const std::map<std::string, ParamDecl>& params() const { return params_; }

 private:
  std::vector<StageDef> stages_;
  std::map<std::string, std::size_t> index_;
  std::map<std::string, ParamDecl> params_;
};

// demoplan's own pipeline: ingest, denoise, neighbours, embed, residual,
// assess, lift, safeset, regions, plan, report.
StageGraph DefaultStageGraph();

}  // namespace demoplan

#endif  // DEMOPLAN_PIPELINE_STAGE_GRAPH_H_
