// One plan query, as a controller runs it at every step: project the arm's
// configuration into the planning space, locate its region, choose the
// waypoint on the region's exit boundary and lift it. Target
// (docs/design.md §6): median under 1 ms on the default dataset. Also times whole
// plans (every sample lifted and checked, timed) for reference.
//
//   plan_bench [--workdir DIR] [--dataset DIR] [--rounds N]
//
// Without --workdir it runs the pipeline up to the regions stage on the
// dataset (default datasets/wam-touch3) in a temporary workdir first.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "pipeline/driver.h"
#include "pipeline/stage_graph.h"
#include "pipeline/store.h"
#include "schemas/regions.h"
#include "schemas/trajectories.h"
#include "stages/lift/lift.h"
#include "stages/plan/plan.h"
#include "stages/regions/regions.h"

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

double Percentile(std::vector<double> v, double p) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(p * (v.size() - 1))];
}

}  // namespace

int main(int argc, char** argv) {
  using namespace demoplan;
  std::string workdir, dataset = std::string(DEMOPLAN_SOURCE_DIR) + "/datasets/wam-touch3";
  int rounds = 20;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--workdir") workdir = argv[i + 1];
    if (flag == "--dataset") dataset = argv[i + 1];
    if (flag == "--rounds") rounds = std::max(1, std::atoi(argv[i + 1]));
  }
  fs::path temporary;
  try {
    if (workdir.empty()) {
      temporary = fs::temp_directory_path() / ("demoplan_plan_bench_" + std::to_string(::getpid()));
      workdir = temporary.string();
      RunRequest request;
      request.dataset_dir = dataset;
      request.workdir = workdir;
      request.until = "regions";
      RunObserver quiet;
      const auto t0 = Clock::now();
      RunPipeline(DefaultStageGraph(), request, quiet);
      std::printf("pipeline up to regions on %s: %.1f s\n", dataset.c_str(),
                  std::chrono::duration<double>(Clock::now() - t0).count());
    }
    const Regions regions = Regions::FromArtifact(LatestStageArtifact(workdir, "regions"));
    const LiftMap lift = LiftMap::FromArtifact(LatestStageArtifact(workdir, "lift"));
    const Trajectories trajectories =
        Trajectories::FromArtifact(LatestStageArtifact(workdir, "denoise"));
    const RegionMap region_map(regions);
    PlanOptions options;
    options.planning_embedding = lift.data().embedding;
    const Planner planner(region_map, lift, trajectories, options);

    // Queries between demonstrated configurations (midpoints of consecutive
    // samples), so that projection reconstructs rather than matches.
    std::vector<Eigen::VectorXd> queries;
    for (const Session& s : trajectories.sessions) {
      const Eigen::Index step = std::max<Eigen::Index>(1, s.q.rows() / 40);
      for (Eigen::Index i = 0; i + 1 < s.q.rows(); i += step) {
        queries.push_back(0.5 * (s.q.row(i) + s.q.row(i + 1)).transpose());
      }
    }
    std::vector<double> step_us;
    int answered = 0;
    for (int r = 0; r < rounds; ++r) {
      for (const auto& q : queries) {
        const auto t0 = Clock::now();
        const auto step = planner.ControlStep(q);
        step_us.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
        if (r == 0 && step) ++answered;
      }
    }
    std::vector<double> plan_ms;
    int succeeded = 0;
    for (const Session& s : trajectories.sessions) {
      for (int r = 0; r < std::max(1, rounds / 4); ++r) {
        const auto t0 = Clock::now();
        const Plan plan = planner.FromConfiguration(s.q.row(0).transpose(), "demonstration", s.id);
        plan_ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
        if (r == 0 && plan.succeeded()) ++succeeded;
      }
    }
    const double median_us = Percentile(step_us, 0.5);
    std::printf("plan query (project, locate, waypoint, lift): median %.1f us, p90 %.1f us over "
                "%zu timed queries (%d of %zu distinct queries got a waypoint; the others are "
                "outside every region or in the goal)\n",
                median_us, Percentile(step_us, 0.9), step_us.size(), answered, queries.size());
    std::printf("whole plan from a demonstration's start (sample, lift, check, time): median "
                "%.3f ms over %zu plans (%d of %zu starts planned)\n",
                Percentile(plan_ms, 0.5), plan_ms.size(), succeeded, trajectories.sessions.size());
    std::printf("target: plan query median under 1 ms: %s\n", median_us < 1000.0 ? "met" : "MISSED");
    if (!temporary.empty()) fs::remove_all(temporary);
    return median_us < 1000.0 ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "plan_bench: %s\n", e.what());
    if (!temporary.empty()) fs::remove_all(temporary);
    return 1;
  }
}
