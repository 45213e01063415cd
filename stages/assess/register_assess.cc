#include "pipeline/stages.h"
#include "schemas/assessment.h"
#include "schemas/embedding.h"
#include "schemas/trajectories.h"
#include "stages/assess/assess.h"

namespace demoplan {

ReusedOptions ReusedOptionsOf(const nlohmann::json& params) {
  // Each demonstrator is embedded as the run's ST-Isomap embedding was:
  // with the run's own neighbours, embed and residual parameters, which the
  // stage declares so that they are part of its key.
  ReusedOptions reused;
  reused.neighbours = NeighboursParams().Parse(params);
  reused.embed = EmbedParams().Parse(params);
  reused.residual = ResidualParams().Parse(params);
  return reused;
}

StageDef AssessStage() {
  // Inputs: denoise, the shared embedding assess.embedding names, ingest.
  // The demonstrators' own ST-Isomap graphs and embeddings are built here,
  // so the run's graphs are not read.
  StageDef def = MakeStage<AssessOptions>(
      "assess", kAssessStageVersion, {"denoise", "embed.{assess.embedding}", "ingest"},
      Assessment::kType, AssessParams(),
      [](const StageInputs& in, const AssessOptions& options, const nlohmann::json& params,
         Reporter& reporter) {
        const ReusedOptions reused = ReusedOptionsOf(params);
        const Trajectories trajectories = Trajectories::FromArtifact(in.at(0));
        const Embeddings embeddings = Embeddings::FromArtifact(in.at(1));
        // The logged sessions, for the tremor that denoising removes.
        const Trajectories logged = Trajectories::FromArtifact(in.at(2));
        return RunAssess(trajectories, embeddings, reused, options, reporter, &logged).ToArtifact();
      },
      "skill of each demonstrator from kinematic features (task and idle time, path length, economy, "
      "smoothness, sub-movements, consistency, spread) and their own residual variance, combined "
      "without labels; with ordered labels a leave-one-demonstrator-out ordinal model and every "
      "feature's own AUC and Spearman beside it");
  for (const auto& p : NeighboursParams().Decls()) {
    const auto& st = StGraphParams();
    if (std::find(st.begin(), st.end(), p.name) != st.end()) def.params.push_back(p);
  }
  for (const auto& p : EmbedParams().Decls()) {
    if (p.name == "embed.dims") def.params.push_back(p);
  }
  for (const auto& p : ResidualParams().Decls()) def.params.push_back(p);
  def.reads_param = [](const std::string& name, const nlohmann::json& params) {
    return name.rfind("neighbours.", 0) != 0 || StGraphReads(name, params);
  };
  def.reference = "features (each per session and per demonstrator):\n" + FeatureDocumentation();
  return def;
}

}  // namespace demoplan
