#ifndef DEMOPLAN_TESTS_SWEEP_SKILL_SWEEP_H_
#define DEMOPLAN_TESTS_SWEEP_SKILL_SWEEP_H_

// The skill assessment over many simulated datasets: each case simulates a
// dataset (wam-traits or bimanual-transfer, one seed, one choice of the
// traits that differ), runs ingest, denoise, the ST-Isomap embedding and
// assess in process, and keeps every feature's AUC and the combined
// scores'. Used by the sweep test (few small cases) and the sweep bench
// (the full table).

#include <string>
#include <vector>

#include "stages/assess/assess.h"

namespace demoplan {

struct SweepCase {
  std::string scenario;  // wam-traits or bimanual-transfer
  std::string traits;    // all, timing, path or tremor
  int seed = 1;
};

struct SweepOptions {
  int experienced = 8;
  int inexperienced = 8;
  int intermediate = 0;
  int sessions = 3;
  // The shared embedding (for the spread) in landmark mode: the sweep
  // measures the assessment, not the embedding.
  int landmarks = 200;
  AssessOptions assess;
};

struct CaseResult {
  SweepCase which;
  std::vector<std::string> features;
  std::vector<double> feature_auc;  // per feature, sign by meaning
  double combined_auc = 0;
  double supervised_auc = 0;
  double accuracy = 0;
  double combined_spearman_rating = 0;
  double seconds = 0;  // the assess stage alone
  std::string verdict;

  double FeatureAuc(const std::string& name) const;  // NaN when not measured
  double BestFeatureAuc() const;                     // over every feature
};

// Simulates into `scratch` (removed once read) and assesses; `seconds`:
// the assess stage's wall time.
Assessment AssessSimulated(const SweepCase& which, const SweepOptions& options, const std::string& scratch,
                           double* seconds = nullptr);

// Simulates into `scratch` and assesses.
CaseResult RunSweepCase(const SweepCase& which, const SweepOptions& options, const std::string& scratch);

// Per scenario and traits: for the combined score, the supervised model and
// each feature, the median and smallest AUC and the share of cases with
// AUC >= 0.9; how often the combined score's AUC reaches the time to
// complete's and the best single feature's, and by how much on average; as
// Markdown.
std::string SweepTable(const std::vector<CaseResult>& results);

// The share of `results` whose combined AUC is at least `threshold`.
double ShareAtLeast(const std::vector<CaseResult>& results, double threshold);

}  // namespace demoplan

#endif  // DEMOPLAN_TESTS_SWEEP_SKILL_SWEEP_H_
