#include "pipeline/stages.h"
#include "schemas/assessment.h"
#include "schemas/embedding.h"
#include "schemas/trajectories.h"
#include "stages/assess/assess.h"

namespace demoplan {

StageDef AssessStage() {
  return MakeStage<AssessOptions>(
      "assess", kAssessStageVersion, {"denoise", "neighbours", "embed", "residual"},
      Assessment::kType, AssessParams(),
      [](const StageInputs& in, const AssessOptions& options, Reporter& reporter) {
        // Each demonstrator is embedded with the parameters the run used for
        // the shared embedding: those recorded in the inputs' headers.
        ReusedOptions reused;
        reused.neighbours = NeighboursParams().Parse(in.at(1).header().params);
        reused.embed = EmbedParams().Parse(in.at(2).header().params);
        reused.residual = ResidualParams().Parse(in.at(3).header().params);
        const Trajectories trajectories = Trajectories::FromArtifact(in.at(0));
        const Embeddings embeddings = Embeddings::FromArtifact(in.at(2));
        return RunAssess(trajectories, embeddings, reused, options, reporter).ToArtifact();
      },
      "skill of each demonstrator: their sessions embedded alone (residual variance) and their "
      "consistency in the shared embedding; leave-one-demonstrator-out against skill labels");
}

}  // namespace demoplan
