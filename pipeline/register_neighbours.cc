#include "pipeline/stages.h"
#include "schemas/graph.h"
#include "schemas/trajectories.h"
#include "stages/neighbours/neighbours.h"

namespace demoplan {

StageDef NeighboursStage() {
  return MakeStage<NeighboursOptions>(
      "neighbours", kNeighboursStageVersion, {"denoise"}, Graphs::kType, NeighboursParams(),
      [](const StageInputs& in, const NeighboursOptions& options, Reporter& reporter) {
        return BuildGraphs(Trajectories::FromArtifact(in.at(0)), options, reporter).ToArtifact();
      },
      "spatial k-NN / epsilon graph (isomap) and ST-Isomap graph with spatio-temporal "
      "correspondences (stisomap); connectivity repair");
}

}  // namespace demoplan
