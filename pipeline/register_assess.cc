#include "pipeline/stages.h"
#include "schemas/assessment.h"
#include "schemas/embedding.h"
#include "schemas/trajectories.h"
#include "stages/assess/assess.h"

namespace demoplan {

ReusedOptions ReusedOptionsOf(const Artifact& neighbours, const Artifact& embed, const Artifact& residual) {
  // Each demonstrator is embedded with the parameters the run used for the
  // shared embedding: those recorded in the inputs' headers.
  ReusedOptions reused;
  reused.neighbours = NeighboursParams().Parse(neighbours.header().params);
  reused.embed = EmbedParams().Parse(embed.header().params);
  reused.residual = ResidualParams().Parse(residual.header().params);
  return reused;
}

StageDef AssessStage() {
  StageDef def = MakeStage<AssessOptions>(
      "assess", kAssessStageVersion, {"denoise", "neighbours", "embed", "residual", "ingest"},
      Assessment::kType, AssessParams(),
      [](const StageInputs& in, const AssessOptions& options, Reporter& reporter) {
        const ReusedOptions reused = ReusedOptionsOf(in.at(1), in.at(2), in.at(3));
        const Trajectories trajectories = Trajectories::FromArtifact(in.at(0));
        const Embeddings embeddings = Embeddings::FromArtifact(in.at(2));
        // The logged sessions, for the tremor that denoising removes.
        const Trajectories logged = Trajectories::FromArtifact(in.at(4));
        return RunAssess(trajectories, embeddings, reused, options, reporter, &logged).ToArtifact();
      },
      "skill of each demonstrator from kinematic features (task and idle time, path length, economy, "
      "smoothness, sub-movements, consistency, spread) and their own residual variance, combined "
      "without labels; with ordered labels a leave-one-demonstrator-out ordinal model and every "
      "feature's own AUC and Spearman beside it");
  def.reference = "features (each per session and per demonstrator):\n" + FeatureDocumentation();
  return def;
}

}  // namespace demoplan
