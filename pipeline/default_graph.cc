#include "pipeline/stage_graph.h"
#include "pipeline/stages.h"

namespace demoplan {

StageGraph DefaultStageGraph() {
  std::vector<StageDef> stages;
  // One line per stage; the graph orders them by their inputs.
  stages.push_back(IngestStage());
  stages.push_back(DenoiseStage());
  stages.push_back(NeighboursStage());
  return StageGraph(std::move(stages));
}

}  // namespace demoplan
