// Both neighbour graphs (Isomap k-NN and ST-Isomap) with the default
// options, in process: N synthetic points in 7-D (target: N = 100,000 in
// under 10 s), or the denoised trajectories of a run (a `trajectories`
// artifact from a workdir's store, the graphs' real input).
//
//   neighbours_bench [N] [sessions]
//   neighbours_bench --trajectories FILE.h5
#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>

#include "schemas/artifact.h"
#include "stages/neighbours/neighbours.h"

namespace {

const char* const kJointNames[] = {"j1", "j2", "j3", "j4", "j5", "j6", "j7"};

// Smooth demonstrations of one reaching task with per-session variation
// and sensor noise, as kinesthetic 7-DOF logs look after denoising.
demoplan::Trajectories Synthesize(int n, int sessions) {
  std::mt19937 rng(42);
  std::normal_distribution<double> noise(0, 0.002);
  std::uniform_real_distribution<double> vary(-0.2, 0.2);
  demoplan::Trajectories t;
  for (int c = 0; c < 7; ++c) {
    t.channel_names.push_back(kJointNames[c]);
    t.channel_units.push_back("rad");
  }
  for (int s = 0; s < sessions; ++s) {
    const int samples = n / sessions + (s < n % sessions ? 1 : 0);
    demoplan::Session session;
    session.id = "s" + std::to_string(s);
    session.time_s.resize(samples);
    session.q.resize(samples, 7);
    const double offset = vary(rng), speed = 1 + vary(rng), phase = vary(rng);
    for (int i = 0; i < samples; ++i) {
      const double u = static_cast<double>(i) / std::max(1, samples - 1);
      session.time_s(i) = i / 30.0;
      for (int c = 0; c < 7; ++c) {
        session.q(i, c) = std::sin(3.0 * u * speed + 0.7 * c + phase) * (1 + 0.1 * c) +
                          offset * (c + 1) / 7.0 + 0.3 * std::cos(7.0 * u + c) + noise(rng);
      }
    }
    t.sessions.push_back(std::move(session));
  }
  return t;
}

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

// The process's user + system CPU seconds: on a shared machine a steadier
// figure than wall time.
double CpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_utime.tv_sec + u.ru_utime.tv_usec * 1e-6 + u.ru_stime.tv_sec + u.ru_stime.tv_usec * 1e-6;
}

}  // namespace

int main(int argc, char** argv) {
  int n = 100000, sessions = 20;
  demoplan::Trajectories t;
  const bool recorded = argc == 3 && std::string(argv[1]) == "--trajectories";
  if (recorded) {
    t = demoplan::Trajectories::FromArtifact(demoplan::ReadArtifactFile(argv[2]));
    n = static_cast<int>(t.Stacked().rows());
    sessions = static_cast<int>(t.sessions.size());
  } else {
    char* end = nullptr;
    if (argc > 1) n = static_cast<int>(std::strtol(argv[1], &end, 10));
    if (argc > 1 && (*end != '\0' || n < 1)) n = -1;
    if (argc > 2) sessions = static_cast<int>(std::strtol(argv[2], &end, 10));
    if (argc > 3 || n < 1 || sessions < 1 || (argc > 2 && *end != '\0') || sessions > n) {
      std::fprintf(stderr,
                   "usage: neighbours_bench [N points, default 100000] [sessions, default 20]\n"
                   "       neighbours_bench --trajectories FILE.h5\n");
      return 2;
    }
    t = Synthesize(n, sessions);
  }
  const demoplan::NeighboursOptions options;
  const Eigen::MatrixXd points = demoplan::NeighbourSpace(t, options);
  auto& reporter = demoplan::SilentReporter();

  const double cpu0 = CpuSeconds();
  const auto start = std::chrono::steady_clock::now();
  const demoplan::NeighbourGraph isomap = demoplan::BuildSpatialGraph(points, options, reporter);
  const double isomap_s = Seconds(start);
  const double cpu1 = CpuSeconds();
  const auto st_start = std::chrono::steady_clock::now();
  const demoplan::NeighbourGraph st =
      demoplan::BuildStGraph(points, t.SessionOffsets(), options, reporter);
  const double st_s = Seconds(st_start);
  const double total_s = Seconds(start);
  const double cpu2 = CpuSeconds();
  double load[3] = {0, 0, 0};
  getloadavg(load, 3);

  std::printf("neighbours_bench: N = %d points, 7-D, %d sessions (k = %d, K = %d, w = %d, tvwin = %d)\n",
              n, sessions, options.k, options.st_K, options.st_window, options.st_trivial_window);
  std::printf("  isomap   %8.3f s  %7.3f s CPU  %10.0f points/s  %lld edges, %d components\n",
              isomap_s, cpu1 - cpu0, n / isomap_s, static_cast<long long>(isomap.edges() / 2),
              isomap.connectivity.value("components", 0));
  std::printf("  stisomap %8.3f s  %7.3f s CPU  %10.0f points/s  %lld edges, %zu correspondences, "
              "%.1f%% certified, %d retries\n",
              st_s, cpu2 - cpu1, n / st_s, static_cast<long long>(st.edges() / 2), st.correspondences.size(),
              100.0 * st.connectivity.value("st_certified", 0.0), st.connectivity.value("st_retries", 0));
  std::printf("  both     %8.3f s  %7.3f s CPU  %10.0f points/s  (target: N = 100,000 under 10 s%s)\n",
              total_s, cpu2 - cpu0, n / total_s,
              n == 100000 && !recorded ? (total_s < 10 ? ": met" : ": missed") : "");
  std::printf("  load average: %.2f %.2f %.2f\n", load[0], load[1], load[2]);
  return 0;
}
