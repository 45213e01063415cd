// Re-running after a change to one downstream parameter: every upstream
// artifact is reused and the run finishes in under 1 s on the default
// dataset. Measures, in one process, a cold run, a no-change run and a
// run after `--set regions.waypoint=...`, through the real command line.
//
//   rerun_bench [--dataset DIR] [--repeats N]
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

double TimeCommand(const std::string& command) {
  const auto t0 = std::chrono::steady_clock::now();
  const int status = std::system((command + " > /dev/null 2>&1").c_str());
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (status != 0) {
    std::fprintf(stderr, "failed (%d): %s\n", status, command.c_str());
    std::exit(1);
  }
  return seconds;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  std::string dataset = std::string(DEMOPLAN_SOURCE_DIR) + "/datasets/wam-touch3";
  int repeats = 5;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--dataset") dataset = argv[i + 1];
    if (flag == "--repeats") repeats = std::max(1, std::atoi(argv[i + 1]));
  }
  const fs::path work = fs::temp_directory_path() / ("demoplan_rerun_bench_" + std::to_string(::getpid()));
  fs::remove_all(work);
  const std::string base = std::string("'") + DEMOPLAN_BINARY + "' run --quiet --dataset '" +
                           dataset + "' --workdir '" + work.string() + "'";
  const double cold = TimeCommand(base);
  std::vector<double> unchanged, downstream;
  // Each step changes the waypoint policy, then runs again unchanged.
  const char* waypoints[] = {"nearest", "centre", "compromise"};
  for (int i = 0; i < repeats; ++i) {
    const std::string set = base + " --set regions.waypoint=" + waypoints[i % 3];
    downstream.push_back(TimeCommand(set));
    unchanged.push_back(TimeCommand(set));
  }
  const double d = Median(downstream);
  std::printf("cold run (all stages computed):        %8.3f s\n", cold);
  std::printf("no change (all reused), median:        %8.3f s\n", Median(unchanged));
  std::printf("regions.waypoint changed, median:      %8.3f s  (target < 1 s: %s)\n", d,
              d < 1.0 ? "met" : "NOT met");
  std::printf("downstream re-run / cold run:          %8.3f\n", d / cold);
  fs::remove_all(work);
  return 0;
}
