#include "tests/sweep/skill_sweep.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>

#include "datasets/simulator.h"
#include "stages/denoise/denoise.h"
#include "stages/ingest/ingest.h"

namespace demoplan {
namespace {

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  if (v.empty()) return std::nan("");
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : (v[n / 2 - 1] + v[n / 2]) / 2;
}

std::string Cell(const std::vector<double>& aucs) {
  std::vector<double> finite;
  for (double a : aucs) {
    if (std::isfinite(a)) finite.push_back(a);
  }
  if (finite.empty()) return "-";
  const double share =
      static_cast<double>(std::count_if(finite.begin(), finite.end(), [](double a) { return a >= 0.9; })) /
      finite.size();
  char text[64];
  std::snprintf(text, sizeof text, "%.2f / %.2f / %.0f%%", Median(finite),
                *std::min_element(finite.begin(), finite.end()), 100 * share);
  return text;
}

}  // namespace

Assessment AssessSimulated(const SweepCase& which, const SweepOptions& options, const std::string& scratch,
                           double* seconds) {
  namespace fs = std::filesystem;
  fs::remove_all(scratch);
  SimulateOptions sim;
  sim.scenario = which.scenario;
  sim.traits = which.traits;
  sim.seed = which.seed;
  sim.experienced = options.experienced;
  sim.inexperienced = options.inexperienced;
  sim.intermediate = options.intermediate;
  sim.sessions = options.sessions;
  Simulate(sim, scratch);
  const Trajectories raw = IngestDataset(scratch, IngestOptions{}, SilentReporter());
  fs::remove_all(scratch);
  const Trajectories t = Denoise(raw, DenoiseOptions{}, SilentReporter());
  ReusedOptions reused;
  const NeighbourGraph graph =
      BuildStGraph(NeighbourSpace(t, reused.neighbours), t.SessionOffsets(), reused.neighbours, SilentReporter());
  EmbedOptions shared = reused.embed;
  shared.landmarks = options.landmarks;
  Embeddings embeddings;
  embeddings.dmax = shared.dims;
  embeddings.methods["stisomap"] = EmbedGraph(graph, shared, SilentReporter(), "stisomap");
  const auto start = std::chrono::steady_clock::now();
  Assessment a = RunAssess(t, embeddings, reused, options.assess, SilentReporter(), &raw);
  if (seconds != nullptr) *seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return a;
}

CaseResult RunSweepCase(const SweepCase& which, const SweepOptions& options, const std::string& scratch) {
  CaseResult r;
  const Assessment a = AssessSimulated(which, options, scratch, &r.seconds);
  r.which = which;
  r.features = a.feature_names;
  for (const auto& g : a.agreement) r.feature_auc.push_back(g.auc);
  r.combined_auc = a.auc;
  r.supervised_auc = a.supervised_auc;
  r.accuracy = a.accuracy;
  r.combined_spearman_rating = a.spearman_rating;
  r.verdict = a.verdict;
  return r;
}

std::string SweepTable(const std::vector<CaseResult>& results) {
  // Groups in order of appearance.
  std::vector<std::pair<std::string, std::string>> groups;
  for (const auto& r : results) {
    const auto key = std::make_pair(r.which.scenario, r.which.traits);
    if (std::find(groups.begin(), groups.end(), key) == groups.end()) groups.push_back(key);
  }
  std::vector<std::string> features;
  for (const auto& r : results) {
    for (const auto& f : r.features) {
      if (std::find(features.begin(), features.end(), f) == features.end()) features.push_back(f);
    }
  }
  std::string out = "AUC (highest level against lowest) over the seeds: median / smallest / share >= 0.9\n\n";
  out += "| row |";
  for (const auto& [scenario, traits] : groups) out += " " + scenario + ", " + traits + " |";
  out += "\n|---|";
  for (std::size_t g = 0; g < groups.size(); ++g) out += "---|";
  out += "\n";
  auto row = [&](const std::string& name, auto value_of) {
    out += "| " + name + " |";
    for (const auto& key : groups) {
      std::vector<double> aucs;
      for (const auto& r : results) {
        if (std::make_pair(r.which.scenario, r.which.traits) == key) aucs.push_back(value_of(r));
      }
      out += " " + Cell(aucs) + " |";
    }
    out += "\n";
  };
  out += "| seeds |";
  for (const auto& key : groups) {
    const auto n = std::count_if(results.begin(), results.end(), [&](const CaseResult& r) {
      return std::make_pair(r.which.scenario, r.which.traits) == key;
    });
    out += " " + std::to_string(n) + " |";
  }
  out += "\n";
  row("**combined score**", [](const CaseResult& r) { return r.combined_auc; });
  row("**supervised (held out)**", [](const CaseResult& r) { return r.supervised_auc; });
  // Against the baselines, seed by seed: the time to complete, and the
  // single feature that did best on that seed (picked knowing the labels,
  // so a bound no unsupervised choice can be sure to reach).
  auto versus = [&](const std::string& name, auto baseline_of) {
    out += "| " + name + " |";
    for (const auto& key : groups) {
      int at_least = 0, count = 0;
      double gain = 0;
      for (const auto& r : results) {
        if (std::make_pair(r.which.scenario, r.which.traits) != key) continue;
        const double baseline = baseline_of(r);
        if (!std::isfinite(baseline) || !std::isfinite(r.combined_auc)) continue;
        ++count;
        at_least += r.combined_auc >= baseline - 1e-9 ? 1 : 0;
        gain += r.combined_auc - baseline;
      }
      char text[64];
      std::snprintf(text, sizeof text, " %d of %d, %+.3f |", at_least, count, count > 0 ? gain / count : 0.0);
      out += count > 0 ? text : " - |";
    }
    out += "\n";
  };
  versus("combined >= task_time: seeds, mean AUC gain", [](const CaseResult& r) { return r.FeatureAuc("task_time"); });
  versus("combined >= best single feature: seeds, mean AUC gain",
         [](const CaseResult& r) { return r.BestFeatureAuc(); });
  for (const auto& f : features) {
    row(f, [&](const CaseResult& r) {
      const auto it = std::find(r.features.begin(), r.features.end(), f);
      return it == r.features.end() ? std::nan("") : r.feature_auc[it - r.features.begin()];
    });
  }
  return out;
}

double CaseResult::FeatureAuc(const std::string& name) const {
  const auto it = std::find(features.begin(), features.end(), name);
  return it == features.end() ? std::nan("") : feature_auc[it - features.begin()];
}

double CaseResult::BestFeatureAuc() const {
  double best = std::nan("");
  for (double a : feature_auc) {
    if (std::isfinite(a) && !(a <= best)) best = a;
  }
  return best;
}

double ShareAtLeast(const std::vector<CaseResult>& results, double threshold) {
  if (results.empty()) return 0;
  const auto count = std::count_if(results.begin(), results.end(),
                                   [&](const CaseResult& r) { return r.combined_auc >= threshold; });
  return static_cast<double>(count) / results.size();
}

}  // namespace demoplan
