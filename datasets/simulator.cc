#include "datasets/simulator.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <sstream>

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include "common/error.h"
#include "datasets/bimanual.h"
#include "datasets/sim_common.h"
#include "datasets/skill_traits.h"
#include "datasets/strokes.h"
#include "robot/robot_model.h"

namespace demoplan {
namespace {

namespace fs = std::filesystem;
using sim::Header;
using sim::kPi;
using sim::Log;
using sim::MinJerk;
using sim::Random;
using sim::Tremor;
using sim::WriteCsv;

std::string Rel(const fs::path& target, const fs::path& base) { return sim::Rel(target.string(), base.string()); }

// --- inverse kinematics --------------------------------------------------

struct Pose {
  Eigen::Vector3d p;
  Eigen::Quaterniond r;
};

// Damped least squares on the model's Jacobian, with the remaining freedom
// pulled toward a preferred posture through the null-space projector.
class IkTracker {
 public:
  IkTracker(const RobotModel& model, int tool_link, const Eigen::Vector3d& tool_point,
            bool orientation)
      : model_(model), link_(tool_link), point_(tool_point), orientation_(orientation) {
    margin_lower_ = model.lower().array() + 0.03;
    margin_upper_ = model.upper().array() - 0.03;
  }
  Pose Forward(const Eigen::VectorXd& q) const {
    const Eigen::Isometry3d t = model_.LinkPose(q, link_);
    return {t * point_, Eigen::Quaterniond(t.linear())};
  }
  // A few iterations from q toward the target.
  Eigen::VectorXd Solve(Eigen::VectorXd q, const Pose& target, const Eigen::VectorXd& preferred,
                        double null_gain, int iterations = 8) const {
    const int rows = orientation_ ? 6 : 2;
    for (int it = 0; it < iterations; ++it) {
      const Pose now = Forward(q);
      Eigen::VectorXd error(rows);
      const Eigen::MatrixXd full = model_.Jacobian(q, link_, point_);
      Eigen::MatrixXd jacobian(rows, model_.dof());
      if (orientation_) {
        error.head<3>() = target.p - now.p;
        Eigen::Quaterniond turn = target.r * now.r.conjugate();
        if (turn.w() < 0) turn.coeffs() *= -1;  // the short way round
        const Eigen::AngleAxisd delta(turn);
        error.tail<3>() = delta.angle() * delta.axis();
        jacobian = full;
      } else {
        error = (target.p - now.p).head<2>();
        jacobian = full.topRows<2>();
      }
      const double damping2 = 1e-3;
      const Eigen::MatrixXd jjt =
          jacobian * jacobian.transpose() + damping2 * Eigen::MatrixXd::Identity(rows, rows);
      const Eigen::MatrixXd pinv = jacobian.transpose() * jjt.ldlt().solve(
                                                              Eigen::MatrixXd::Identity(rows, rows));
      const Eigen::MatrixXd null =
          Eigen::MatrixXd::Identity(model_.dof(), model_.dof()) - pinv * jacobian;
      // The null-space pull acts once per call: a call is one sample, so the
      // gain sets how many samples the posture takes to settle.
      Eigen::VectorXd step = pinv * error;
      if (it == 0) step += null * (null_gain * (preferred - q));
      const double largest = step.cwiseAbs().maxCoeff();
      if (largest > 0.05) step *= 0.05 / largest;
      q += step;
      q = q.cwiseMax(margin_lower_.matrix()).cwiseMin(margin_upper_.matrix());
      if (error.norm() < 1e-6) break;
    }
    return q;
  }

 private:
  const RobotModel& model_;
  int link_;
  Eigen::Vector3d point_;
  bool orientation_;
  Eigen::ArrayXd margin_lower_, margin_upper_;
};

Pose Interpolate(const Pose& a, const Pose& b, double s) {
  return {a.p + s * (b.p - a.p), a.r.slerp(s, b.r)};
}

// --- wam-touch3 ------------------------------------------------------------

struct Demonstrator {
  std::string id;
  std::string label;              // skill label in the manifest
  SkillProfile profile;
  double speed = 1.0;             // duration factor
  Eigen::VectorXd preferred;      // null-space posture
  Eigen::Vector3d habit_offset;   // where this person tends to put via-poses
};

// One session: the reference motion from IK, tremor on top, idle head and
// tail; the sensor model is applied when writing.
Log WamSession(const RobotModel& wam, const Demonstrator& who, const SimulateOptions& o,
               Random& rng, std::string* notes) {
  const int tool = wam.LinkIndex("wam_tool");
  const Eigen::Vector3d probe_tip(0, 0, 0.10);
  const IkTracker ik(wam, tool, probe_tip, true);
  const double dt = 1.0 / o.rate_hz;
  // The posture drifts toward the preferred one with a 0.8 s time constant.
  const double null_gain = dt / 0.8;
  const SkillProfile& p = who.profile;
  const double timing_spread = p.timing_spread;
  const double path_spread = p.path_spread;
  auto duration = [&](double nominal) {
    return nominal * who.speed * std::exp(rng.Normal(timing_spread));
  };

  // The task: three touch points in front of the robot, each with its own
  // probe orientation (tilted back, right and left of straight down); 1 and
  // 3 lie 11 cm apart. Each is the probe pose of a posture well inside the
  // joint limits, so that every demonstrator can reach it.
  const double touch_q[3][7] = {{-0.35, 0.9, 0.0, 1.6, 0.0, 0.9, 0.0},
                                {0.1, 0.55, 0.2, 1.55, -0.6, 1.0, 0.5},
                                {-0.15, 0.75, -0.3, 1.8, 0.5, 1.0, -0.3}};
  Pose touch_pose[3];
  for (int k = 0; k < 3; ++k) {
    touch_pose[k] = ik.Forward(Eigen::Map<const Eigen::VectorXd>(touch_q[k], 7));
  }

  Eigen::VectorXd q_start(7);
  q_start << 0.0, 0.05, 0.0, 2.45, 0.0, 0.55, 0.0;
  for (int j = 0; j < 7; ++j) q_start[j] += rng.Uniform(-o.start_spread_rad, o.start_spread_rad);
  Eigen::VectorXd q_goal(7);
  q_goal << 0.0, 0.35, 0.0, 2.15, 0.0, 0.65, 0.0;
  for (int j = 0; j < 7; ++j) q_goal[j] += rng.Normal(0.01);

  // Keyframes of the reference motion: Cartesian segments (IK-tracked),
  // dwells, and a final joint-space segment to the goal posture.
  struct Segment {
    enum Kind { kCartesian, kDwell, kJoint } kind;
    Pose to;
    double duration_s;
    bool transit;  // between touches: where excursions may happen
  };
  std::vector<Segment> segments;
  int hesitations = 0, overshoots = 0, excursions = 0;
  auto add_cartesian = [&](const Pose& from, const Pose& to, double nominal, bool transit) {
    if (transit && p.hesitation_probability > 0 && rng.Chance(p.hesitation_probability)) {
      // Stop part-way, pause, go on.
      const Pose mid = Interpolate(from, to, rng.Uniform(0.3, 0.7));
      segments.push_back({Segment::kCartesian, mid, duration(nominal * 0.6), false});
      segments.push_back({Segment::kDwell, mid, rng.Uniform(0.25, 0.6), false});
      segments.push_back({Segment::kCartesian, to, duration(nominal * 0.6), transit});
      ++hesitations;
    } else {
      segments.push_back({Segment::kCartesian, to, duration(nominal), transit});
    }
  };
  Pose current = ik.Forward(q_start);
  const double m = o.motion_s / 3.9;  // the nominal durations below add up to 3.9 s
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d dir = touch_pose[k].r * Eigen::Vector3d::UnitZ();
    const Eigen::Quaterniond r =
        touch_pose[k].r * Eigen::AngleAxisd(rng.Normal(p.orientation_spread), Eigen::Vector3d::UnitZ());
    Eigen::Vector3d spread(rng.Normal(path_spread), rng.Normal(path_spread), rng.Normal(path_spread));
    const Pose approach{touch_pose[k].p - 0.06 * dir + who.habit_offset + spread, r};
    const Pose touch{touch_pose[k].p + Eigen::Vector3d(rng.Normal(0.002), rng.Normal(0.002),
                                                  rng.Normal(0.002)),
                     r};
    add_cartesian(current, approach, (k == 0 ? 0.7 : 0.5) * m, true);
    if (p.overshoot_probability > 0 && rng.Chance(p.overshoot_probability)) {
      // Past the point sideways, then back onto it.
      Eigen::Vector3d side = dir.cross(Eigen::Vector3d(rng.Normal(), rng.Normal(), rng.Normal()));
      side = side.normalized() * rng.Uniform(0.03, 0.05);
      segments.push_back({Segment::kCartesian, {touch.p + side, r}, duration(0.2 * m), false});
      segments.push_back({Segment::kCartesian, touch, duration(0.3 * m), false});
      ++overshoots;
    } else {
      segments.push_back({Segment::kCartesian, touch, duration(0.2 * m), false});
    }
    segments.push_back({Segment::kDwell, touch, duration(0.15 * m), false});
    segments.push_back({Segment::kCartesian, approach, duration(0.15 * m), false});
    current = approach;
  }
  segments.push_back({Segment::kJoint, current, duration(0.7 * m), false});

  // Roll the reference motion out sample by sample.
  Log log;
  Tremor tremor(7, p.tremor, 0.06, dt);
  const double idle_head = std::max(0.0, o.idle_head_s + rng.Uniform(-0.5, 0.5));
  const double idle_tail = std::max(0.0, o.idle_tail_s + rng.Uniform(-0.5, 0.5));
  double t = 0;
  auto emit = [&](const Eigen::VectorXd& q, bool hand_on) {
    log.time_s.push_back(t);
    log.q.push_back(hand_on ? Eigen::VectorXd(q + tremor.Next(rng)) : q);
    t = log.time_s.size() * dt;
  };
  while (t < idle_head) emit(q_start, false);
  Eigen::VectorXd q = q_start;
  Pose from = ik.Forward(q);
  for (const Segment& seg : segments) {
    const int steps = std::max(1, static_cast<int>(std::lround(seg.duration_s / dt)));
    const Eigen::VectorXd q_from = q;
    for (int i = 1; i <= steps; ++i) {
      const double s = MinJerk(static_cast<double>(i) / steps);
      Eigen::VectorXd shown;
      if (seg.kind == Segment::kJoint) {
        q = q_from + s * (q_goal - q_from);
        shown = q;
      } else if (seg.kind == Segment::kDwell) {
        q = ik.Solve(q, seg.to, who.preferred, null_gain, 2);
        shown = q;
      } else {
        q = ik.Solve(q, Interpolate(from, seg.to, s), who.preferred, null_gain);
        shown = q;
      }
      emit(shown, true);
    }
    if (seg.transit && p.excursion_probability > 0 && rng.Chance(p.excursion_probability)) {
      // A needless excursion: the redundant or wrist joint nearest a limit
      // swings most of the way to it and back, at up to 2 rad/s, while the
      // hand otherwise holds still.
      int joint = 0;
      double nearest = std::numeric_limits<double>::infinity(), toward = 0;
      for (int j : {0, 2, 4, 6}) {
        const double up = wam.upper()[j] - 0.05 - q[j], down = wam.lower()[j] + 0.05 - q[j];
        const double gap = std::min(std::abs(up), std::abs(down));
        if (gap < nearest) {
          nearest = gap;
          joint = j;
          toward = std::abs(up) < std::abs(down) ? up : down;
        }
      }
      const double amplitude =
          std::clamp(toward * rng.Uniform(0.6, 0.9), -1.0, 1.0);
      const double seconds = std::max(0.6, std::abs(amplitude) * kPi / 2.0);
      const int excursion_steps = static_cast<int>(std::lround(seconds / dt));
      for (int i = 1; i <= excursion_steps; ++i) {
        q = ik.Solve(q, seg.to, who.preferred, null_gain, 2);
        Eigen::VectorXd shown = q;
        const double bump = std::sin(kPi * static_cast<double>(i) / excursion_steps);
        shown[joint] = std::clamp(shown[joint] + amplitude * bump * bump, wam.lower()[joint] + 0.02,
                                  wam.upper()[joint] - 0.02);
        emit(shown, true);
      }
      ++excursions;
    }
    from = seg.kind == Segment::kJoint ? ik.Forward(q) : seg.to;
  }
  const double motion_end = t;
  while (t < motion_end + idle_tail) emit(q_goal, false);
  std::ostringstream n;
  n << who.label << " demonstrator; hesitations: " << hesitations << ", overshoots: " << overshoots
    << ", excursions toward joint limits: " << excursions;
  *notes = n.str();
  return log;
}

// One wam-touch3 dataset of the given groups; `levels` (lowest first) and
// per-session ratings go into the manifest when given.
SimulateResult SimulateWam(const SimulateOptions& o, const fs::path& out, const std::vector<SkillGroup>& groups,
                           const std::vector<std::string>& levels, const std::string& description,
                           bool ratings) {
  const std::string urdf = o.robot_urdf.empty() ? DefaultRobotUrdf(o.scenario) : o.robot_urdf;
  const RobotModel wam = RobotModel::Load(urdf);
  if (wam.LinkIndex("wam_tool") < 0 || wam.dof() != 7) {
    throw InputError(urdf, "wam-touch3 needs the 7-joint WAM model with a 'wam_tool' link");
  }
  Random rng(static_cast<std::uint64_t>(o.seed));
  std::vector<Demonstrator> people;
  std::vector<double> rating_mean;
  for (std::size_t group = 0; group < groups.size(); ++group) {
    const SkillGroup& g = groups[group];
    for (int k = 0; k < g.count; ++k) {
      Random r = rng.Child(100 * group + k);
      Demonstrator d;
      d.id = g.id_prefix + std::to_string(k + 1);
      d.label = g.label;
      d.profile = g.profile;
      d.speed = g.profile.slowdown * std::exp(r.Normal(g.profile.speed_spread));
      d.preferred.resize(7);
      d.preferred << 0.0, 0.6, 0.0, 1.7, 0.0, 0.6, 0.0;
      for (int j = 0; j < 7; ++j) d.preferred[j] += r.Normal(g.profile.posture_spread);
      const double habit = g.profile.habit;
      d.habit_offset = Eigen::Vector3d(r.Normal(habit), r.Normal(habit), r.Normal(habit));
      people.push_back(d);
      rating_mean.push_back(g.rating_mean);
    }
  }
  fs::create_directories(out / "sessions");
  SimulateResult result;
  std::ostringstream yaml;
  yaml << Header(o, description) << "task: touch3\n";
  if (!levels.empty()) yaml << "skill_levels: " << SkillLevelsYaml(levels) << "\n";
  yaml << "robot_urdf: " << Rel(urdf, out) << "\n"
       << "channels:\n";
  for (const auto& name : wam.joint_names()) yaml << "  - {name: " << name << ", unit: rad}\n";
  yaml << "sessions:\n";
  SessionRatings rater(o.seed);
  for (const auto& who : people) {
    const std::size_t index = &who - people.data();
    Random per_person = rng.Child(1000 + index);
    rater.NextPerson();
    for (int s = 0; s < o.sessions; ++s) {
      Random r = per_person.Child(s);
      std::string notes;
      const Log log = WamSession(wam, who, o, r, &notes);
      const std::string file = "sessions/" + who.id + "_s" + std::to_string(s + 1) + ".csv";
      WriteCsv((out / file).string(), wam.joint_names(), log, o, r);
      result.files.push_back(file);
      result.samples += static_cast<long>(log.q.size());
      yaml << "  - {file: " << file << ", demonstrator: " << who.id << ", skill: " << who.label;
      if (ratings) yaml << ", rating: " << rater.Next(rating_mean[index]);
      yaml << ", notes: \"" << notes << "\"}\n";
    }
  }
  std::ofstream(out / "dataset.yaml", std::ios::binary | std::ios::trunc) << yaml.str();
  result.files.insert(result.files.begin(), "dataset.yaml");
  return result;
}

std::vector<SkillGroup> WamTouchGroups(const SimulateOptions& o) {
  return {{"experienced", "expert", o.experienced, ExperiencedProfile(o), 0.0},
          {"inexperienced", "novice", o.inexperienced, InexperiencedProfile(o), 0.0}};
}

// --- planar-slot -------------------------------------------------------------

// A Catmull-Rom curve through the via points, parameter u in [0, n-1].
Eigen::Vector2d CatmullRom(const std::vector<Eigen::Vector2d>& p, double u) {
  const int n = static_cast<int>(p.size());
  const int i = std::clamp(static_cast<int>(std::floor(u)), 0, n - 2);
  const double s = u - i;
  const Eigen::Vector2d p0 = p[std::max(i - 1, 0)], p1 = p[i], p2 = p[i + 1],
                        p3 = p[std::min(i + 2, n - 1)];
  return 0.5 * ((2 * p1) + (-p0 + p2) * s + (2 * p0 - 5 * p1 + 4 * p2 - p3) * s * s +
                (-p0 + 3 * p1 - 3 * p2 + p3) * s * s * s);
}

double PathLength(const std::vector<Eigen::Vector2d>& p) {
  double length = 0;
  for (std::size_t i = 1; i < p.size(); ++i) length += (p[i] - p[i - 1]).norm();
  return length;
}

SimulateResult SimulatePlanar(const SimulateOptions& o, const fs::path& out, bool obstacle) {
  const std::string urdf = o.robot_urdf.empty() ? DefaultRobotUrdf(o.scenario) : o.robot_urdf;
  const RobotModel arm = RobotModel::Load(urdf);
  const int tool = arm.LinkIndex("planar_tool");
  if (tool < 0 || arm.dof() != 2) {
    throw InputError(urdf, "planar-slot needs the two-joint planar arm with a 'planar_tool' link");
  }
  const IkTracker ik(arm, tool, Eigen::Vector3d::Zero(), false);
  const double dt = 1.0 / o.rate_hz;
  // The workspace: the slot's mouth and bottom near the top, the obstacle
  // (a disc) in the middle.
  const Eigen::Vector2d mouth(0.0, 0.70), bottom(0.0, 0.84);
  const Eigen::Vector2d obstacle_centre(0.0, 0.52);
  const double obstacle_radius = 0.08;
  const double pass_x = obstacle_radius + 0.09;  // the cursor clears the disc by 9 cm
  Random rng(static_cast<std::uint64_t>(o.seed));

  fs::create_directories(out / "sessions");
  SimulateResult result;
  std::ostringstream yaml;
  const std::string slot = "a slot near the top (slot mouth at (0, 0.70) m, bottom at (0, 0.84) m)";
  yaml << Header(o, obstacle ? "planar two-link arm, mouse-drag demonstrations from a common start "
                               "area below a disc obstacle of radius 0.08 m at (0, 0.52) m into " +
                                   slot + "; direct drags, half passing the obstacle on the left, "
                                   "half on the right"
                             : "planar two-link arm, mouse-drag demonstrations from random places "
                               "near the bottom of the workspace into " + slot +
                                   "; two styles, direct and stepwise")
       << "task: " << (obstacle ? "slot-around-obstacle" : "slot") << "\n"
       << "robot_urdf: " << Rel(urdf, out) << "\n"
       << "channels:\n";
  for (const auto& name : arm.joint_names()) yaml << "  - {name: " << name << ", unit: rad}\n";
  yaml << "sessions:\n";
  // Around the obstacle one style, direct, twice as many drags: two
  // styles would give ST-Isomap's first two axes to progress and style,
  // folding the two sides of the obstacle onto one another.
  const char* styles[2] = {"direct", "stepwise"};
  const int style_count = obstacle ? 1 : 2;
  const int sessions_per_style = obstacle ? 2 * o.sessions_per_style : o.sessions_per_style;
  for (int style = 0; style < style_count; ++style) {
    for (int s = 0; s < sessions_per_style; ++s) {
      Random r = rng.Child(100 * style + s);
      const double side = s % 2 == 0 ? -1.0 : 1.0;
      // Around the obstacle the drags start together below it, part to
      // either side and meet again at the slot: the demonstrated area
      // closes around the obstacle (a hole), as the paper describes.
      const double start_x = obstacle ? r.Uniform(-0.05, 0.05) : r.Uniform(-0.35, 0.35);
      const double start_y = obstacle ? r.Uniform(0.24, 0.30) : r.Uniform(0.30, 0.40);
      const Eigen::Vector2d start(start_x, start_y);
      // Via points of the cursor; each leg of a stepwise drag ends at rest.
      std::vector<std::vector<Eigen::Vector2d>> legs;
      if (style == 0) {
        std::vector<Eigen::Vector2d> via{start};
        if (obstacle) {
          via.push_back({side * (pass_x + r.Uniform(0.0, 0.04)), obstacle_centre.y() + r.Normal(0.02)});
        } else {
          via.push_back({0.5 * start.x() + r.Normal(0.03), 0.5 * (start.y() + mouth.y())});
        }
        via.push_back(mouth - Eigen::Vector2d(0, 0.06));
        via.push_back(mouth);
        via.push_back(bottom);
        legs.push_back(via);
      } else {
        legs.push_back({start, {0.0, start.y()}});
        legs.push_back({legs.back().back(), mouth});
        legs.push_back({mouth, bottom});
      }
      // Roll out: each leg a Catmull-Rom curve with minimum-jerk timing,
      // the cursor quantised to pixels, hand jitter on the cursor.
      Log log;
      Tremor jitter(2, o.cursor_jitter_m, 0.04, dt);
      double t = 0;
      // Start: elbow-up solution of the start position.
      Eigen::VectorXd q(2);
      q << 0.3, 1.8;
      q = ik.Solve(q, {Eigen::Vector3d(start.x(), start.y(), 0), Eigen::Quaterniond::Identity()},
                   q, 0.0, 200);
      auto track = [&](const Eigen::Vector2d& cursor) {
        const Eigen::Vector2d pixel = (cursor / o.pixel_m).array().round().matrix() * o.pixel_m;
        q = ik.Solve(q, {Eigen::Vector3d(pixel.x(), pixel.y(), 0), Eigen::Quaterniond::Identity()},
                     q, 0.0);
        log.time_s.push_back(t);
        log.q.push_back(q);
        t = log.time_s.size() * dt;
      };
      const double idle_head = std::max(0.0, o.idle_head_s + r.Uniform(-0.5, 0.5));
      while (t < idle_head) track(start);
      const double speed = o.cursor_speed_m_s * std::exp(r.Normal(0.1));
      for (const auto& leg : legs) {
        const double seconds = std::max(0.3, PathLength(leg) / speed * 1.6);
        const int steps = static_cast<int>(std::lround(seconds / dt));
        for (int i = 1; i <= steps; ++i) {
          const double u = MinJerk(static_cast<double>(i) / steps) * (leg.size() - 1);
          const Eigen::VectorXd shake = jitter.Next(r);
          track(CatmullRom(leg, u) + Eigen::Vector2d(shake[0], shake[1]));
        }
        if (style == 1) {
          const double pause = r.Uniform(0.1, 0.3);
          const double until = t + pause;
          while (t < until) track(leg.back());
        }
      }
      const double idle_tail = std::max(0.0, o.idle_tail_s + r.Uniform(-0.5, 0.5));
      const double end = t + idle_tail;
      while (t < end) track(bottom);

      const std::string id = std::string(styles[style]) + "_" + (s + 1 < 10 ? "0" : "") +
                             std::to_string(s + 1);
      const std::string file = "sessions/" + id + ".csv";
      WriteCsv((out / file).string(), arm.joint_names(), log, o, r);
      result.files.push_back(file);
      result.samples += static_cast<long>(log.q.size());
      yaml << "  - {file: " << file << ", demonstrator: " << styles[style] << "_user"
           << ", skill: " << styles[style] << ", notes: \"" << styles[style] << " drag"
           << (obstacle ? (side < 0 ? ", left of the obstacle" : ", right of the obstacle") : "")
           << "\"}\n";
    }
  }
  std::ofstream(out / "dataset.yaml", std::ios::binary | std::ios::trunc) << yaml.str();
  result.files.insert(result.files.begin(), "dataset.yaml");
  return result;
}

}  // namespace

bool SimulateOptions::Check(std::string* error) const {
  const bool planar = scenario == "planar-slot" || scenario == "planar-slot-obstacle";
  const int demonstrators = experienced + inexperienced + (scenario == "wam-touch3" ? 0 : intermediate);
  return SimulateParams().Check(*this, error) &&
         OptionRule(planar || demonstrators > 0, error,
                    "simulate.experienced + simulate.inexperienced = 0: at least one demonstrator");
}

const ParamTable<SimulateOptions>& SimulateParams() {
  using O = SimulateOptions;
  static const ParamTable<O> table =
      ParamTable<O>("simulate")
          .Choice("scenario", &O::scenario,
                  {"wam-touch3", "planar-slot", "planar-slot-obstacle", "wam-traits", "bimanual-transfer",
                   "strokes"},
                  "which dataset to simulate")
          .Double("start_spread_rad", &O::start_spread_rad, 0, 1.5,
                  "wam-touch3: each joint of the start posture within +- this of the nominal (rad)")
          .Choice("shape", &O::shape, StrokeShapes(), "strokes: the shape written")
          .Int("stroke_sessions", &O::stroke_sessions, 1, 1000,
               "strokes: demonstrations of the shape")
          .Int("seed", &O::seed, 0, 2147483647, "random seed; the same seed writes the same files")
          .Double("rate_hz", &O::rate_hz, 10, 1000, "logging rate (Hz)")
          .Double("idle_head_s", &O::idle_head_s, 0, 60,
                  "mean idle time before the motion (s; varies by +-0.5 s)")
          .Double("idle_tail_s", &O::idle_tail_s, 0, 60,
                  "mean idle time after the motion (s; varies by +-0.5 s)")
          .Double("encoder_step_rad", &O::encoder_step_rad, 1e-9, 0.1,
                  "joint encoder resolution (rad); values are multiples of it")
          .Double("sensor_noise_rad", &O::sensor_noise_rad, 0, 0.1,
                  "standard deviation of Gaussian sensor noise (rad)")
          .Int("experienced", &O::experienced, 0, 100, "wam-touch3: experienced demonstrators")
          .Int("inexperienced", &O::inexperienced, 0, 100,
               "wam-touch3: inexperienced demonstrators")
          .Int("sessions", &O::sessions, 1, 100, "wam-touch3: sessions per demonstrator")
          .Double("tremor_experienced_rad", &O::tremor_experienced_rad, 0, 0.5,
                  "wam-touch3: hand tremor of experienced demonstrators (rad)")
          .Double("tremor_inexperienced_rad", &O::tremor_inexperienced_rad, 0, 0.5,
                  "wam-touch3: hand tremor of inexperienced demonstrators (rad)")
          .Double("timing_spread_experienced", &O::timing_spread_experienced, 0, 2,
                  "wam-touch3: log-normal spread of experienced segment durations")
          .Double("timing_spread_inexperienced", &O::timing_spread_inexperienced, 0, 2,
                  "wam-touch3: log-normal spread of inexperienced segment durations")
          .Double("path_spread_experienced_m", &O::path_spread_experienced_m, 0, 0.5,
                  "wam-touch3: spread of experienced via-poses (m)")
          .Double("path_spread_inexperienced_m", &O::path_spread_inexperienced_m, 0, 0.5,
                  "wam-touch3: spread of inexperienced via-poses (m)")
          .Double("hesitation_probability", &O::hesitation_probability, 0, 1,
                  "wam-touch3: chance an inexperienced transit stops part-way and restarts")
          .Double("overshoot_probability", &O::overshoot_probability, 0, 1,
                  "wam-touch3: chance an inexperienced touch overshoots and is corrected")
          .Double("excursion_probability", &O::excursion_probability, 0, 1,
                  "wam-touch3: chance an inexperienced transit swings a joint toward its limit")
          .Double("motion_s", &O::motion_s, 0.5, 600,
                  "wam-touch3: nominal motion time of an experienced demonstrator (s)")
          .Double("inexperienced_slowdown", &O::inexperienced_slowdown, 0.1, 10,
                  "wam-touch3: how much longer the inexperienced take")
          .Int("sessions_per_style", &O::sessions_per_style, 1, 1000,
               "planar-slot: sessions of each style (direct, stepwise); planar-slot-obstacle: "
               "twice this many direct drags, alternating sides")
          .Double("cursor_speed_m_s", &O::cursor_speed_m_s, 0.01, 10,
                  "planar-slot: mean cursor speed (m/s)")
          .Double("pixel_m", &O::pixel_m, 1e-6, 0.1, "planar-slot: cursor resolution (m)")
          .Double("cursor_jitter_m", &O::cursor_jitter_m, 0, 0.1,
                  "planar-slot: hand jitter on the cursor (m)")
          .Choice("traits", &O::traits, {"all", "timing", "path", "tremor"},
                  "wam-traits, bimanual-transfer: the skill traits that differ between the groups "
                  "(drawn from ranges by the seed; the others are drawn once for both)")
          .Int("intermediate", &O::intermediate, 0, 100,
               "wam-traits, bimanual-transfer: demonstrators between the two groups (level intermediate)")
          .String("robot_urdf", &O::robot_urdf,
                  "robot model; empty: the project's model for the scenario");
  return table;
}

SkillProfile ExperiencedProfile(const SimulateOptions& o) {
  SkillProfile p;
  p.tremor = o.tremor_experienced_rad;
  p.timing_spread = o.timing_spread_experienced;
  p.speed_spread = 0.05;
  p.path_spread = o.path_spread_experienced_m;
  p.habit = 0.005;
  p.posture_spread = 0.05;
  p.orientation_spread = 0.03;
  return p;
}

SkillProfile InexperiencedProfile(const SimulateOptions& o) {
  SkillProfile p;
  p.tremor = o.tremor_inexperienced_rad;
  p.timing_spread = o.timing_spread_inexperienced;
  p.slowdown = o.inexperienced_slowdown;
  p.speed_spread = 0.12;
  p.path_spread = o.path_spread_inexperienced_m;
  p.habit = 0.03;
  p.posture_spread = 0.35;
  p.orientation_spread = 0.15;
  p.hesitation_probability = o.hesitation_probability;
  p.overshoot_probability = o.overshoot_probability;
  p.excursion_probability = o.excursion_probability;
  return p;
}

std::string DefaultRobotUrdf(const std::string& scenario) {
  const fs::path robots = fs::path(DEMOPLAN_DATASETS_DIR) / "robots";
  return (scenario.rfind("wam", 0) == 0 ? robots / "wam7" / "wam7.urdf"
                                   : robots / "planar2" / "planar2.urdf")
      .string();
}

SimulateResult Simulate(const SimulateOptions& options, const std::string& out_dir) {
  std::string error;
  if (!options.Check(&error)) throw InputError("simulate", error);
  const fs::path out(out_dir);
  std::error_code ec;
  fs::create_directories(out, ec);
  if (ec) throw InputError(out_dir, "cannot create the output folder: " + ec.message());
  SimulateResult result;
  if (options.scenario == "strokes") {
    result = SimulateStrokes(options, out_dir);
  } else if (options.scenario == "wam-touch3") {
    result = SimulateWam(options, out, WamTouchGroups(options), {},
                         "Barrett WAM 7-DOF, touch 3 nearby points in sequence with the tool in a "
                         "different orientation at each, then rest at a goal posture; " +
                             std::to_string(options.experienced) + " experienced and " +
                             std::to_string(options.inexperienced) + " inexperienced demonstrators",
                         false);
  } else if (options.scenario == "wam-traits") {
    const TraitDraw draw = DrawSkillTraits(options, TraitUnits::kWam);
    result = SimulateWam(options, out, draw.groups, draw.levels,
                         "Barrett WAM 7-DOF touching 3 points (as wam-touch3); " + draw.description, true);
  } else if (options.scenario == "bimanual-transfer") {
    result = SimulateBimanual(options, out);
  } else {
    result = SimulatePlanar(options, out, options.scenario == "planar-slot-obstacle");
  }
  result.summary = "wrote " + std::to_string(result.files.size() - 1) + " sessions (" +
                   std::to_string(result.samples) + " samples at " +
                   std::to_string(static_cast<int>(options.rate_hz)) + " Hz) to " + out_dir;
  return result;
}

}  // namespace demoplan
