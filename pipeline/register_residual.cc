#include "pipeline/stages.h"
#include "schemas/embedding.h"
#include "schemas/graph.h"
#include "schemas/residual.h"
#include "schemas/trajectories.h"
#include "stages/residual/residual.h"

namespace demoplan {

StageDef ResidualStage() {
  return MakeStage<ResidualOptions>(
      "residual", kResidualStageVersion, {"embed", "neighbours", "denoise"}, Residuals::kType,
      ResidualParams(),
      [](const StageInputs& in, const ResidualOptions& options, Reporter& reporter) {
        const Embeddings embeddings = Embeddings::FromArtifact(in.at(0));
        const Graphs graphs = Graphs::FromArtifact(in.at(1));
        const Trajectories trajectories = Trajectories::FromArtifact(in.at(2));
        return RunResidual(trajectories, graphs, embeddings, options, reporter).ToArtifact();
      },
      "residual variance per method and dimension, overall and per skill label; "
      "intrinsic-dimension elbow");
}

}  // namespace demoplan
