#ifndef DEMOPLAN_PIPELINE_STAGES_H_
#define DEMOPLAN_PIPELINE_STAGES_H_

#include "pipeline/stage.h"

namespace demoplan {

// The stages of the default graph; each defined in register_<name>.cc.
StageDef IngestStage();
StageDef DenoiseStage();
StageDef NeighboursStage();
StageDef EmbedStage();
StageDef ResidualStage();
StageDef AssessStage();
StageDef LiftStage();
StageDef SafesetStage();
StageDef RegionsStage();
StageDef PlanStage();
StageDef ReportStage();

}  // namespace demoplan

#endif  // DEMOPLAN_PIPELINE_STAGES_H_
