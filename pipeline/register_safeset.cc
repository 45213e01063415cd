#include "pipeline/stages.h"
#include "schemas/embedding.h"
#include "schemas/liftmap.h"
#include "schemas/trajectories.h"
#include "stages/lift/lift.h"
#include "stages/safeset/safeset.h"

namespace demoplan {

StageDef SafesetStage() {
  return MakeStage<SafeSetOptions>(
      "safeset", kSafeSetStageVersion, {"embed", "lift", "denoise"}, SafeSet::kType,
      SafeSetParams(),
      [](const StageInputs& in, const SafeSetOptions& options, Reporter& reporter) {
        const Embeddings embeddings = Embeddings::FromArtifact(in.at(0));
        const LiftMap lift = LiftMap::FromArtifact(in.at(1));
        const Trajectories trajectories = Trajectories::FromArtifact(in.at(2));
        return ComputeSafeSet(embeddings, lift, trajectories, options, reporter).ToArtifact();
      },
      "which cells of the planning space are safe: the robot's swept workspace checked on "
      "lifted configurations, or balls around the demonstrations");
}

}  // namespace demoplan
