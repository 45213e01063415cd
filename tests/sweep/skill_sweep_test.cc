// The skill assessment on simulated groups that differ in one trait only
// (timing, path or tremor), the first three seeds of each scenario; the
// full table over 20 seeds is bench/assess_sweep's.
#include "tests/sweep/skill_sweep.h"

#include <filesystem>

#include <gtest/gtest.h>
#include <unistd.h>

namespace demoplan {
namespace {

void ExpectEachTraitFound(const std::string& scenario) {
  // The bench's group sizes (8 + 8 demonstrators, 3 sessions each) and its
  // first three seeds.
  const SweepOptions options;
  const std::string scratch =
      (std::filesystem::temp_directory_path() / ("demoplan_sweep_" + scenario + "_" + std::to_string(::getpid())))
          .string();
  std::vector<CaseResult> results;
  for (const char* traits : {"timing", "path", "tremor"}) {
    for (int seed = 1; seed <= 3; ++seed) {
      const CaseResult r = RunSweepCase({scenario, traits, seed}, options, scratch);
      std::printf("%s %s seed %d: combined AUC %.3f, supervised %.3f\n", scenario.c_str(), traits, seed,
                  r.combined_auc, r.supervised_auc);
      EXPECT_GE(r.combined_auc, 0.8) << traits << " seed " << seed;
      EXPECT_FALSE(r.verdict.empty());
      results.push_back(r);
    }
  }
  std::printf("%s\n", SweepTable(results).c_str());
  EXPECT_GE(ShareAtLeast(results, 0.9), 8.0 / 9.0 - 1e-9);
  // The time to complete, the baseline a lab checks first, sees timing only:
  // over the three traits the combined score does better on average.
  double gain = 0;
  for (const auto& r : results) gain += r.combined_auc - r.FeatureAuc("task_time");
  EXPECT_GT(gain / results.size(), 0.1);
}

TEST(SkillSweep, WamTraitsOneTraitAtATime) { ExpectEachTraitFound("wam-traits"); }
TEST(SkillSweep, BimanualTransferOneTraitAtATime) { ExpectEachTraitFound("bimanual-transfer"); }

}  // namespace
}  // namespace demoplan
