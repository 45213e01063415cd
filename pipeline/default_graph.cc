#include "pipeline/stage_graph.h"
#include "pipeline/stages.h"

namespace demoplan {

StageGraph DefaultStageGraph() {
  std::vector<StageDef> stages;
  // One line per stage; the graph orders them by their inputs.
  stages.push_back(IngestStage());
  stages.push_back(DenoiseStage());
  stages.push_back(NeighboursStage());
  stages.push_back(EmbedStage());
  stages.push_back(LiftStage());
  stages.push_back(SafesetStage());
  stages.push_back(RegionsStage());
  stages.push_back(PlanStage());
  stages.push_back(ResidualStage());
  stages.push_back(AssessStage());
  stages.push_back(ReportStage());
  return StageGraph(std::move(stages));
}

}  // namespace demoplan
