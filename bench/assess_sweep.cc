// The skill assessment over many simulated datasets: for each scenario
// (wam-traits, bimanual-transfer), each choice of the traits that differ
// between the groups (timing, path, tremor, all) and each seed, the AUC of
// every feature alone and of the combined scores; the table of their
// distributions, and whether the combined score finds groups that differ
// in one trait only (AUC >= 0.9 in at least 90% of the seeds).
//
//   assess_sweep [--seeds N] [--first-seed S] [--scenarios a,b] [--traits t,...]
//                [--experienced N] [--inexperienced N] [--intermediate N]
//                [--sessions N] [--landmarks N]
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "tests/sweep/skill_sweep.h"

namespace {

std::vector<std::string> Split(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

int Usage() {
  std::fprintf(stderr,
               "usage: assess_sweep [--seeds N] [--first-seed S] [--scenarios a,b] [--traits t,...] "
               "[--experienced N] [--inexperienced N] [--intermediate N] [--sessions N] [--landmarks N]\n");
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace demoplan;
  int seeds = 20, first = 1;
  std::vector<std::string> scenarios{"wam-traits", "bimanual-transfer"};
  std::vector<std::string> traits{"timing", "path", "tremor", "all"};
  SweepOptions options;
  for (int i = 1; i < argc; i += 2) {
    const std::string flag = argv[i];
    if (i + 1 >= argc) return Usage();
    const std::string value = argv[i + 1];
    char* end = nullptr;
    const long number = std::strtol(value.c_str(), &end, 10);
    const bool integer = end != value.c_str() && *end == '\0' && number >= 0;
    if (flag == "--scenarios") {
      scenarios = Split(value);
    } else if (flag == "--traits") {
      traits = Split(value);
    } else if (!integer) {
      return Usage();
    } else if (flag == "--seeds") {
      seeds = static_cast<int>(number);
    } else if (flag == "--first-seed") {
      first = static_cast<int>(number);
    } else if (flag == "--experienced") {
      options.experienced = static_cast<int>(number);
    } else if (flag == "--inexperienced") {
      options.inexperienced = static_cast<int>(number);
    } else if (flag == "--intermediate") {
      options.intermediate = static_cast<int>(number);
    } else if (flag == "--sessions") {
      options.sessions = static_cast<int>(number);
    } else if (flag == "--landmarks") {
      options.landmarks = static_cast<int>(number);
    } else {
      return Usage();
    }
  }
  const std::string scratch =
      (std::filesystem::temp_directory_path() / ("demoplan_assess_sweep_" + std::to_string(::getpid()))).string();
  std::vector<CaseResult> results;
  for (const auto& scenario : scenarios) {
    for (const auto& t : traits) {
      for (int seed = first; seed < first + seeds; ++seed) {
        const CaseResult r = RunSweepCase({scenario, t, seed}, options, scratch);
        std::fprintf(stderr,
                     "%-18s %-7s seed %3d: combined AUC %.3f, supervised %.3f, task_time %.3f, best feature %.3f "
                     "(assess %.2f s)\n",
                     scenario.c_str(), t.c_str(), seed, r.combined_auc, r.supervised_auc, r.FeatureAuc("task_time"),
                     r.BestFeatureAuc(), r.seconds);
        results.push_back(r);
      }
    }
  }
  std::printf("%d+%d demonstrators (+%d intermediate), %d sessions each, seeds %d..%d\n\n", options.experienced,
              options.inexperienced, options.intermediate, options.sessions, first, first + seeds - 1);
  std::printf("%s\n", SweepTable(results).c_str());
  bool all_met = true;
  for (const auto& scenario : scenarios) {
    for (const auto& t : traits) {
      if (t == "all") continue;
      std::vector<CaseResult> group;
      for (const auto& r : results) {
        if (r.which.scenario == scenario && r.which.traits == t) group.push_back(r);
      }
      const double share = ShareAtLeast(group, 0.9);
      const bool met = share >= 0.9;
      all_met = all_met && met;
      std::printf("%s, groups differ in %s only: combined AUC >= 0.9 in %.0f%% of %zu seeds (target 90%%): %s\n",
                  scenario.c_str(), t.c_str(), 100 * share, group.size(), met ? "met" : "NOT met");
    }
  }
  return all_met ? 0 : 1;
}
