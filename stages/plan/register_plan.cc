#include "pipeline/stages.h"
#include "schemas/liftmap.h"
#include "schemas/regions.h"
#include "schemas/safeset.h"
#include "schemas/trajectories.h"
#include "stages/plan/plan.h"

namespace demoplan {

StageDef PlanStage() {
  // Inputs: regions, lift, safeset, the planning embedding, denoise. The
  // planning-space points come with the lift map, so the embedding itself is
  // not read; it is an input so that the graph shows what the plans depend on.
  return MakeStage<PlanOptions>(
      "plan", kPlanStageVersion,
      {"regions", "lift", "safeset", kPlanningEmbeddingInput, "denoise"},
      Plans::kType, PlanParams(),
      [](const StageInputs& in, const PlanOptions& options, Reporter& reporter) {
        const Regions regions = Regions::FromArtifact(in.at(0));
        const LiftMapData lift = LiftMapData::FromArtifact(in.at(1));
        const SafeSet safe_set = SafeSet::FromArtifact(in.at(2));
        const Trajectories trajectories = Trajectories::FromArtifact(in.at(4));
        return RunPlans(regions, lift, safe_set, trajectories, options, reporter).ToArtifact();
      },
      "plans from every demonstration's start and from random safe cells, lifted to joint "
      "space and checked");
}

}  // namespace demoplan
