#ifndef DEMOPLAN_REPORTS_REPORT_H_
#define DEMOPLAN_REPORTS_REPORT_H_

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/params.h"
#include "common/reporter.h"
#include "schemas/artifact.h"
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

constexpr int kReportStageVersion = 4;

struct ReportOptions {
  // Plans drawn in the figures (the first that succeeded); the tables list
  // every plan.
  int plans_shown = 3;
  // ST-Isomap correspondences drawn in figure 4, evenly thinned beyond
  // this many so that the demonstrations stay visible.
  int links_shown = 800;

  bool Check(std::string* error) const;
};

const ParamTable<ReportOptions>& ReportParams();

// Where an input artifact came from, as its header says.
struct InputProvenance {
  std::string stage;  // upstream stage name
  std::string type;
  int schema_version = 0;
  ArtifactHeader header;
  std::string key;  // the cache key (the stored file's name), "" when unknown
  std::string summary;
};
InputProvenance ProvenanceOf(const std::string& stage, const Artifact& artifact);

// What the report is drawn from. Any pointer may be null: the figures and
// tables that need it are left out and the page says which.
struct ReportInputs {
  const Trajectories* trajectories = nullptr;  // denoised
  const Graphs* graphs = nullptr;
  const Embeddings* embeddings = nullptr;
  const Residuals* residuals = nullptr;
  const Assessment* assessment = nullptr;
  const LiftMapData* lift = nullptr;
  const SafeSet* safeset = nullptr;
  const Regions* regions = nullptr;
  const Plans* plans = nullptr;
  std::vector<InputProvenance> provenance;
  // Every parameter's default (name -> value), to mark those that differ.
  nlohmann::json param_defaults = nlohmann::json::object();
};

// summary.json without the driver's `stages` section (docs/design.md §5):
// residual_variance, residual_variance_by_group, elbow, regions, plans,
// assessment.
nlohmann::json SummaryJson(const ReportInputs& inputs);

// The report stage: the figures (PNG and SVG), index.html naming them, and
// summary.json's content. Figures are rendered in parallel.
Report RunReport(const ReportInputs& inputs, const ReportOptions& options, Reporter& reporter);

}  // namespace demoplan

#endif  // DEMOPLAN_REPORTS_REPORT_H_
