#include "pipeline/stages.h"
#include "schemas/graph.h"
#include "schemas/trajectories.h"
#include "stages/neighbours/neighbours.h"

namespace demoplan {

namespace {

// One stage per graph, each keyed by what its builder reads, so that a
// parameter of one graph does not re-run the other or what depends on it.
StageDef GraphStage(const std::string& method, std::vector<std::string> params,
                    std::string description) {
  StageDef def = MakeStage<NeighboursOptions>(
      "neighbours." + method, kNeighboursStageVersion, {"denoise"}, Graphs::kType,
      NeighboursParams(),
      [method](const StageInputs& in, const NeighboursOptions& options, Reporter& reporter) {
        return BuildGraph(method, Trajectories::FromArtifact(in.at(0)), options, reporter)
            .ToArtifact();
      },
      std::move(description));
  KeepParams(&def, params);
  return def;
}

}  // namespace

StageDef NeighboursIsomapStage() {
  StageDef def = GraphStage(
      "isomap", {"neighbours.k", "neighbours.epsilon", "neighbours.standardise", "neighbours.connect"},
      "spatial k-NN / epsilon graph for Isomap (Euclidean edge lengths); connectivity repair");
  // BuildSpatialGraph: k-NN unless the epsilon ball replaces it.
  def.reads_param = [](const std::string& name, const nlohmann::json& p) {
    return name != "neighbours.k" || p.at("neighbours.epsilon").get<double>() == 0;
  };
  return def;
}

const std::vector<std::string>& StGraphParams() {
  static const std::vector<std::string> names = {
      "neighbours.k",         "neighbours.standardise",     "neighbours.connect",
      "neighbours.st_K",      "neighbours.st_window",       "neighbours.st_trivial_window",
      "neighbours.st_c_ctn",  "neighbours.st_c_atn",        "neighbours.st_spatial_edges",
      "neighbours.st_exact",  "neighbours.st_candidates"};
  return names;
}

bool StGraphReads(const std::string& name, const nlohmann::json& params) {
  // BuildStGraph reads the spatial k only for its optional k-NN edges, and
  // the search budget only when the search is bounded.
  if (name == "neighbours.k") return params.at("neighbours.st_spatial_edges").get<bool>();
  if (name == "neighbours.st_candidates") return !params.at("neighbours.st_exact").get<bool>();
  return true;
}

StageDef NeighboursStisomapStage() {
  StageDef def = GraphStage(
      "stisomap", StGraphParams(),
      "ST-Isomap graph: windowed distances, adjacent temporal neighbours and non-trivial "
      "spatio-temporal correspondences (Jenkins & Mataric 2004); connectivity repair");
  def.reads_param = StGraphReads;
  return def;
}

}  // namespace demoplan
