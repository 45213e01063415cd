#include "pipeline/stages.h"
#include "schemas/embedding.h"
#include "schemas/trajectories.h"
#include "stages/lift/lift.h"

namespace demoplan {

StageDef LiftStage() {
  return MakeStage<LiftOptions>(
      "lift", kLiftStageVersion, {"embed", "denoise"}, LiftMapData::kType, LiftParams(),
      [](const StageInputs& in, const LiftOptions& options, Reporter& reporter) {
        const Embeddings embeddings = Embeddings::FromArtifact(in.at(0));
        const Trajectories trajectories = Trajectories::FromArtifact(in.at(1));
        return BuildLiftMap(embeddings, trajectories, options, reporter).ToArtifact();
      },
      "Delaunay triangulation of the planning space; lift and project maps");
}

}  // namespace demoplan
