#include "pipeline/stage_graph.h"
#include "pipeline/stages.h"

namespace demoplan {

StageGraph DefaultStageGraph() {
  std::vector<StageDef> stages;
  // One line per stage; the graph orders them by their inputs.
  stages.push_back(IngestStage());
  stages.push_back(DenoiseStage());
  stages.push_back(NeighboursIsomapStage());
  stages.push_back(NeighboursStisomapStage());
  stages.push_back(EmbedSvdStage());
  stages.push_back(EmbedIsomapStage());
  stages.push_back(EmbedStisomapStage());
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
