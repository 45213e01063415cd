#include "pipeline/stage_graph.h"
#include "pipeline/stages.h"

namespace demoplan {

StageGraph DefaultStageGraph() {
  // One line per stage in stages/CMakeLists.txt; the graph orders them by
  // their inputs.
  std::vector<StageDef> stages;
#define DEMOPLAN_STAGE(function) stages.push_back(function());
#include "pipeline/stage_list.h"
#undef DEMOPLAN_STAGE
  return StageGraph(std::move(stages));
}

}  // namespace demoplan
