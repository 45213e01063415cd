#include "datasets/bimanual.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <Eigen/Dense>

#include "datasets/sim_common.h"
#include "datasets/skill_traits.h"

namespace demoplan {
namespace {

namespace fs = std::filesystem;
using Point = Eigen::Vector3d;

struct Person {
  std::string id;
  std::string label;
  SkillProfile profile;
  double speed = 1.0;
  Point home_left, home_right;
  Point habit;  // where this person's paths bow out
};

// Rolls out one session sample by sample: the moving tool follows
// minimum-jerk progress along a bowed line, the other holds still; tremor
// on both while the hands are on the tools.
class Session {
 public:
  Session(const Person& who, const SimulateOptions& o, sim::Random& rng)
      : who_(who), p_(who.profile), rng_(rng), dt_(1.0 / o.rate_hz), tremor_(6, p_.tremor, 0.06, dt_) {
    at_[0] = who.home_left;
    at_[1] = who.home_right;
  }

  double Duration(double nominal) { return nominal * who_.speed * std::exp(rng_.Normal(p_.timing_spread)); }

  // Tool (0 left, 1 right) to `to`; a transit may hesitate, a reach may
  // overshoot and come back.
  void Move(int tool, const Point& to, double nominal, bool transit, bool reach) {
    if (transit && p_.hesitation_probability > 0 && rng_.Chance(p_.hesitation_probability)) {
      const Point mid = at_[tool] + rng_.Uniform(0.3, 0.7) * (to - at_[tool]);
      Go(tool, mid, Duration(0.6 * nominal));
      Hold(rng_.Uniform(0.25, 0.6));
      ++hesitations_;
    }
    if (reach && p_.overshoot_probability > 0 && rng_.Chance(p_.overshoot_probability)) {
      Point side = (to - at_[tool]).cross(Point(rng_.Normal(), rng_.Normal(), rng_.Normal()));
      side = side.normalized() * rng_.Uniform(0.01, 0.02);
      Go(tool, to + side, Duration(nominal));
      Go(tool, to, Duration(0.3 * nominal));
      ++overshoots_;
    } else {
      Go(tool, to, Duration(nominal));
    }
    // The idle tool may wander off and back.
    if (transit && p_.excursion_probability > 0 && rng_.Chance(p_.excursion_probability)) {
      const int other = 1 - tool;
      const Point rest = at_[other];
      const Point away = rest + Point(rng_.Normal(), rng_.Normal(), std::abs(rng_.Normal())).normalized() *
                                    rng_.Uniform(0.01, 0.03);
      Go(other, away, Duration(0.4));
      Go(other, rest, Duration(0.4));
      ++excursions_;
    }
  }

  void Hold(double seconds) {
    const int steps = std::max(1, static_cast<int>(std::lround(seconds / dt_)));
    for (int i = 0; i < steps; ++i) Emit(true);
  }
  void Idle(double seconds) {
    const double until = t_ + seconds;
    while (t_ < until) Emit(false);
  }

  sim::Log log;
  int hesitations_ = 0, overshoots_ = 0, excursions_ = 0;

 private:
  void Go(int tool, const Point& to, double seconds) {
    const Point from = at_[tool];
    // A bow out of the straight line: the person's habit and this move's
    // own deviation, largest half-way.
    const Point bow = who_.habit + Point(rng_.Normal(p_.path_spread), rng_.Normal(p_.path_spread),
                                         rng_.Normal(p_.path_spread));
    const int steps = std::max(1, static_cast<int>(std::lround(seconds / dt_)));
    for (int i = 1; i <= steps; ++i) {
      const double s = sim::MinJerk(static_cast<double>(i) / steps);
      at_[tool] = from + s * (to - from) + 4 * s * (1 - s) * bow;
      Emit(true);
    }
    at_[tool] = to;
  }
  void Emit(bool hands_on) {
    Eigen::VectorXd q(6);
    q << at_[0], at_[1];
    log.time_s.push_back(t_);
    log.q.push_back(hands_on ? Eigen::VectorXd(q + tremor_.Next(rng_)) : q);
    t_ = log.time_s.size() * dt_;
  }

  const Person& who_;
  const SkillProfile& p_;
  sim::Random& rng_;
  double dt_;
  double t_ = 0;
  sim::Tremor tremor_;
  Point at_[2];
};

}  // namespace

SimulateResult SimulateBimanual(const SimulateOptions& o, const std::string& out_dir) {
  const fs::path out(out_dir);
  const TraitDraw draw = DrawSkillTraits(o, TraitUnits::kToolTip);
  sim::Random rng(static_cast<std::uint64_t>(o.seed));
  std::vector<Person> people;
  std::vector<double> rating_mean;
  for (std::size_t g = 0; g < draw.groups.size(); ++g) {
    const SkillGroup& group = draw.groups[g];
    for (int k = 0; k < group.count; ++k) {
      sim::Random r = rng.Child(100 * g + k);
      Person p;
      p.id = group.id_prefix + std::to_string(k + 1);
      p.label = group.label;
      p.profile = group.profile;
      p.speed = group.profile.slowdown * std::exp(r.Normal(group.profile.speed_spread));
      const double home = group.profile.posture_spread, habit = group.profile.habit;
      p.home_left = Point(-0.12, 0.0, 0.06) + Point(r.Normal(home), r.Normal(home), r.Normal(home));
      p.home_right = Point(0.12, 0.0, 0.06) + Point(r.Normal(home), r.Normal(home), r.Normal(home));
      p.habit = Point(r.Normal(habit), r.Normal(habit), r.Normal(habit));
      people.push_back(p);
      rating_mean.push_back(group.rating_mean);
    }
  }
  const std::vector<std::string> channels{"left_x", "left_y", "left_z", "right_x", "right_y", "right_z"};
  fs::create_directories(out / "sessions");
  SimulateResult result;
  std::ostringstream yaml;
  yaml << sim::Header(o, "two tool tips (6-D positions, no robot model) transfer an object from the right "
                         "tool to the left at a hand-over point: pick, carry, hand over, place; " +
                             draw.description)
       << "task: transfer\n"
       << "skill_levels: " << SkillLevelsYaml(draw.levels) << "\n"
       << "channels:\n";
  for (const auto& c : channels) yaml << "  - {name: " << c << ", unit: m}\n";
  yaml << "sessions:\n";
  const Point pick(0.09, 0.08, 0.0), handover(0.0, 0.05, 0.05), place(-0.09, 0.08, 0.0);
  const Point above(0, 0, 0.03);
  SessionRatings rater(o.seed);
  for (std::size_t index = 0; index < people.size(); ++index) {
    const Person& who = people[index];
    sim::Random per_person = rng.Child(1000 + index);
    rater.NextPerson();
    for (int s = 0; s < o.sessions; ++s) {
      sim::Random r = per_person.Child(s);
      Session session(who, o, r);
      session.Idle(std::max(0.0, o.idle_head_s + r.Uniform(-0.5, 0.5)));
      // 1. The right tool picks the object up.
      session.Move(1, pick + above, 0.9, true, false);
      session.Move(1, pick, 0.4, false, true);
      session.Hold(session.Duration(0.3));
      session.Move(1, pick + above, 0.35, false, false);
      // 2. It carries it to the hand-over point.
      session.Move(1, handover, 0.8, true, true);
      // 3. The left tool takes it there; the right one retreats.
      session.Move(0, handover + Eigen::Vector3d(-0.01, 0, 0), 0.9, true, true);
      session.Hold(session.Duration(0.3));
      session.Move(1, who.home_right, 0.7, true, false);
      // 4. The left tool sets it down and returns.
      session.Move(0, place + above, 0.8, true, false);
      session.Move(0, place, 0.4, false, true);
      session.Hold(session.Duration(0.25));
      session.Move(0, place + above, 0.35, false, false);
      session.Move(0, who.home_left, 0.8, true, false);
      session.Idle(std::max(0.0, o.idle_tail_s + r.Uniform(-0.5, 0.5)));
      const std::string file = "sessions/" + who.id + "_s" + std::to_string(s + 1) + ".csv";
      sim::WriteCsv((out / file).string(), channels, session.log, o, r);
      result.files.push_back(file);
      result.samples += static_cast<long>(session.log.q.size());
      yaml << "  - {file: " << file << ", demonstrator: " << who.id << ", skill: " << who.label
           << ", rating: " << rater.Next(rating_mean[index]) << ", notes: \"" << who.label
           << " demonstrator; hesitations: " << session.hesitations_ << ", overshoots: " << session.overshoots_
           << ", excursions of the idle tool: " << session.excursions_ << "\"}\n";
    }
  }
  std::ofstream(out / "dataset.yaml", std::ios::binary | std::ios::trunc) << yaml.str();
  result.files.insert(result.files.begin(), "dataset.yaml");
  return result;
}

}  // namespace demoplan
