#include "datasets/skill_traits.h"

#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "datasets/bimanual.h"
#include "datasets/simulator.h"

namespace demoplan {
namespace {

namespace fs = std::filesystem;

std::string ReadFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

fs::path Scratch() {
  const fs::path dir = fs::temp_directory_path() /
                       (std::string("demoplan_traits_") +
                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
  fs::remove_all(dir);
  return dir;
}

bool SameTiming(const SkillProfile& a, const SkillProfile& b) {
  return a.timing_spread == b.timing_spread && a.slowdown == b.slowdown &&
         a.hesitation_probability == b.hesitation_probability;
}
bool SamePath(const SkillProfile& a, const SkillProfile& b) {
  return a.path_spread == b.path_spread && a.habit == b.habit && a.posture_spread == b.posture_spread &&
         a.orientation_spread == b.orientation_spread && a.overshoot_probability == b.overshoot_probability &&
         a.excursion_probability == b.excursion_probability;
}

TEST(SkillTraits, OnlyTheChosenTraitsDifferBetweenTheGroups) {
  for (int seed = 1; seed <= 20; ++seed) {
    for (const auto units : {TraitUnits::kWam, TraitUnits::kToolTip}) {
      SimulateOptions o;
      o.seed = seed;
      for (const char* traits : {"timing", "path", "tremor", "all"}) {
        o.traits = traits;
        const TraitDraw draw = DrawSkillTraits(o, units);
        ASSERT_EQ(draw.groups.size(), 2u);
        const SkillProfile& e = draw.groups[0].profile;
        const SkillProfile& i = draw.groups[1].profile;
        const std::string t = traits;
        EXPECT_EQ(SameTiming(e, i), t == "path" || t == "tremor") << seed << " " << t;
        EXPECT_EQ(SamePath(e, i), t == "timing" || t == "tremor") << seed << " " << t;
        EXPECT_EQ(e.tremor == i.tremor, t == "timing" || t == "path") << seed << " " << t;
        // Where a trait differs, the skilled group has less of it.
        if (t == "tremor" || t == "all") {
          EXPECT_LT(e.tremor, i.tremor);
        }
        if (t == "timing" || t == "all") {
          EXPECT_LT(e.slowdown, i.slowdown);
        }
        if (t == "path" || t == "all") {
          EXPECT_LT(e.path_spread, i.path_spread);
        }
        EXPECT_EQ(e.speed_spread, i.speed_spread);  // a person's pace is no skill trait
      }
    }
  }
}

TEST(SkillTraits, IntermediatesLieBetweenAndTheLevelsAreOrdered) {
  SimulateOptions o;
  o.intermediate = 2;
  const TraitDraw draw = DrawSkillTraits(o, TraitUnits::kToolTip);
  ASSERT_EQ(draw.groups.size(), 3u);
  EXPECT_EQ(draw.levels, (std::vector<std::string>{"novice", "intermediate", "expert"}));
  const SkillProfile &e = draw.groups[0].profile, &i = draw.groups[1].profile, &m = draw.groups[2].profile;
  EXPECT_GT(m.tremor, e.tremor);
  EXPECT_LT(m.tremor, i.tremor);
  EXPECT_GT(m.slowdown, e.slowdown);
  EXPECT_LT(m.slowdown, i.slowdown);
  EXPECT_EQ(SkillLevelsYaml(draw.levels), "[novice, intermediate, expert]");
}

TEST(SkillTraits, RatingsAreHalvesBetweenOneAndFive) {
  SessionRatings rater(3);
  for (int person = 0; person < 20; ++person) {
    rater.NextPerson();
    for (int s = 0; s < 5; ++s) {
      const double r = std::stod(rater.Next(person % 2 ? 4.0 : 2.0));
      EXPECT_GE(r, 1.0);
      EXPECT_LE(r, 5.0);
      EXPECT_EQ(2 * r, std::round(2 * r));
    }
  }
}

TEST(Simulate, BimanualTransferIsSixToolTipChannelsWithLevelsAndRatings) {
  const fs::path out = Scratch();
  SimulateOptions o;
  o.scenario = "bimanual-transfer";
  o.experienced = o.inexperienced = o.intermediate = 1;
  o.sessions = 2;
  const SimulateResult r = Simulate(o, (out / "a").string());
  Simulate(o, (out / "b").string());
  ASSERT_EQ(r.files.size(), 7u);
  for (const auto& f : r.files) EXPECT_EQ(ReadFile(out / "a" / f), ReadFile(out / "b" / f)) << f;
  const std::string yaml = ReadFile(out / "a" / "dataset.yaml");
  EXPECT_NE(yaml.find("skill_levels: [novice, intermediate, expert]"), std::string::npos);
  EXPECT_NE(yaml.find("{name: right_z, unit: m}"), std::string::npos);
  EXPECT_NE(yaml.find(", rating: "), std::string::npos);
  EXPECT_EQ(yaml.find("robot_urdf"), std::string::npos);
  const std::string csv = ReadFile(out / "a" / "sessions" / "expert1_s1.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "time,left_x,left_y,left_z,right_x,right_y,right_z");
  fs::remove_all(out);
}

TEST(Simulate, WamTraitsKeepsTheMotionsOfItsSeed) {
  const fs::path out = Scratch();
  SimulateOptions o;
  o.scenario = "wam-traits";
  o.experienced = o.inexperienced = 1;
  o.sessions = 1;
  o.traits = "tremor";
  Simulate(o, (out / "a").string());
  o.traits = "timing";
  Simulate(o, (out / "b").string());
  // Other traits, other motions; the manifest names the draw.
  EXPECT_NE(ReadFile(out / "a" / "sessions" / "expert1_s1.csv"), ReadFile(out / "b" / "sessions" / "expert1_s1.csv"));
  EXPECT_NE(ReadFile(out / "a" / "dataset.yaml").find("traits that differ: tremor"), std::string::npos);
  fs::remove_all(out);
}

}  // namespace
}  // namespace demoplan
