#include "pipeline/stages.h"
#include "robot/robot_model.h"
#include "schemas/embedding.h"
#include "schemas/liftmap.h"
#include "schemas/trajectories.h"
#include "stages/lift/lift.h"
#include "stages/safeset/robot_safe_area.h"
#include "stages/safeset/safeset.h"

namespace demoplan {

StageDef SafesetStage() {
  StageDef def = MakeStage<SafeSetOptions>(
      "safeset", kSafeSetStageVersion, {kPlanningEmbeddingInput, "lift", "denoise"}, SafeSet::kType,
      SafeSetParams(),
      [](const StageInputs& in, const SafeSetOptions& given, Reporter& reporter) {
        SafeSetOptions options = given;
        options.read_roots = RobotModelRoots(in.dataset_dir, in.allow_read);
        const Embeddings embeddings = Embeddings::FromArtifact(in.at(0));
        const LiftMap lift = LiftMap::FromArtifact(in.at(1));
        const Trajectories trajectories = Trajectories::FromArtifact(in.at(2));
        return ComputeSafeSet(embeddings, lift, trajectories, options, reporter).ToArtifact();
      },
      "which cells of the planning space are safe: the robot's swept workspace checked on "
      "lifted configurations, or balls around the demonstrations");
  // The robot model and its collision meshes are read: their contents are
  // part of the key, wherever they live.
  def.files = [](const StageFileContext& context) -> std::vector<std::string> {
    SafeSetOptions options = SafeSetParams().Parse(context.params);
    const nlohmann::json& trajectories = context.input_meta.at(2);
    const auto urdf = trajectories.find("robot_urdf");
    if (options.model != "robot" || urdf == trajectories.end() || !urdf->is_string() ||
        urdf->get<std::string>().empty()) {
      return {};
    }
    options.read_roots = RobotModelRoots(context.dataset_dir, context.allow_read);
    return RobotModel::ReferencedFiles(urdf->get<std::string>(), RobotLoadOptionsOf(options));
  };
  return def;
}

}  // namespace demoplan
