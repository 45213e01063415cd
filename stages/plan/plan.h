#ifndef DEMOPLAN_STAGES_PLAN_PLAN_H_
#define DEMOPLAN_STAGES_PLAN_PLAN_H_

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "common/params.h"
#include "common/reporter.h"
#include "schemas/plans.h"
#include "schemas/regions.h"
#include "schemas/safeset.h"
#include "schemas/trajectories.h"
#include "stages/lift/lift.h"
#include "stages/regions/regions.h"

namespace demoplan {

constexpr int kPlanStageVersion = 2;

struct PlanOptions {
  // The planning space (shared with lift, safeset and regions).
  std::string planning_embedding = "stisomap";
  // A start outside every region (Melchior & Simmons): "refuse" and ask for
  // an operator, move toward the "nearest-region", or execute the action of
  // the "nearest-safe" point. The choice is recorded in every plan.
  std::string policy = "refuse";
  // Distance between samples along the planning-space path (planning
  // units); 0: half a grid cell.
  double spacing = 0.0;
  // Velocity limit (channel units / s) of a channel whose robot model gives
  // none, and the fraction of the limits a plan may use.
  double velocity_limit = 1.0;
  double velocity_scale = 0.5;
  // Acceleration (channel units / s^2) the time law allows along the path
  // and, at turns of the lifted path, per joint; plans start and stop at
  // rest. The largest finite-difference acceleration is reported per plan.
  double acceleration_limit = 2.0;
  // A start configuration counts as demonstrated only when it lies this
  // close to the nearest point of the demonstrated paths (Euclidean, channel
  // units); 0: the lift map's tolerance, derived from the logged samples.
  double start_tolerance = 0.0;
  // The start configuration's offset from the branch lift at its planning
  // point is blended out over this many grid cells of the path.
  double blend_cells = 8.0;
  // The pipeline's plans: one from every demonstration's start and from
  // this many seeded random safe cells.
  int random_starts = 20;
  int seed = 1;

  bool Check(std::string* error) const;
};

// Declares plan.* and the shared planning.embedding.
const ParamTable<PlanOptions>& PlanParams();

// Plans single starts against one decomposition and lift map. Immutable;
// queries are const and safe to run from several threads.
class Planner {
 public:
  // `trajectories` gives the channel limits (NaN: none) and velocity limits.
  // Throws InputError when the regions, lift map and options disagree on the
  // planning embedding or the channels.
  Planner(const RegionMap& regions, const LiftMap& lift, const Trajectories& trajectories,
          const PlanOptions& options);

  // From a configuration: projected into the planning space, then planned.
  // A start outside every region is handled by the policy; under "refuse"
  // the plan's outcome is "refused" (nothing is thrown).
  Plan FromConfiguration(const Eigen::VectorXd& q, const std::string& kind,
                         const std::string& label) const;
  // From a planning-space point.
  Plan FromPoint(const Eigen::Vector2d& x, const std::string& kind,
                 const std::string& label) const;

  // One control step, as a robot's controller would run it: project q,
  // find its region, choose the waypoint and lift it. nullopt when q is
  // outside every region or already in the goal.
  struct Step {
    Eigen::Vector2d point;     // q's planning-space point
    int region = -1;
    Eigen::Vector2d waypoint;  // on the region's exit boundary
    Eigen::VectorXd waypoint_q;
  };
  std::optional<Step> ControlStep(const Eigen::VectorXd& q) const;

  double spacing() const { return spacing_; }
  // The demonstrations' largest joint-space step with their embedded paths
  // sampled at spacing().
  double demonstration_step() const { return demonstration_step_; }
  double start_tolerance() const { return start_tolerance_; }
  const PlanOptions& options() const { return options_; }

 private:
  // `far`: why a start configuration is not a demonstrated one ("" when it
  // is); such a start is outside, as one in no region.
  // `session`, `position`: the place on a demonstration the start lies on
  // (the lifted path follows that demonstration).
  Plan Make(const Eigen::Vector2d& x0, const Eigen::VectorXd* q0, int session, double position,
            const std::string& kind, const std::string& label, const std::string& far) const;
  struct Entry;
  struct Lifted;
  // The steps of Make: where the start enters the regions, the policy for a
  // start outside them, the planning-space samples to the goal, their lift
  // along the start's demonstration, and the lifted path into the plan.
  Entry EnterRegions(const Eigen::Vector2d& x0, const std::string& far, Plan* plan) const;
  std::string FollowPolicy(const Eigen::Vector2d& x0, Entry* entry, Plan* plan) const;
  std::vector<Eigen::Vector2d> PlanningSamples(const Eigen::Vector2d& x0,
                                               const Eigen::Vector2d& entry) const;
  Lifted Lift(const std::vector<Eigen::Vector2d>& samples, const Eigen::Vector2d& x0,
              const Eigen::VectorXd* q0, const Eigen::VectorXd& start_q, const Entry& entry,
              int session, double position) const;
  void Store(const Lifted& lifted, int session, Plan* plan) const;
  void Finish(Plan* plan) const;
  // The planning-space distance over which a joint-space offset is blended
  // out: plan.blend_cells, or longer so that it moves no faster than the
  // demonstrations' largest step.
  double BlendLength(double offset, double at_least) const;

  const RegionMap& regions_;
  const LiftMap& lift_;
  PlanOptions options_;
  Eigen::VectorXd lower_, upper_, velocity_limit_;
  double spacing_ = 0.0;
  double start_tolerance_ = 0.0;
  double blend_distance_ = 0.0;
  double demonstration_step_ = 0.0;
  double switch_step_ = 0.0;
};

// A refused or failed plan as the command line reports it: throws
// PlanRefused with the plan's reason. Does nothing for a plan that succeeded.
void ThrowIfNotSucceeded(const Plan& plan);

// Joint-limit margin (smallest distance to a limit, channel units, and as a
// fraction of the range) and joint-space path length of a sequence of
// configurations; NaN margins when no channel has limits.
struct PathMetrics {
  double margin = 0.0;
  double margin_fraction = 0.0;
  double path_length = 0.0;
};
PathMetrics MeasurePath(const Eigen::MatrixXd& q, const Eigen::VectorXd& lower,
                        const Eigen::VectorXd& upper);

// The stage: plans from every demonstration's start configuration and from
// `random_starts` seeded random safe cells, with summary metrics against
// the demonstrations' own margins and lengths.
Plans RunPlans(const Regions& regions, const LiftMapData& lift, const SafeSet& safe_set,
               const Trajectories& trajectories, const PlanOptions& options, Reporter& reporter);

}  // namespace demoplan

#endif  // DEMOPLAN_STAGES_PLAN_PLAN_H_
