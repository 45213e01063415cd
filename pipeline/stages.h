#ifndef DEMOPLAN_PIPELINE_STAGES_H_
#define DEMOPLAN_PIPELINE_STAGES_H_

#include "pipeline/stage.h"

namespace demoplan {

// The input of a planning stage that names the embedding it plans in: the
// embed stage of planning.embedding's method, and no other.
inline constexpr const char* kPlanningEmbeddingInput = "embed.{planning.embedding}";

// The parameters the ST-Isomap graph is built from, and which of them it
// reads given their values: neighbours.stisomap's, and assess's for each
// demonstrator's own ST-Isomap graph.
const std::vector<std::string>& StGraphParams();
bool StGraphReads(const std::string& name, const nlohmann::json& params);

// The stages of the default graph, <Folder>[<Variant>]Stage() each defined
// in stages/<folder>/register_<folder>.cc (the report's in
// reports/register_report.cc); the list is generated from DEMOPLAN_STAGES in
// stages/CMakeLists.txt.
#define DEMOPLAN_STAGE(function) StageDef function();
#include "pipeline/stage_list.h"
#undef DEMOPLAN_STAGE

}  // namespace demoplan

#endif  // DEMOPLAN_PIPELINE_STAGES_H_
