#include "stages/plan/plan.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>

#include "common/error.h"
#include "common/format.h"
#include "schemas/archive.h"
#include "schemas/embedding.h"

namespace demoplan {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// Joint limits are checked with this slack (channel units) for rounding.
constexpr double kLimitSlack = 1e-9;
// A start this many grid cells from a region cell is on the safe area's rim.
constexpr double kRimCells = 1.5;

std::string PointText(const Eigen::Vector2d& p) {
  return "(" + Significant(p.x(), 4) + ", " + Significant(p.y(), 4) + ")";
}

std::string RefusalText(const std::string& detail) {
  return "start outside the demonstrated area (" + detail + "); an operator must guide the arm";
}

// The samples of a polyline, `spacing` apart or closer, every corner kept.
std::vector<Eigen::Vector2d> SamplePolyline(const std::vector<Eigen::Vector2d>& path,
                                            double spacing) {
  std::vector<Eigen::Vector2d> samples;
  if (path.empty()) return samples;
  samples.push_back(path.front());
  for (std::size_t i = 1; i < path.size(); ++i) {
    const Eigen::Vector2d a = path[i - 1], b = path[i];
    const double length = (b - a).norm();
    if (length == 0.0) continue;
    const int pieces = std::max(1, static_cast<int>(std::ceil(length / spacing)));
    for (int k = 1; k <= pieces; ++k) samples.push_back(a + (b - a) * (double(k) / pieces));
  }
  return samples;
}

struct Timing {
  Eigen::VectorXd time_s;
  double max_acceleration = 0.0;
};

// Largest joint acceleration by finite differences at interior samples.
double MaxAcceleration(const Eigen::MatrixXd& q, const Eigen::VectorXd& time_s) {
  double largest = 0.0;
  for (Eigen::Index k = 1; k + 1 < q.rows(); ++k) {
    const double dt0 = time_s(k) - time_s(k - 1), dt1 = time_s(k + 1) - time_s(k);
    if (!(dt0 > 0.0) || !(dt1 > 0.0)) continue;
    const Eigen::VectorXd v0 = (q.row(k) - q.row(k - 1)).transpose() / dt0;
    const Eigen::VectorXd v1 = (q.row(k + 1) - q.row(k)).transpose() / dt1;
    largest = std::max(largest, ((v1 - v0) / (0.5 * (dt0 + dt1))).cwiseAbs().maxCoeff());
  }
  return largest;
}

// Time law: every segment at most as fast as the scaled per-joint velocity
// limits allow, the speed along the joint-space path changing by at most
// `acceleration` (forward and backward passes) and slowing at turns so that
// no joint's velocity changes faster than about `acceleration`; from rest to
// rest.
Timing TimeLaw(const Eigen::MatrixXd& q, const Eigen::VectorXd& velocity_limit, double scale,
               double acceleration) {
  Timing timing;
  const Eigen::Index n = q.rows();
  timing.time_s = Eigen::VectorXd::Zero(n);
  if (n < 2) return timing;
  const Eigen::Index segments = n - 1;
  Eigen::VectorXd length(segments), fastest(segments), vmax(segments);
  for (Eigen::Index i = 0; i < segments; ++i) {
    const Eigen::VectorXd dq = (q.row(i + 1) - q.row(i)).transpose();
    length(i) = dq.norm();
    fastest(i) = (dq.cwiseAbs().array() / (scale * velocity_limit.array())).maxCoeff();
    vmax(i) = fastest(i) > 0.0 ? length(i) / fastest(i) : std::numeric_limits<double>::infinity();
  }
  Eigen::VectorXd speed(n);
  speed(0) = 0.0;
  speed(n - 1) = 0.0;
  for (Eigen::Index k = 1; k + 1 < n; ++k) {
    speed(k) = std::min(vmax(k - 1), vmax(k));
    // Turning at a sample changes each joint's velocity by about
    // speed * (change of the unit direction); over the time around the
    // sample that is an acceleration of speed^2 * |change| / (mean length).
    if (length(k - 1) > 0.0 && length(k) > 0.0) {
      const Eigen::VectorXd turn = (q.row(k + 1) - q.row(k)).transpose() / length(k) -
                                   (q.row(k) - q.row(k - 1)).transpose() / length(k - 1);
      const double sharpest = turn.cwiseAbs().maxCoeff();
      if (sharpest > 0.0) {
        speed(k) = std::min(speed(k), std::sqrt(acceleration * 0.5 * (length(k - 1) + length(k)) /
                                                sharpest));
      }
    }
  }
  for (Eigen::Index k = 0; k + 1 < n; ++k) {
    speed(k + 1) = std::min(speed(k + 1), std::sqrt(speed(k) * speed(k) + 2.0 * acceleration * length(k)));
  }
  for (Eigen::Index k = n - 1; k > 0; --k) {
    speed(k - 1) = std::min(speed(k - 1), std::sqrt(speed(k) * speed(k) + 2.0 * acceleration * length(k - 1)));
  }
  for (Eigen::Index i = 0; i < segments; ++i) {
    double dt = 0.0;
    if (length(i) > 0.0) {
      const double sum = speed(i) + speed(i + 1);
      dt = sum > 0.0 ? 2.0 * length(i) / sum : 2.0 * std::sqrt(length(i) / acceleration);
      dt = std::max(dt, fastest(i));
    }
    timing.time_s(i + 1) = timing.time_s(i) + dt;
  }
  timing.max_acceleration = MaxAcceleration(q, timing.time_s);
  return timing;
}

bool WithinLimits(const Eigen::VectorXd& q, const Eigen::VectorXd& lower,
                  const Eigen::VectorXd& upper, int* channel) {
  for (Eigen::Index j = 0; j < q.size(); ++j) {
    // NaN limits compare false: no limit.
    if (q(j) < lower(j) - kLimitSlack || q(j) > upper(j) + kLimitSlack) {
      *channel = static_cast<int>(j);
      return false;
    }
  }
  return true;
}

double Mean(const std::vector<double>& values) {
  double sum = 0.0;
  int n = 0;
  for (double v : values) {
    if (std::isfinite(v)) sum += v, ++n;
  }
  return n > 0 ? sum / n : kNaN;
}

double Smallest(const std::vector<double>& values) {
  double best = kNaN;
  for (double v : values) {
    if (std::isfinite(v) && !(best <= v)) best = v;
  }
  return best;
}

double Largest(const std::vector<double>& values) {
  double best = kNaN;
  for (double v : values) {
    if (std::isfinite(v) && !(best >= v)) best = v;
  }
  return best;
}

}  // namespace

bool PlanOptions::Check(std::string* error) const { return PlanParams().Check(*this, error); }

const ParamTable<PlanOptions>& PlanParams() {
  static const ParamTable<PlanOptions> table =
      ParamTable<PlanOptions>("plan")
          .Choice("planning.embedding", &PlanOptions::planning_embedding, PlanningEmbeddingChoices(),
                  kPlanningEmbeddingMeaning)
          .Choice("policy", &PlanOptions::policy, {"refuse", "nearest-region", "nearest-safe"},
                  "a start outside every region: refuse and ask for an operator, move toward "
                  "the nearest region, or execute the nearest safe point's action")
          .Double("spacing", &PlanOptions::spacing, 0.0, 1e6,
                  "distance between samples along the planning-space path (planning units); "
                  "0: half a grid cell")
          .Double("velocity_limit", &PlanOptions::velocity_limit, 1e-6, 1e6,
                  "velocity limit (channel units/s) of a channel the robot model gives none")
          .Double("velocity_scale", &PlanOptions::velocity_scale, 1e-6, 1.0,
                  "fraction of the velocity limits a plan may use")
          .Double("acceleration_limit", &PlanOptions::acceleration_limit, 1e-6, 1e6,
                  "acceleration the time law allows along the path and per joint at its turns "
                  "(channel units/s^2)")
          .Double("start_tolerance", &PlanOptions::start_tolerance, 0.0, 1e6,
                  "largest distance (channel units) from a start configuration to the "
                  "nearest point of the demonstrated paths; 0: from the data, "
                  "lift.start_tolerance_factor times the larger of the largest distance of a "
                  "logged sample (before denoising) to the demonstrated paths and the median "
                  "joint-space step between samples (the run's value is in `demoplan inspect` "
                  "of the liftmap, meta start_tolerance and tolerance_rule)")
          .Double("blend_cells", &PlanOptions::blend_cells, 0.0, 1e6,
                  "the start configuration's offset from the branch lift at its planning "
                  "point is blended out over this many grid cells of the path")
          .Int("random_starts", &PlanOptions::random_starts, 0, 100000,
               "plans from this many seeded random safe cells, besides every demonstration's "
               "start")
          .Int("seed", &PlanOptions::seed, 0, 2147483647, "seed of the random start cells");
  return table;
}

Planner::Planner(const RegionMap& regions, const LiftMap& lift, const Trajectories& trajectories,
                 const PlanOptions& options)
    : regions_(regions), lift_(lift), options_(options) {
  const std::string& region_space = regions.regions().embedding;
  if (region_space != lift.data().embedding || lift.data().embedding != options.planning_embedding) {
    throw InputError("planning.embedding",
                     "the regions (" + region_space + "), the lift map (" +
                         lift.data().embedding + ") and the plan (" +
                         options.planning_embedding + ") use different planning spaces");
  }
  const int c = lift.channels();
  if (trajectories.channels() != c) {
    throw InputError("plan", "the trajectories have " + std::to_string(trajectories.channels()) +
                                 " channels, the lift map " + std::to_string(c));
  }
  const auto per_channel = [c](const Eigen::VectorXd& v, double fallback) {
    Eigen::VectorXd out = Eigen::VectorXd::Constant(c, fallback);
    if (v.size() == c) out = v;
    return out;
  };
  lower_ = per_channel(trajectories.lower, kNaN);
  upper_ = per_channel(trajectories.upper, kNaN);
  velocity_limit_ = per_channel(trajectories.velocity_limit, kNaN);
  for (int j = 0; j < c; ++j) {
    if (!(std::isfinite(velocity_limit_(j)) && velocity_limit_(j) > 0.0)) {
      velocity_limit_(j) = options.velocity_limit;
    }
  }
  spacing_ = options.spacing > 0.0 ? options.spacing : 0.5 * regions.grid().cell;
  if (!(spacing_ > 0.0)) throw std::logic_error("plan: the region grid has no cell size");
  // The lift stage derives the tolerance from the logged samples' distance
  // to the demonstrated paths (lift.start_tolerance_factor).
  start_tolerance_ =
      options.start_tolerance > 0.0 ? options.start_tolerance : lift.data().start_tolerance;
  blend_distance_ = options.blend_cells * regions.grid().cell;
  // The demonstrations' largest joint-space step when their embedded paths
  // are sampled at the plans' spacing.
  const LiftMapData& d = lift.data();
  for (int s = 0; s < d.sessions(); ++s) {
    for (auto k = d.session_offsets[s] + 1; k < d.session_offsets[s + 1]; ++k) {
      const auto a = d.session_points[k - 1], b = d.session_points[k];
      const double planar = (d.point_coords.row(b) - d.point_coords.row(a)).norm();
      const double joint = (d.point_configurations.row(b) - d.point_configurations.row(a)).norm();
      demonstration_step_ = std::max(demonstration_step_, joint / std::max(1.0, std::ceil(planar / spacing_)));
    }
  }
  if (!(demonstration_step_ > 0.0)) demonstration_step_ = std::numeric_limits<double>::min();
  switch_step_ = 1.5 * demonstration_step_;
}

double Planner::BlendLength(double offset, double at_least) const {
  return std::max({blend_distance_, at_least, offset / demonstration_step_ * spacing_});
}

Plan Planner::FromConfiguration(const Eigen::VectorXd& q, const std::string& kind,
                                const std::string& label) const {
  const Projection projection = lift_.Project(q);
  std::string far;
  if (projection.residual > start_tolerance_ && lift_.OffPathDistance(q) > start_tolerance_) {
    const std::string& session = lift_.data().session_ids[projection.session];
    far = "the configuration is " + Significant(projection.residual, 3) +
          " from the nearest demonstrated configuration (session " + session +
          "); plan.start_tolerance = " + Significant(start_tolerance_, 3) +
          (options_.start_tolerance > 0.0 ? "" : " (" + lift_.data().tolerance_rule + ")");
  }
  return Make(projection.point, &q, projection.session, projection.position, kind, label, far);
}

Plan Planner::FromPoint(const Eigen::Vector2d& x, const std::string& kind,
                        const std::string& label) const {
  if (!x.allFinite()) throw InputError("start", "the planning-space point is not finite");
  const auto [session, position] = lift_.NearestPlace(x);
  return Make(x, nullptr, session, position, kind, label, "");
}

std::optional<Planner::Step> Planner::ControlStep(const Eigen::VectorXd& q) const {
  const Projection projection = lift_.Project(q);
  if (projection.residual > start_tolerance_ && lift_.OffPathDistance(q) > start_tolerance_) {
    return std::nullopt;
  }
  Step step;
  step.point = projection.point;
  step.region = regions_.Locate(step.point);
  if (step.region < 0) return std::nullopt;
  const auto waypoint = regions_.NextWaypoint(step.point);
  if (!waypoint) return std::nullopt;
  step.waypoint = waypoint->point;
  // On the demonstration the arm's configuration lies on.
  step.waypoint_q = lift_.ConfigurationAt(
      projection.session, lift_.Follow(projection.session, projection.position, waypoint->point));
  return step;
}

// Where a plan enters the regions.
struct Planner::Entry {
  std::string outside;  // why the start is outside every region ("" when it is not)
  bool rim_step = false;  // the start is on the safe area's rim and steps in
  Eigen::Vector2d point;  // the start, the region cell a rim start steps into, or where the policy leads
};

// The lifted samples of a planning-space path, or why lifting failed.
struct Planner::Lifted {
  std::vector<Eigen::Vector2d> points;
  std::vector<Eigen::VectorXd> configurations;
  std::vector<std::uint8_t> on_branch;
  int skips = 0;
  std::string failure;  // "" when every sample lifted
};

namespace {

Plan Failed(Plan& plan, int channels, const std::string& outcome, const std::string& reason) {
  plan.outcome = outcome;
  plan.reason = reason;
  plan.planning.resize(0, 2);
  plan.q.resize(0, channels);
  plan.time_s.resize(0);
  plan.margin = plan.margin_fraction = plan.path_length = plan.max_acceleration = kNaN;
  plan.duration_s = kNaN;
  return plan;
}

// On to the nearest demonstrated end point that is safe and visible from
// where the path enters the goal.
void AppendVisibleGoal(const RegionMap& regions, std::vector<Eigen::Vector2d>* path) {
  const Eigen::MatrixX2d& goals = regions.regions().goal_points;
  int best = -1;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (Eigen::Index g = 0; g < goals.rows(); ++g) {
    const Eigen::Vector2d target = goals.row(g).transpose();
    const double d2 = (target - path->back()).squaredNorm();
    if (d2 < best_d2 && regions.IsSafe(target) && regions.SegmentSafe(path->back(), target)) {
      best = static_cast<int>(g), best_d2 = d2;
    }
  }
  if (best >= 0 && best_d2 > 0.0) path->push_back(goals.row(best).transpose());
}

}  // namespace

Plan Planner::Make(const Eigen::Vector2d& x0, const Eigen::VectorXd* q0, int session,
                   double position, const std::string& kind, const std::string& label,
                   const std::string& far) const {
  Plan plan;
  plan.start_kind = kind;
  plan.start_label = label;
  plan.policy = options_.policy;
  plan.start_point = x0;
  if (q0 != nullptr) plan.start_q = *q0;
  const int c = lift_.channels();

  Entry entry = EnterRegions(x0, far, &plan);
  if (!entry.outside.empty()) {
    plan.start_outside = true;
    if (options_.policy == "refuse") return Failed(plan, c, "refused", RefusalText(entry.outside));
  }
  if (q0 != nullptr) {
    int channel = -1;
    if (!WithinLimits(*q0, lower_, upper_, &channel)) {
      return Failed(plan, c, "failed", "the start configuration is outside the limits of channel " +
                                           lift_.data().channel_names[channel]);
    }
  }
  // The demonstration the lifted path follows: the one the start
  // configuration lies on, or (from a planning-space point) the one whose
  // sample is nearest.
  const Eigen::VectorXd start_q = q0 != nullptr ? *q0 : lift_.ConfigurationAt(session, position);
  if (!entry.outside.empty()) {
    const std::string failure = FollowPolicy(x0, &entry, &plan);
    if (!failure.empty()) return Failed(plan, c, "failed", failure);
  }
  const std::vector<Eigen::Vector2d> samples = PlanningSamples(x0, entry.point);
  if (samples.empty()) {
    return Failed(plan, c, "failed", (plan.reason.empty() ? "" : plan.reason + "; ") + "the entry point " +
                                         PointText(entry.point) + " is in no region");
  }
  const Lifted lifted = Lift(samples, x0, q0, start_q, entry, session, position);
  if (!lifted.failure.empty()) return Failed(plan, c, "failed", lifted.failure);
  Store(lifted, session, &plan);
  plan.outcome = "succeeded";
  Finish(&plan);
  return plan;
}

// Inside: in a region (a configuration was projected onto a demonstrated
// path, so its cell is safe). A start on the rim of the safe area steps
// into the adjacent region cell.
Planner::Entry Planner::EnterRegions(const Eigen::Vector2d& x0, const std::string& far,
                                     Plan* plan) const {
  Entry entry;
  entry.outside = far;
  entry.point = x0;
  if (!entry.outside.empty() || regions_.Locate(x0) >= 0) return entry;
  const auto nearest = regions_.NearestRegionCell(x0);
  if (nearest && nearest->distance <= kRimCells * regions_.grid().cell) {
    entry.rim_step = true;
    entry.point = nearest->point;
    plan->reason = "the start lies on the rim of the safe area; first step into region " +
                   std::to_string(nearest->region) + " " + Significant(nearest->distance, 3) + " away";
  } else {
    entry.outside = "planning-space point " + PointText(x0) +
                    (regions_.IsSafe(x0) ? " is safe but not connected to the goal" : " is in no region");
  }
  return entry;
}

// A start outside under the policies that plan anyway: toward the nearest
// region, or the nearest safe point's action. Returns why that fails ("" when
// it does not).
std::string Planner::FollowPolicy(const Eigen::Vector2d& x0, Entry* entry, Plan* plan) const {
  const std::string& outside = entry->outside;
  std::optional<RegionMap::Nearest> nearest = options_.policy == "nearest-region"
                                                  ? regions_.NearestRegionCell(x0)
                                                  : regions_.NearestSafeCell(x0);
  if (!nearest) return outside + "; the safe area is empty";
  if (options_.policy == "nearest-region") {
    entry->point = nearest->point;
    plan->reason = outside + "; moved toward the nearest region (region " +
                   std::to_string(nearest->region) + ", " + Significant(nearest->distance, 3) + " away)";
    return "";
  }
  if (nearest->region < 0) {
    return outside + "; the nearest safe point " + PointText(nearest->point) +
           " belongs to no region, so it has no action";
  }
  // Execute the nearest safe point's action: head for its waypoint.
  const auto action = regions_.NextWaypoint(nearest->point);
  entry->point = action ? action->point : nearest->point;
  plan->reason = outside + "; executing the action of the nearest safe point " +
                 PointText(nearest->point) + " (" + Significant(nearest->distance, 3) + " away)";
  return "";
}

// The control law region by region from `entry`, then on to a visible
// demonstrated end point, sampled at the plan's spacing; empty when `entry`
// is in no region.
std::vector<Eigen::Vector2d> Planner::PlanningSamples(const Eigen::Vector2d& x0,
                                                      const Eigen::Vector2d& entry) const {
  std::vector<Eigen::Vector2d> path = regions_.PathToGoal(entry);
  if (path.empty()) return path;
  AppendVisibleGoal(regions_, &path);
  // The approach from outside or from the rim: the planning-space path
  // begins at x0 and its first leg, into the entry point, is outside the
  // regions (it is not checked against the safe area).
  if (entry != x0) path.insert(path.begin(), x0);
  return SamplePolyline(path, spacing_);
}

// Lift sample by sample along the demonstration the start lies on (the map
// is one-to-many: the branch is that demonstration, known by
// correspondence): each sample takes the configuration of the place on
// that demonstration's embedded path nearest it, never going back along
// the path. The lifted path is thus the demonstration's own joint-space
// path, run at the plan's pace, with its detours skipped where the
// planning-space path cuts across. Offsets are blended out along the path
// so that it stays continuous: the start configuration's own (within the
// start tolerance, or an approach from outside), and where the place
// skips ahead (the next configuration differs by more than 1.5 times the
// demonstrations' largest step at this sampling), the joint-space shortcut
// to it. A blend lasts plan.blend_cells, longer for a large offset, so
// that it moves no faster than the demonstrations' largest step; samples
// at the goal point are added until it is done.
Planner::Lifted Planner::Lift(const std::vector<Eigen::Vector2d>& samples, const Eigen::Vector2d& x0,
                              const Eigen::VectorXd* q0, const Eigen::VectorXd& start_q,
                              const Entry& entry, int session, double position) const {
  Lifted lifted;
  std::vector<Eigen::Vector2d>& points = lifted.points;
  points.assign(samples.begin(), samples.end());
  position = lift_.Follow(session, position, points.front());
  Eigen::VectorXd branch = lift_.ConfigurationAt(session, position);
  Eigen::VectorXd offset = start_q - branch;
  double blend_total = BlendLength(
      offset.norm(), entry.outside.empty() && !entry.rim_step ? 0.0 : (entry.point - x0).norm());
  double blend_left = blend_total;
  bool approach = entry.point != x0;
  const auto blending = [&] {
    return blend_total > 0.0 && blend_left > 0.0 && offset.norm() * blend_left / blend_total > 1e-9;
  };
  for (std::size_t i = 0; i < points.size() || blending(); ++i) {
    if (i == points.size()) points.push_back(points.back());  // finishing a blend at the goal
    const Eigen::Vector2d& x = points[i];
    if (i > 0) {
      const double step = std::max((x - points[i - 1]).norm(), spacing_);
      const Eigen::VectorXd before =
          blending() ? Eigen::VectorXd(branch + offset * (blend_left / blend_total)) : branch;
      blend_left = std::max(0.0, blend_left - step);
      // In the goal region the demonstration has arrived: its end.
      position = regions_.InGoal(x) ? lift_.SessionEnd(session) : lift_.Follow(session, position, x);
      const Eigen::VectorXd next = lift_.ConfigurationAt(session, position);
      if ((next - branch).norm() > switch_step_) {
        // A shortcut: blend from where the path is to the place ahead.
        offset = before - next;
        blend_total = blend_left = BlendLength(offset.norm(), 0.0);
        ++lifted.skips;
      }
      branch = next;
    }
    if (approach && (x - entry.point).norm() <= 1e-12 * std::max(1.0, entry.point.norm())) approach = false;
    Eigen::VectorXd q = blending() ? Eigen::VectorXd(branch + offset * (blend_left / blend_total))
                                   : branch;
    if (i == 0 && q0 != nullptr) q = *q0;
    const std::string where = "sample " + std::to_string(i) + " at " + PointText(x);
    if ((!approach || i == 0) && i > 0 && !regions_.IsSafe(x)) {
      lifted.failure = where + " is outside the safe area";
      return lifted;
    }
    int channel = -1;
    if (!WithinLimits(q, lower_, upper_, &channel)) {
      lifted.failure = where + " lifts outside the limits of channel " + lift_.data().channel_names[channel];
      return lifted;
    }
    lifted.configurations.push_back(q);
    lifted.on_branch.push_back(!blending() && !approach ? 1 : 0);
  }
  return lifted;
}

// The lifted samples into the plan, with the regions they pass through and
// the demonstration they follow.
void Planner::Store(const Lifted& lifted, int session, Plan* plan) const {
  const Eigen::Index total = static_cast<Eigen::Index>(lifted.points.size());
  plan->planning.resize(total, 2);
  plan->q.resize(total, lift_.channels());
  plan->region.assign(static_cast<std::size_t>(total), -1);
  plan->lifted = lifted.on_branch;
  for (Eigen::Index i = 0; i < total; ++i) {
    plan->planning.row(i) = lifted.points[i].transpose();
    plan->q.row(i) = lifted.configurations[i].transpose();
    plan->region[i] = regions_.Locate(lifted.points[i]);
  }
  if (lifted.skips > 0) {
    plan->reason += std::string(plan->reason.empty() ? "" : "; ") + "follows " +
                    lift_.data().session_ids[session] + ", skipping ahead " +
                    Counted(lifted.skips, "time", "times");
  } else {
    plan->reason += std::string(plan->reason.empty() ? "" : "; ") + "follows " +
                    lift_.data().session_ids[session];
  }
  for (std::int32_t r : plan->region) {
    if (r >= 0 && (plan->regions_visited.empty() || plan->regions_visited.back() != r)) {
      plan->regions_visited.push_back(r);
    }
  }
}

void Planner::Finish(Plan* plan) const {
  // Consecutive configurations that coincide (to 1e-9; a corner on a vertex, the start
  // on its own lift) would stand still for no time: drop them.
  // The start is always kept; at the end of the plan the last sample of
  // such a run replaces the first, so that the plan still ends at its
  // planning-space end (in the goal region).
  std::vector<Eigen::Index> keep;
  for (Eigen::Index i = 0; i < plan->q.rows(); ++i) {
    if (!keep.empty() && (plan->q.row(i) - plan->q.row(keep.back())).norm() <= 1e-9) {
      if (i + 1 == plan->q.rows() && keep.back() != 0) keep.back() = i;
      continue;
    }
    keep.push_back(i);
  }
  if (static_cast<Eigen::Index>(keep.size()) != plan->q.rows()) {
    Eigen::MatrixX2d planning(keep.size(), 2);
    Eigen::MatrixXd q(keep.size(), plan->q.cols());
    std::vector<std::int32_t> region;
    std::vector<std::uint8_t> lifted;
    for (std::size_t k = 0; k < keep.size(); ++k) {
      planning.row(k) = plan->planning.row(keep[k]);
      q.row(k) = plan->q.row(keep[k]);
      region.push_back(plan->region[keep[k]]);
      lifted.push_back(plan->lifted[keep[k]]);
    }
    plan->planning = std::move(planning);
    plan->q = std::move(q);
    plan->region = std::move(region);
    plan->lifted = std::move(lifted);
  }
  const Timing timing =
      TimeLaw(plan->q, velocity_limit_, options_.velocity_scale, options_.acceleration_limit);
  plan->time_s = timing.time_s;
  plan->max_acceleration = timing.max_acceleration;
  plan->duration_s = timing.time_s.size() > 0 ? timing.time_s(timing.time_s.size() - 1) : 0.0;
  const PathMetrics metrics = MeasurePath(plan->q, lower_, upper_);
  plan->margin = metrics.margin;
  plan->margin_fraction = metrics.margin_fraction;
  plan->path_length = metrics.path_length;
}

void ThrowIfNotSucceeded(const Plan& plan) {
  if (plan.succeeded()) return;
  if (plan.outcome == "refused") throw PlanRefused(plan.reason);
  throw PlanRefused("no safe plan: " + plan.reason);
}

PathMetrics MeasurePath(const Eigen::MatrixXd& q, const Eigen::VectorXd& lower,
                        const Eigen::VectorXd& upper) {
  PathMetrics m;
  m.margin = kNaN;
  m.margin_fraction = kNaN;
  for (Eigen::Index j = 0; j < q.cols(); ++j) {
    const double lo = j < lower.size() ? lower(j) : kNaN;
    const double hi = j < upper.size() ? upper(j) : kNaN;
    for (Eigen::Index i = 0; i < q.rows(); ++i) {
      double d = kNaN;
      if (std::isfinite(lo)) d = q(i, j) - lo;
      if (std::isfinite(hi)) d = std::isfinite(d) ? std::min(d, hi - q(i, j)) : hi - q(i, j);
      if (!std::isfinite(d)) continue;
      if (!(m.margin <= d)) m.margin = d;
      if (std::isfinite(lo) && std::isfinite(hi) && hi > lo) {
        const double f = d / (hi - lo);
        if (!(m.margin_fraction <= f)) m.margin_fraction = f;
      }
    }
  }
  for (Eigen::Index i = 1; i < q.rows(); ++i) m.path_length += (q.row(i) - q.row(i - 1)).norm();
  return m;
}

namespace {

// Seeded random safe cells (a partial Fisher-Yates shuffle, portable
// across libraries): `options.random_starts` of them, or every safe cell.
std::vector<int> RandomStartCells(const SafeSet& safe_set, const PlanOptions& options) {
  std::vector<int> safe_cells;
  for (int i = 0; i < static_cast<int>(safe_set.safe.size()); ++i) {
    if (safe_set.safe[i] != 0) safe_cells.push_back(i);
  }
  std::mt19937_64 rng(static_cast<std::uint64_t>(options.seed));
  const int random = std::min<int>(options.random_starts, static_cast<int>(safe_cells.size()));
  for (int i = 0; i < random; ++i) {
    const auto span = static_cast<std::uint64_t>(safe_cells.size() - i);
    std::swap(safe_cells[i], safe_cells[i + static_cast<int>(rng() % span)]);
  }
  safe_cells.resize(random);
  return safe_cells;
}

// Plans from every demonstration's first configuration, then from each
// random cell's centre.
std::vector<Plan> PlanEveryStart(const Planner& planner, const Trajectories& trajectories,
                                 const SafeSet& safe_set, const std::vector<int>& random_cells,
                                 Reporter& reporter) {
  std::vector<Plan> plans;
  const int demos = static_cast<int>(trajectories.sessions.size());
  const int random = static_cast<int>(random_cells.size());
  const int total = demos + random;
  for (int s = 0; s < demos; ++s) {
    const Session& session = trajectories.sessions[s];
    if (session.q.rows() == 0) continue;
    plans.push_back(planner.FromConfiguration(session.q.row(0).transpose(), "demonstration", session.id));
    reporter.Progress(double(s + 1) / std::max(total, 1), "planning from demonstration starts");
    if (reporter.Cancelled()) throw Cancelled();
  }
  for (int i = 0; i < random; ++i) {
    const int cell = random_cells[i];
    plans.push_back(
        planner.FromPoint(safe_set.grid.Centre(cell), "random-cell", "cell " + std::to_string(cell)));
    reporter.Progress(double(demos + i + 1) / std::max(total, 1), "planning from random safe cells");
    if (reporter.Cancelled()) throw Cancelled();
  }
  return plans;
}

// Joint-limit margins, path lengths and accelerations, one entry a path.
struct PathMeasures {
  std::vector<double> margin, fraction, length, accel;
};

// The plans' outcomes, and the measures of those that succeeded.
struct PlanTally {
  PathMeasures measures;
  long long succeeded = 0, refused = 0, failed = 0, samples = 0;
  nlohmann::json by_kind = nlohmann::json::object();
};

PlanTally TallyPlans(const std::vector<Plan>& plans) {
  PlanTally tally;
  for (const Plan& plan : plans) {
    if (!tally.by_kind.contains(plan.start_kind)) tally.by_kind[plan.start_kind] = nlohmann::json::object();
    auto& kind = tally.by_kind[plan.start_kind];
    kind["attempted"] = kind.value("attempted", 0) + 1;
    kind["succeeded"] = kind.value("succeeded", 0) + (plan.succeeded() ? 1 : 0);
    if (plan.succeeded()) {
      ++tally.succeeded;
      tally.samples += plan.samples();
      tally.measures.margin.push_back(plan.margin);
      tally.measures.fraction.push_back(plan.margin_fraction);
      tally.measures.length.push_back(plan.path_length);
      tally.measures.accel.push_back(plan.max_acceleration);
    } else if (plan.outcome == "refused") {
      ++tally.refused;
    } else {
      ++tally.failed;
    }
  }
  return tally;
}

PathMeasures MeasureDemonstrations(const Trajectories& trajectories) {
  const Eigen::VectorXd lower = trajectories.lower.size() == trajectories.channels()
                                    ? trajectories.lower
                                    : Eigen::VectorXd::Constant(trajectories.channels(), kNaN);
  const Eigen::VectorXd upper = trajectories.upper.size() == trajectories.channels()
                                    ? trajectories.upper
                                    : Eigen::VectorXd::Constant(trajectories.channels(), kNaN);
  PathMeasures demos;
  for (const Session& session : trajectories.sessions) {
    const PathMetrics m = MeasurePath(session.q, lower, upper);
    demos.margin.push_back(m.margin);
    demos.fraction.push_back(m.margin_fraction);
    demos.length.push_back(m.path_length);
    demos.accel.push_back(MaxAcceleration(session.q, session.time_s));
  }
  return demos;
}

// Each demonstration's plan against the demonstration itself (joint-space
// length after denoising), and the largest joint-space step between
// consecutive samples of the plans (the demonstrations' is the planner's,
// with their embedded paths sampled at the plans' planning-space spacing).
struct OwnDemonstrationComparison {
  std::vector<double> ratios;  // ascending
  double ratio_median = kNaN, ratio_max = kNaN;
  double plan_step = 0.0, demo_step = 0.0;
};

OwnDemonstrationComparison CompareWithOwnDemonstrations(const std::vector<Plan>& plans,
                                                        const Trajectories& trajectories,
                                                        const std::vector<double>& demo_length,
                                                        const Planner& planner) {
  OwnDemonstrationComparison cmp;
  std::vector<double>& ratios = cmp.ratios;
  for (const Plan& plan : plans) {
    if (!plan.succeeded()) continue;
    for (Eigen::Index i = 1; i < plan.q.rows(); ++i) {
      cmp.plan_step = std::max(cmp.plan_step, (plan.q.row(i) - plan.q.row(i - 1)).norm());
    }
    if (plan.start_kind != "demonstration") continue;
    for (std::size_t s = 0; s < trajectories.sessions.size(); ++s) {
      if (trajectories.sessions[s].id != plan.start_label) continue;
      if (demo_length[s] > 0.0) ratios.push_back(plan.path_length / demo_length[s]);
    }
  }
  cmp.demo_step = planner.demonstration_step();
  std::sort(ratios.begin(), ratios.end());
  if (!ratios.empty()) {
    cmp.ratio_median = 0.5 * (ratios[(ratios.size() - 1) / 2] + ratios[ratios.size() / 2]);
    cmp.ratio_max = ratios.back();
  }
  return cmp;
}

nlohmann::json PlanMetrics(const PlanTally& tally, const PathMeasures& demos,
                           const OwnDemonstrationComparison& cmp, const Planner& planner,
                           long long attempted) {
  const PathMeasures& plans = tally.measures;
  nlohmann::json metrics;
  const auto kind_counts = [&](const char* kind) {
    const nlohmann::json k = tally.by_kind.value(kind, nlohmann::json::object());
    return nlohmann::json{{"attempted", k.value("attempted", 0)}, {"succeeded", k.value("succeeded", 0)}};
  };
  metrics["demonstration_starts"] = kind_counts("demonstration");
  metrics["random_starts"] = kind_counts("random-cell");
  metrics["length_ratio_to_own_demonstration"] = {{"median", NumberOrNull(cmp.ratio_median)},
                                                  {"max", NumberOrNull(cmp.ratio_max)},
                                                  {"plans", static_cast<long long>(cmp.ratios.size())}};
  metrics["max_joint_step"] = {{"plans", cmp.plan_step}, {"demonstrations", cmp.demo_step}};
  metrics["joint_limits"] =
      std::isfinite(Smallest(demos.margin)) ? "from the robot model" : "no joint limits";
  metrics["attempted"] = attempted;
  metrics["succeeded"] = tally.succeeded;
  metrics["refused"] = tally.refused;
  metrics["failed"] = tally.failed;
  metrics["success_rate"] = NumberOrNull(attempted > 0 ? double(tally.succeeded) / attempted : kNaN);
  metrics["by_start_kind"] = tally.by_kind;
  metrics["policy"] = planner.options().policy;
  metrics["samples_checked"] = tally.samples;
  metrics["spacing"] = planner.spacing();
  metrics["start_tolerance"] = planner.start_tolerance();
  metrics["margin"] = {{"plans_mean", NumberOrNull(Mean(plans.margin))},
                       {"plans_min", NumberOrNull(Smallest(plans.margin))},
                       {"demonstrations_mean", NumberOrNull(Mean(demos.margin))},
                       {"demonstrations_min", NumberOrNull(Smallest(demos.margin))}};
  metrics["margin_fraction"] = {{"plans_mean", NumberOrNull(Mean(plans.fraction))},
                                {"plans_min", NumberOrNull(Smallest(plans.fraction))},
                                {"demonstrations_mean", NumberOrNull(Mean(demos.fraction))},
                                {"demonstrations_min", NumberOrNull(Smallest(demos.fraction))}};
  metrics["path_length"] = {{"plans_mean", NumberOrNull(Mean(plans.length))},
                            {"demonstrations_mean", NumberOrNull(Mean(demos.length))}};
  metrics["max_acceleration"] = {{"plans_max", NumberOrNull(Largest(plans.accel))},
                                 {"plans_mean", NumberOrNull(Mean(plans.accel))},
                                 {"demonstrations_mean", NumberOrNull(Mean(demos.accel))}};
  return metrics;
}

std::string PlanSummary(const PlanTally& tally, const PathMeasures& demos,
                        const OwnDemonstrationComparison& cmp, long long attempted, int demo_count,
                        int random) {
  const PathMeasures& plans = tally.measures;
  std::string summary = "planned " + WithThousands(tally.succeeded) + " of " +
                        Counted(attempted, "start", "starts") + " (" +
                        Counted(demo_count, "demonstration", "demonstrations") + ", " +
                        Counted(random, "random safe cell", "random safe cells") + ")";
  if (tally.refused > 0) summary += ", " + WithThousands(tally.refused) + " refused";
  if (tally.failed > 0) summary += ", " + WithThousands(tally.failed) + " failed";
  if (tally.succeeded > 0) {
    const double margin = Mean(plans.margin);
    summary += std::isfinite(margin) ? "; joint-limit margin mean " + Significant(margin, 3) +
                                           " (demonstrations " + Significant(Mean(demos.margin), 3) + ")"
                                     : "; no joint limits";
    summary += ", path length mean " + Significant(Mean(plans.length), 3) + " (demonstrations " +
               Significant(Mean(demos.length), 3) + ")";
    if (!cmp.ratios.empty()) {
      summary += ", length against the own demonstration median " + Significant(cmp.ratio_median, 3) +
                 ", max " + Significant(cmp.ratio_max, 3);
    }
    summary += ", largest joint step " + Significant(cmp.plan_step, 3) + " (demonstrations " +
               Significant(cmp.demo_step, 3) + ")";
  }
  return summary;
}

}  // namespace

Plans RunPlans(const Regions& regions, const LiftMapData& lift_data, const SafeSet& safe_set,
               const Trajectories& trajectories, const PlanOptions& options, Reporter& reporter) {
  const LiftMap lift(lift_data);
  const RegionMap region_map(regions);
  const Planner planner(region_map, lift, trajectories, options);
  if (safe_set.embedding != regions.embedding) {
    throw InputError("planning.embedding", "the safe set (" + safe_set.embedding +
                                               ") and the regions (" + regions.embedding +
                                               ") use different planning spaces");
  }
  Plans result;
  result.embedding = options.planning_embedding;
  result.channel_names = trajectories.channel_names;
  const std::vector<int> random_cells = RandomStartCells(safe_set, options);
  result.plans = PlanEveryStart(planner, trajectories, safe_set, random_cells, reporter);

  // Summary metrics against the demonstrations' own.
  const PlanTally tally = TallyPlans(result.plans);
  const PathMeasures demos = MeasureDemonstrations(trajectories);
  const OwnDemonstrationComparison cmp =
      CompareWithOwnDemonstrations(result.plans, trajectories, demos.length, planner);
  const long long attempted = static_cast<long long>(result.plans.size());
  result.metrics = PlanMetrics(tally, demos, cmp, planner, attempted);
  result.summary = PlanSummary(tally, demos, cmp, attempted, static_cast<int>(trajectories.sessions.size()),
                               static_cast<int>(random_cells.size()));
  reporter.Progress(1.0, "plans done");
  return result;
}

}  // namespace demoplan
