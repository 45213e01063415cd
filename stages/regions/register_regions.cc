#include "common/error.h"
#include "pipeline/stages.h"
#include "schemas/embedding.h"
#include "schemas/safeset.h"
#include "stages/regions/regions.h"

namespace demoplan {

StageDef RegionsStage() {
  // Inputs: safeset, the planning embedding. The safe set carries the
  // embedded demonstrations the goal is built from; the embedding is read to
  // check that the planning space is the one asked for.
  return MakeStage<RegionsOptions>(
      "regions", kRegionsStageVersion, {"safeset", kPlanningEmbeddingInput}, Regions::kType, RegionsParams(),
      [](const StageInputs& in, const RegionsOptions& options, Reporter& reporter) {
        const SafeSet safe_set = SafeSet::FromArtifact(in.at(0));
        const Embeddings embeddings = Embeddings::FromArtifact(in.at(1));
        embeddings.Method(options.embedding);
        if (safe_set.embedding != options.embedding) {
          throw InputError("planning.embedding",
                           "the safe set was computed on the '" + safe_set.embedding +
                               "' embedding, not '" + options.embedding + "'");
        }
        return DecomposeRegions(safe_set, options, reporter).ToArtifact();
      },
      "region decomposition for sequential composition: a frontier swept back from the goal "
      "through the safe area, one control law per region");
}

}  // namespace demoplan
