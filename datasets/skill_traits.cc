#include "datasets/skill_traits.h"
#include "common/format.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace demoplan {
namespace {

struct Range {
  double lo, hi;
};

// Each trait's range for experienced and inexperienced groups where it
// differs, and the range both share where it does not.
struct TraitRanges {
  Range experienced, inexperienced, shared;
};

struct UnitRanges {
  // timing
  TraitRanges timing_spread, slowdown, hesitation;
  // path
  TraitRanges path_spread, habit, posture, orientation, overshoot, excursion;
  // tremor
  TraitRanges tremor;
  Range speed_spread;  // a person's pace: no skill trait
};

const UnitRanges& RangesFor(TraitUnits units) {
  static const UnitRanges wam = {
      {{0.03, 0.08}, {0.15, 0.35}, {0.05, 0.25}},
      {{1.0, 1.0}, {1.15, 1.5}, {1.0, 1.3}},
      {{0.0, 0.1}, {0.3, 0.7}, {0.0, 0.4}},
      {{0.005, 0.015}, {0.03, 0.07}, {0.01, 0.04}},
      {{0.003, 0.008}, {0.02, 0.04}, {0.005, 0.02}},
      {{0.03, 0.08}, {0.2, 0.45}, {0.05, 0.25}},
      {{0.02, 0.05}, {0.1, 0.2}, {0.03, 0.12}},
      {{0.0, 0.1}, {0.4, 0.8}, {0.0, 0.4}},
      {{0.0, 0.1}, {0.3, 0.7}, {0.0, 0.3}},
      {{2e-4, 5e-4}, {1.2e-3, 2.5e-3}, {3e-4, 1.5e-3}},
      {0.04, 0.1}};
  // Tool tips: lengths in m at the scale of a bench-top task.
  static const UnitRanges tool = {
      {{0.03, 0.08}, {0.15, 0.35}, {0.05, 0.25}},
      {{1.0, 1.0}, {1.15, 1.5}, {1.0, 1.3}},
      {{0.0, 0.1}, {0.3, 0.7}, {0.0, 0.4}},
      {{0.002, 0.005}, {0.01, 0.02}, {0.004, 0.012}},
      {{0.001, 0.003}, {0.006, 0.012}, {0.002, 0.008}},
      {{0.002, 0.005}, {0.01, 0.02}, {0.003, 0.012}},
      {{0.0, 0.0}, {0.0, 0.0}, {0.0, 0.0}},
      {{0.0, 0.1}, {0.4, 0.8}, {0.0, 0.4}},
      {{0.0, 0.1}, {0.3, 0.7}, {0.0, 0.3}},
      {{1e-4, 2.5e-4}, {6e-4, 1.2e-3}, {1.5e-4, 7e-4}},
      {0.04, 0.1}};
  return units == TraitUnits::kWam ? wam : tool;
}

// Draws one trait for both groups: apart where it differs, one shared
// value where it does not.
void Draw(sim::Random& rng, const TraitRanges& r, bool differs, double* experienced, double* inexperienced) {
  if (differs) {
    *experienced = rng.Uniform(r.experienced.lo, r.experienced.hi);
    *inexperienced = rng.Uniform(r.inexperienced.lo, r.inexperienced.hi);
  } else {
    *experienced = *inexperienced = rng.Uniform(r.shared.lo, r.shared.hi);
  }
}

double Between(double a, double b) { return a > 0 && b > 0 ? std::sqrt(a * b) : (a + b) / 2; }

}  // namespace

TraitDraw DrawSkillTraits(const SimulateOptions& o, TraitUnits units) {
  const UnitRanges& r = RangesFor(units);
  // A stream of its own, apart from the motions'.
  sim::Random rng(static_cast<std::uint64_t>(o.seed) * 0x2545F4914F6CDD1DULL + 0x5DEECE66DULL);
  const bool timing = o.traits == "all" || o.traits == "timing";
  const bool path = o.traits == "all" || o.traits == "path";
  const bool tremor = o.traits == "all" || o.traits == "tremor";
  SkillProfile e, i;
  Draw(rng, r.timing_spread, timing, &e.timing_spread, &i.timing_spread);
  Draw(rng, r.slowdown, timing, &e.slowdown, &i.slowdown);
  Draw(rng, r.hesitation, timing, &e.hesitation_probability, &i.hesitation_probability);
  Draw(rng, r.path_spread, path, &e.path_spread, &i.path_spread);
  Draw(rng, r.habit, path, &e.habit, &i.habit);
  Draw(rng, r.posture, path, &e.posture_spread, &i.posture_spread);
  Draw(rng, r.orientation, path, &e.orientation_spread, &i.orientation_spread);
  Draw(rng, r.overshoot, path, &e.overshoot_probability, &i.overshoot_probability);
  Draw(rng, r.excursion, path, &e.excursion_probability, &i.excursion_probability);
  Draw(rng, r.tremor, tremor, &e.tremor, &i.tremor);
  e.speed_spread = i.speed_spread = rng.Uniform(r.speed_spread.lo, r.speed_spread.hi);
  SkillProfile m;
  m.tremor = Between(e.tremor, i.tremor);
  m.timing_spread = Between(e.timing_spread, i.timing_spread);
  m.slowdown = Between(e.slowdown, i.slowdown);
  m.speed_spread = e.speed_spread;
  m.path_spread = Between(e.path_spread, i.path_spread);
  m.habit = Between(e.habit, i.habit);
  m.posture_spread = Between(e.posture_spread, i.posture_spread);
  m.orientation_spread = Between(e.orientation_spread, i.orientation_spread);
  m.hesitation_probability = (e.hesitation_probability + i.hesitation_probability) / 2;
  m.overshoot_probability = (e.overshoot_probability + i.overshoot_probability) / 2;
  m.excursion_probability = (e.excursion_probability + i.excursion_probability) / 2;

  TraitDraw draw;
  const bool tool = units == TraitUnits::kToolTip;
  draw.groups.push_back({tool ? "expert" : "experienced", "expert", o.experienced, e, 4.0});
  draw.groups.push_back({tool ? "novice" : "inexperienced", "novice", o.inexperienced, i, 2.0});
  if (o.intermediate > 0) draw.groups.push_back({"intermediate", "intermediate", o.intermediate, m, 3.0});
  draw.levels = {draw.groups[1].label};
  if (o.intermediate > 0) draw.levels.push_back("intermediate");
  draw.levels.push_back(draw.groups[0].label);
  auto pair = [](double a, double b, int decimals) { return Fixed(a, decimals) + " / " + Fixed(b, decimals); };
  draw.description =
      std::to_string(o.experienced) + " " + draw.groups[0].label + ", " + std::to_string(o.inexperienced) + " " +
      draw.groups[1].label + (o.intermediate > 0 ? ", " + std::to_string(o.intermediate) + " intermediate" : "") +
      " demonstrators; traits that differ: " + o.traits + " (skilled / unskilled: tremor " +
      pair(e.tremor, i.tremor, 5) + (tool ? " m" : " rad") + ", timing spread " +
      pair(e.timing_spread, i.timing_spread, 3) + ", slowdown " + pair(e.slowdown, i.slowdown, 3) +
      ", hesitation " + pair(e.hesitation_probability, i.hesitation_probability, 2) + ", path spread " +
      pair(e.path_spread, i.path_spread, 4) + " m, overshoot " +
      pair(e.overshoot_probability, i.overshoot_probability, 2) + ", excursion " +
      pair(e.excursion_probability, i.excursion_probability, 2) + "); regenerate with --traits " + o.traits +
      " --experienced " + std::to_string(o.experienced) + " --inexperienced " + std::to_string(o.inexperienced) +
      " --intermediate " + std::to_string(o.intermediate) + " --sessions " + std::to_string(o.sessions);
  return draw;
}

std::string SkillLevelsYaml(const std::vector<std::string>& levels) {
  std::string out = "[";
  for (std::size_t k = 0; k < levels.size(); ++k) out += (k ? ", " : "") + levels[k];
  return out + "]";
}

SessionRatings::SessionRatings(int seed)
    : rng_(static_cast<std::uint64_t>(seed) * 0x9E3779B97F4A7C15ULL + 0xA24BAED4963EE407ULL) {}

void SessionRatings::NextPerson() { person_ = rng_.Normal(0.4); }

std::string SessionRatings::Next(double group_mean) {
  const double rating = std::clamp(group_mean + person_ + rng_.Normal(0.4), 1.0, 5.0);
  return Fixed(std::round(2 * rating) / 2, 1);
}

}  // namespace demoplan
