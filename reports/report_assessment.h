#ifndef DEMOPLAN_REPORTS_REPORT_ASSESSMENT_H_
#define DEMOPLAN_REPORTS_REPORT_ASSESSMENT_H_

// The report's skill-assessment section: its tables, its figure's data and
// its part of summary.json.

#include <nlohmann/json.hpp>

#include "reports/figures.h"
#include "reports/html.h"
#include "schemas/assessment.h"

namespace demoplan {

// The tables (demonstrators with their score features, each feature's
// share of the score, every feature alone against the combined scores),
// the verdict, the feature formulas and the notes.
void WriteAssessmentSection(const Assessment& assessment, HtmlPage& page);

// Per score feature (then the combined and the supervised score) each
// demonstrator's value, titled with its AUC where there are levels.
AssessmentFeaturesData AssessmentFeaturesOf(const Assessment& assessment);

// summary.json's "assessment_metrics" (with the per-feature baselines
// under "features").
nlohmann::json AssessmentMetricsJson(const Assessment& assessment);

}  // namespace demoplan

#endif  // DEMOPLAN_REPORTS_REPORT_ASSESSMENT_H_
