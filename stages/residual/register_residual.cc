#include "pipeline/stages.h"
#include "schemas/embedding.h"
#include "schemas/graph.h"
#include "schemas/residual.h"
#include "schemas/trajectories.h"
#include "stages/residual/residual.h"

namespace demoplan {

StageDef ResidualStage() {
  return MakeStage<ResidualOptions>(
      "residual", kResidualStageVersion,
      {"embed.svd", "embed.isomap", "embed.stisomap", "neighbours.isomap", "neighbours.stisomap",
       "denoise"},
      Residuals::kType, ResidualParams(),
      [](const StageInputs& in, const ResidualOptions& options, Reporter& reporter) {
        const Embeddings embeddings = Embeddings::FromArtifacts({&in.at(0), &in.at(1), &in.at(2)});
        const Graphs graphs = Graphs::FromArtifacts({&in.at(3), &in.at(4)});
        const Trajectories trajectories = Trajectories::FromArtifact(in.at(5));
        return RunResidual(trajectories, graphs, embeddings, options, reporter).ToArtifact();
      },
      "residual variance per method and dimension, overall and per skill label; "
      "intrinsic-dimension elbow");
}

}  // namespace demoplan
