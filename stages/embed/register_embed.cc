#include "pipeline/stages.h"
#include "schemas/embedding.h"
#include "schemas/graph.h"
#include "schemas/trajectories.h"
#include "stages/embed/embed.h"

namespace demoplan {

StageDef EmbedSvdStage() {
  StageDef def = MakeStage<EmbedOptions>(
      "embed.svd", kEmbedStageVersion, {"denoise"}, Embeddings::kType, EmbedParams(),
      [](const StageInputs& in, const EmbedOptions& options, Reporter& reporter) {
        return RunEmbedMethod("svd", Trajectories::FromArtifact(in.at(0)), nullptr, options,
                              reporter)
            .ToArtifact();
      },
      "SVD of the samples: principal coordinates, mean and axes");
  // No graph and no MDS: only the dimension is read.
  KeepParams(&def, {"embed.dims"});
  return def;
}

namespace {

StageDef GraphEmbedStage(const std::string& method, std::string description) {
  StageDef def = MakeStage<EmbedOptions>(
      "embed." + method, kEmbedStageVersion, {"denoise", "neighbours." + method},
      Embeddings::kType, EmbedParams(),
      [method](const StageInputs& in, const EmbedOptions& options, Reporter& reporter) {
        const Trajectories trajectories = Trajectories::FromArtifact(in.at(0));
        const Graphs graph = Graphs::FromArtifact(in.at(1));
        auto it = graph.methods.find(method);
        if (it == graph.methods.end()) {
          throw InputError(in.at(1).source(), "is not the " + method + " graph");
        }
        return RunEmbedMethod(method, trajectories, &it->second, options, reporter).ToArtifact();
      },
      std::move(description));
  // Exact MDS reads no landmark setting (the seed draws its kept rows); a
  // fixed landmark count makes the automatic rule's limits and the exact
  // mode's kept rows unread.
  def.reads_param = [](const std::string& name, const nlohmann::json& p) {
    const nlohmann::json& landmarks = p.at("embed.landmarks");
    if (!landmarks.is_number()) return true;  // auto: depends on the graph's size
    if (landmarks.get<int>() == 0) {
      return name == "embed.dims" || name == "embed.residual_sources" || name == "embed.seed";
    }
    return name != "embed.exact_limit" && name != "embed.auto_landmarks" && name != "embed.residual_sources";
  };
  return def;
}

}  // namespace

StageDef EmbedIsomapStage() {
  return GraphEmbedStage("isomap",
                         "Isomap: geodesic distances through the spatial graph and classical or "
                         "landmark MDS");
}

StageDef EmbedStisomapStage() {
  return GraphEmbedStage("stisomap",
                         "ST-Isomap: geodesic distances through the spatio-temporal graph and "
                         "classical or landmark MDS");
}

}  // namespace demoplan
