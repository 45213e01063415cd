#include "pipeline/stages.h"
#include "schemas/trajectories.h"
#include "stages/ingest/ingest.h"

namespace demoplan {

StageDef IngestStage() {
  StageDef def = MakeStage<IngestOptions>(
      "ingest", kIngestStageVersion, {}, Trajectories::kType, IngestParams(),
      [](const StageInputs& in, const IngestOptions& options, Reporter& reporter) {
        return IngestDataset(in.dataset_dir, options, reporter, in.allow_read).ToArtifact();
      },
      "read dataset.yaml (or infer one) and its CSV / HDF5 / ROS bag sessions, check them, attach "
      "demonstrator, skill and task");
  def.reads_dataset = true;
  def.files = [](const StageFileContext& context) {
    return IngestInputFiles(context.dataset_dir, IngestParams().Parse(context.params),
                            context.allow_read);
  };
  return def;
}

}  // namespace demoplan
