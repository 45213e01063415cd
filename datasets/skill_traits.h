#ifndef DEMOPLAN_DATASETS_SKILL_TRAITS_H_
#define DEMOPLAN_DATASETS_SKILL_TRAITS_H_

// Skill groups whose traits are drawn from ranges by the seed, for testing
// a skill assessment beyond one set of simulator knobs: in each dataset
// the groups differ in every trait, or in timing only (pace, variability
// of segment durations, hesitations), in path only (via-point spread,
// habits, postures, overshoots, excursions) or in tremor only. A trait
// that does not differ is drawn once and shared by both groups.

#include <string>
#include <vector>

#include "datasets/sim_common.h"
#include "datasets/simulator.h"

namespace demoplan {

// A group of simulated demonstrators.
struct SkillGroup {
  std::string label;      // skill label in the manifest
  std::string id_prefix;  // demonstrator ids: prefix + 1, 2, ...
  int count = 0;
  SkillProfile profile;
  double rating_mean = 0;  // mean session rating, 1..5
};

enum class TraitUnits { kWam, kToolTip };

// The groups of one dataset: experienced, inexperienced, then the
// intermediate ones (each trait between the two groups', geometric mean),
// with the level order (lowest first) and a description of the draw.
struct TraitDraw {
  std::vector<SkillGroup> groups;
  std::vector<std::string> levels;
  std::string description;
};
TraitDraw DrawSkillTraits(const SimulateOptions& options, TraitUnits units);

// "[novice, intermediate, expert]".
std::string SkillLevelsYaml(const std::vector<std::string>& levels);

// Ratings a human rater might give each session (1..5, in halves): the
// group's mean, a person's offset and a session's own, from a stream of
// their own so that they leave the motions unchanged.
class SessionRatings {
 public:
  explicit SessionRatings(int seed);
  void NextPerson();                  // a new person's offset
  std::string Next(double group_mean);  // a session's rating, as written

 private:
  sim::Random rng_;
  double person_ = 0;
};

}  // namespace demoplan

#endif  // DEMOPLAN_DATASETS_SKILL_TRAITS_H_
