#include "pipeline/stages.h"
#include "schemas/embedding.h"
#include "schemas/trajectories.h"
#include "stages/lift/lift.h"

namespace demoplan {

StageDef LiftStage() {
  // Inputs: the planning embedding, denoise (the embedded samples) and
  // ingest (every logged sample, so that any of them is a valid start: the
  // start tolerance is measured on them).
  return MakeStage<LiftOptions>(
      "lift", kLiftStageVersion, {kPlanningEmbeddingInput, "denoise", "ingest"}, LiftMapData::kType,
      LiftParams(),
      [](const StageInputs& in, const LiftOptions& options, Reporter& reporter) {
        const Embeddings embeddings = Embeddings::FromArtifact(in.at(0));
        const Trajectories trajectories = Trajectories::FromArtifact(in.at(1));
        const Trajectories logged = Trajectories::FromArtifact(in.at(2));
        return BuildLiftMap(embeddings, trajectories, &logged, options, reporter).ToArtifact();
      },
      "Delaunay triangulation of the planning space, every session's embedded path, and the "
      "branch lift and the projection by known correspondence");
}

}  // namespace demoplan
