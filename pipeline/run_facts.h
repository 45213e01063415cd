#ifndef DEMOPLAN_PIPELINE_RUN_FACTS_H_
#define DEMOPLAN_PIPELINE_RUN_FACTS_H_

#include <string>

#include <nlohmann/json.hpp>

namespace demoplan {

// The facts of one run that the report artifact cannot hold, since they are
// not a function of its inputs: the run id, its date, the dataset's
// fingerprint and ingest row, and which parameters were given with --set.
// A table for index.html's provenance section.
std::string RunFactsHtml(const nlohmann::json& run_record);

// index.html with the run's facts placed at the start of its provenance
// section and each parameter given with --set marked in the parameter
// table. A page without that section is returned unchanged.
std::string WithRunFacts(std::string index_html, const nlohmann::json& run_record);

}  // namespace demoplan

#endif  // DEMOPLAN_PIPELINE_RUN_FACTS_H_
