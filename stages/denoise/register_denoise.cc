#include "pipeline/stages.h"
#include "schemas/trajectories.h"
#include "stages/denoise/denoise.h"

namespace demoplan {

StageDef DenoiseStage() {
  return MakeStage<DenoiseOptions>(
      "denoise", kDenoiseStageVersion, {"ingest"}, Trajectories::kType, DenoiseParams(),
      [](const StageInputs& in, const DenoiseOptions& options, Reporter& reporter) {
        return Denoise(Trajectories::FromArtifact(in.at(0)), options, reporter).ToArtifact();
      },
      "reject glitches, trim idle heads and tails, resample to a uniform rate, smooth, "
      "drop duplicate samples");
}

}  // namespace demoplan
