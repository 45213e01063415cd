#include "pipeline/stages.h"
#include "schemas/embedding.h"
#include "schemas/graph.h"
#include "schemas/trajectories.h"
#include "stages/embed/embed.h"

namespace demoplan {

StageDef EmbedStage() {
  return MakeStage<EmbedOptions>(
      "embed", kEmbedStageVersion, {"denoise", "neighbours"}, Embeddings::kType, EmbedParams(),
      [](const StageInputs& in, const EmbedOptions& options, Reporter& reporter) {
        const Trajectories trajectories = Trajectories::FromArtifact(in.at(0));
        const Graphs graphs = Graphs::FromArtifact(in.at(1));
        return RunEmbed(trajectories, graphs, options, reporter).ToArtifact();
      },
      "SVD of the samples; Isomap and ST-Isomap: geodesic distances through their graphs and "
      "classical or landmark MDS");
}

}  // namespace demoplan
