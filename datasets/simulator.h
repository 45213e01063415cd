#ifndef DEMOPLAN_DATASETS_SIMULATOR_H_
#define DEMOPLAN_DATASETS_SIMULATOR_H_

#include <string>
#include <vector>

#include "common/params.h"

namespace demoplan {

// The demonstration simulator behind `demoplan simulate`: it writes a
// dataset folder (dataset.yaml and CSV sessions) of synthetic kinesthetic
// demonstrations, byte for byte the same for the same options.
//
// Scenarios:
//  - wam-touch3: the paper's WAM task. From varied start postures the arm
//    reaches out to touch 3 nearby points in sequence, the tool in a
//    different orientation at each, then comes to rest at a goal posture.
//    Motions are damped-least-squares inverse kinematics (null-space pull
//    toward a preferred posture) along via-poses with minimum-jerk timing.
//  - planar-slot: a planar two-link arm whose tool follows a mouse cursor
//    dragged from a random place near the bottom of the workspace into a
//    slot near the top (the paper's figure 3), in two styles: one smooth
//    sweep ("direct") or deliberate axis-aligned drags ("stepwise").
//  - planar-slot-obstacle: the same with a round obstacle in the middle,
//    direct drags only. They start together below it; half pass it on the
//    left, half on the right, and they meet again at the slot, so the
//    demonstrated area has a hole.
//  - wam-traits: wam-touch3 with each group's skill traits drawn from
//    ranges by the seed (datasets/skill_traits.h); `traits` says which
//    traits tell the groups apart.
//  - bimanual-transfer: two tool tips (6 position channels, no robot
//    model) hand an object from one to the other in four sub-tasks
//    (datasets/bimanual.h); traits drawn as for wam-traits, optional
//    intermediate demonstrators, and a rating per session.
struct SimulateOptions {
  std::string scenario = "wam-touch3";
  int seed = 1;

  // Logging: rate, idle time (hand off, arm still) before and after the
  // motion, joint encoder resolution and Gaussian sensor noise.
  double rate_hz = 100.0;
  double idle_head_s = 1.5;
  double idle_tail_s = 1.5;
  double encoder_step_rad = 5e-5;
  double sensor_noise_rad = 1e-4;

  // wam-touch3: demonstrators per skill level and sessions per demonstrator.
  int experienced = 3;
  int inexperienced = 3;
  int sessions = 2;
  // Hand tremor (rad, standard deviation of band-limited joint noise).
  double tremor_experienced_rad = 3e-4;
  double tremor_inexperienced_rad = 2e-3;
  // Relative spread of segment durations between and within sessions.
  double timing_spread_experienced = 0.05;
  double timing_spread_inexperienced = 0.25;
  // Spread of via-poses (m) away from the touch points themselves.
  double path_spread_experienced_m = 0.01;
  double path_spread_inexperienced_m = 0.05;
  // Inexperienced demonstrators: chances per segment of a hesitation (a
  // stop and restart), an overshoot corrected afterwards, and a needless
  // excursion of a redundant joint toward its limit.
  double hesitation_probability = 0.5;
  double overshoot_probability = 0.6;
  double excursion_probability = 0.5;
  // Duration of the motion of an experienced demonstrator (s); the
  // inexperienced take inexperienced_slowdown times as long, before
  // hesitations and corrections.
  double motion_s = 3.4;
  double inexperienced_slowdown = 1.3;

  // planar-slot: sessions per style (planar-slot-obstacle: twice as many
  // direct drags), cursor speed (m/s), pixel size (m) and hand jitter (m).
  int sessions_per_style = 10;
  double cursor_speed_m_s = 0.35;
  double pixel_m = 0.001;
  double cursor_jitter_m = 0.001;

  // wam-traits, bimanual-transfer: which traits differ between the groups
  // ("all", "timing", "path" or "tremor"; the others are drawn once for
  // both), and demonstrators between the two groups (bimanual-transfer).
  std::string traits = "all";
  int intermediate = 0;

  // wam-touch3: spread of the start posture, each joint uniform within
  // +-start_spread_rad of the nominal one (wider: sessions that start far
  // apart in joint space and cross).
  double start_spread_rad = 0.25;

  // strokes (datasets/strokes.h): the shape and how many demonstrations.
  std::string shape = "s";
  int stroke_sessions = 7;

  // The robot model (URDF); "" uses the project's model of the scenario
  // (datasets/robots/wam7/wam7.urdf or datasets/robots/planar2/planar2.urdf).
  std::string robot_urdf;

  bool Check(std::string* error) const;
};

const ParamTable<SimulateOptions>& SimulateParams();

// What tells demonstrators of one skill group apart from another in the
// simulated motions; units as the scenario's channels (wam: rad and m;
// bimanual-transfer: m).
struct SkillProfile {
  double tremor = 0;              // band-limited hand tremor, standard deviation
  double timing_spread = 0;       // log-normal spread of segment durations
  double slowdown = 1;            // duration factor of the group
  double speed_spread = 0;        // log-normal spread of a person's pace
  double path_spread = 0;         // spread of via-points about the task's (m)
  double habit = 0;               // a person's habitual via-point offset (m)
  double posture_spread = 0;      // wam: preferred posture (rad); bimanual: home position (m)
  double orientation_spread = 0;  // wam: probe twist at a touch (rad)
  // Chances per segment of a hesitation (stop and restart), an overshoot
  // corrected afterwards, and a needless excursion (wam: a redundant joint
  // toward its limit; bimanual: the idle tool wandering).
  double hesitation_probability = 0;
  double overshoot_probability = 0;
  double excursion_probability = 0;
};

// The wam-touch3 groups as the options describe them.
SkillProfile ExperiencedProfile(const SimulateOptions& options);
SkillProfile InexperiencedProfile(const SimulateOptions& options);

// What Simulate wrote.
struct SimulateResult {
  std::vector<std::string> files;  // relative to the output folder
  long samples = 0;
  std::string summary;
};

// Writes the scenario's dataset into out_dir (created if needed; existing
// files of the same names are replaced). Throws InputError for bad options
// or an unwritable folder.
SimulateResult Simulate(const SimulateOptions& options, const std::string& out_dir);

// The project's model for a scenario, as an absolute path.
std::string DefaultRobotUrdf(const std::string& scenario);

}  // namespace demoplan

#endif  // DEMOPLAN_DATASETS_SIMULATOR_H_
