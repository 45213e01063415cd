#include "pipeline/stage_graph.h"
#include "pipeline/stages.h"
#include "reports/report.h"
#include "schemas/assessment.h"
#include "schemas/embedding.h"
#include "schemas/graph.h"
#include "schemas/liftmap.h"
#include "schemas/plans.h"
#include "schemas/regions.h"
#include "schemas/report.h"
#include "schemas/residual.h"
#include "schemas/safeset.h"
#include "schemas/trajectories.h"

namespace demoplan {

StageDef ReportStage() {
  // The ST-Isomap graph is read for its correspondences (fig. 4); the
  // Isomap graph is not drawn, and reaches the report through the residual.
  static const std::vector<std::string> kInputs = {
      "denoise", "neighbours.stisomap", "embed.svd", "embed.isomap", "embed.stisomap", "residual",
      "assess",  "lift",                "safeset",   "regions",      "plan"};
  return MakeStage<ReportOptions>(
      "report", kReportStageVersion, kInputs, Report::kType, ReportParams(),
      [](const StageInputs& in, const ReportOptions& options, Reporter& reporter) {
        const Trajectories trajectories = Trajectories::FromArtifact(in.at(0));
        const Graphs graphs = Graphs::FromArtifact(in.at(1));
        const Embeddings embeddings = Embeddings::FromArtifacts({&in.at(2), &in.at(3), &in.at(4)});
        const Residuals residuals = Residuals::FromArtifact(in.at(5));
        const Assessment assessment = Assessment::FromArtifact(in.at(6));
        const LiftMapData lift = LiftMapData::FromArtifact(in.at(7));
        const SafeSet safeset = SafeSet::FromArtifact(in.at(8));
        const Regions regions = Regions::FromArtifact(in.at(9));
        const Plans plans = Plans::FromArtifact(in.at(10));
        ReportInputs inputs;
        inputs.trajectories = &trajectories;
        inputs.graphs = &graphs;
        inputs.embeddings = &embeddings;
        inputs.residuals = &residuals;
        inputs.assessment = &assessment;
        inputs.lift = &lift;
        inputs.safeset = &safeset;
        inputs.regions = &regions;
        inputs.plans = &plans;
        // The report marks the parameters that differ from their defaults.
        const StageGraph graph = DefaultStageGraph();
        for (const auto& [name, decl] : graph.params()) inputs.param_defaults[name] = decl.default_value;
        for (std::size_t i = 0; i < kInputs.size(); ++i) {
          inputs.provenance.push_back(ProvenanceOf(kInputs[i], in.at(i)));
        }
        return RunReport(inputs, options, reporter).ToArtifact();
      },
      "figures comparing SVD, Isomap and ST-Isomap, residual variance, regions, plans and the "
      "skill assessment; index.html and summary.json");
}

}  // namespace demoplan
