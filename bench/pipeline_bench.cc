// Whole `demoplan` processes on simulated demonstration data, as a user runs
// them: each command is a child process whose wall time and peak resident
// memory are measured here (wait4), and each stage's seconds are read from
// the run record it writes.
//
//   pipeline_bench [--only lab|residual|million] [--dataset DIR] [--keep DIR]
//
// lab:      `demoplan simulate --scenario wam-touch3 --experienced 50
//           --inexperienced 50 --sessions 10` (1,000 sessions), then the full
//           default `demoplan run`; targets < 60 s wall, < 2 GiB peak, and
//           the neighbours stage (both graphs, exact) < 10 s.
// residual: 60 sessions of the same scenario (about 10,000 points after
//           denoising), `demoplan run --until residual` (svd, isomap and
//           stisomap, all exact) against scikit-learn's Isomap alone on the
//           same denoised points (n_neighbors = neighbours.k); target >= 10x
//           faster and less memory.
// million:  a dataset of 200 sessions x 5,000 samples (25 Hz, 7 channels:
//           paths over a swiss roll rotated into 7-D) written here, so that
//           denoising keeps all 1,000,000 points; `demoplan run --until
//           neighbours`, then `demoplan run --until embed` (landmark mode) in
//           a second process, whose CPU time over wall time is the embed
//           stages' use of the cores; target < 30 s wall for that process,
//           both cores busy. Its stages run side by side, so their seconds
//           overlap and are not summed into the ratio.
// --dataset uses an existing dataset for the lab run instead of simulating.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <random>
#include <vector>

#include <nlohmann/json.hpp>

namespace fs = std::filesystem;

namespace {

struct Process {
  double seconds = 0;
  double peak_mib = 0;
  double cpu_seconds = 0;  // user + system, the child and its children
  int status = -1;
  std::string out;  // standard output
};

// Runs argv as a child process (standard output captured, standard error
// to a log file) and measures it.
Process Run(const std::vector<std::string>& argv, const fs::path& log) {
  int fds[2];
  if (pipe(fds) != 0) std::abort();
  const auto start = std::chrono::steady_clock::now();
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    dup2(fds[1], 1);
    if (FILE* err = std::fopen(log.c_str(), "w")) dup2(fileno(err), 2);
    std::vector<char*> args;
    for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    execv(args[0], args.data());
    _exit(127);
  }
  close(fds[1]);
  Process p;
  char buf[4096];
  for (ssize_t got; (got = read(fds[0], buf, sizeof buf)) > 0;) p.out.append(buf, got);
  close(fds[0]);
  int status = 0;
  rusage usage{};
  wait4(pid, &status, 0, &usage);
  p.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  p.peak_mib = usage.ru_maxrss / 1024.0;
  p.cpu_seconds = usage.ru_utime.tv_sec + usage.ru_utime.tv_usec * 1e-6 + usage.ru_stime.tv_sec +
                  usage.ru_stime.tv_usec * 1e-6;
  p.status = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return p;
}

Process MustRun(const std::vector<std::string>& argv, const fs::path& log) {
  Process p = Run(argv, log);
  if (p.status != 0) {
    std::string command;
    for (const std::string& a : argv) command += a + " ";
    std::fprintf(stderr, "failed (exit %d): %s\nsee %s\n", p.status, command.c_str(), log.c_str());
    std::exit(1);
  }
  return p;
}

// The newest run record of a workdir but `skip` (0: the newest).
nlohmann::json LastRunRecordBefore(const fs::path& workdir, int skip) {
  std::vector<fs::path> records;
  for (const auto& entry : fs::directory_iterator(workdir / "runs")) {
    if (entry.path().extension() == ".json") records.push_back(entry.path());
  }
  std::sort(records.begin(), records.end());
  std::ifstream in(records.at(records.size() - 1 - skip));
  return nlohmann::json::parse(in);
}

nlohmann::json LastRunRecord(const fs::path& workdir) { return LastRunRecordBefore(workdir, 0); }

// Prints every stage; returns the seconds and CPU seconds of the one named,
// or of its group (null when absent).
nlohmann::json PrintStages(const nlohmann::json& record, const std::string& name) {
  nlohmann::json found;
  for (const auto& stage : record.at("stages")) {
    const double s = stage.at("seconds").get<double>();
    // cpu_seconds is the process's CPU time over the stage (stages that ran
    // side by side count in each other's figure).
    const double cpu = stage.value("cpu_seconds", 0.0);
    std::printf("    %-19s %8.2f s wall %8.2f s CPU (%3.0f%%)  %s\n",
                stage.at("name").get<std::string>().c_str(), s, cpu, s > 0 ? 100 * cpu / s : 0.0,
                stage.value("summary", "").substr(0, 90).c_str());
    // "neighbours": both graph stages, neighbours.isomap and neighbours.stisomap.
    const std::string stage_name = stage.at("name");
    if (!name.empty() && (stage_name == name || stage_name.rfind(name + ".", 0) == 0)) {
      if (found.is_null()) found = {{"seconds", 0.0}, {"cpu_seconds", 0.0}};
      found["seconds"] = found["seconds"].get<double>() + s;
      found["cpu_seconds"] = found["cpu_seconds"].get<double>() + cpu;
    }
  }
  return found;
}

fs::path Simulate(const fs::path& out, int experienced, int inexperienced, int sessions,
                  const fs::path& logs) {
  MustRun({DEMOPLAN_BINARY, "simulate", "--scenario", "wam-touch3", "--experienced",
           std::to_string(experienced), "--inexperienced", std::to_string(inexperienced),
           "--sessions", std::to_string(sessions), "--out", out.string()},
          logs / "simulate.log");
  return out;
}

// Other work on the machine makes wall times longer: printed with each part.
void PrintLoad() {
  double load[3] = {0, 0, 0};
  if (getloadavg(load, 3) == 3) std::printf("  load average: %.2f %.2f %.2f\n", load[0], load[1], load[2]);
}

const char* Met(bool ok) { return ok ? "met" : "NOT met"; }

void Lab(const fs::path& root, fs::path dataset) {
  std::printf("\n== lab scale: full default `demoplan run` on 1,000 wam-touch3 sessions ==\n");
  if (dataset.empty()) dataset = Simulate(root / "wam1000", 50, 50, 10, root);
  const fs::path work = root / "w_lab";
  const Process run = MustRun({DEMOPLAN_BINARY, "run", "--quiet", "--dataset", dataset.string(),
                               "--workdir", work.string()},
                              root / "lab_run.log");
  const nlohmann::json record = LastRunRecord(work);
  std::printf("  stages (run record %s):\n", record.value("run_id", "").c_str());
  const nlohmann::json nb = PrintStages(record, "neighbours");
  const double neighbours = nb.is_null() ? 0.0 : nb.value("seconds", 0.0);
  std::printf("  whole process: %.1f s wall, %.1f s CPU (%.0f%% of one core; target < 60 s wall: %s, "
              "ratio %.2f), peak %.0f MiB (target < 2048 MiB: %s, ratio %.2f)\n",
              run.seconds, run.cpu_seconds, 100 * run.cpu_seconds / run.seconds, Met(run.seconds < 60),
              run.seconds / 60, run.peak_mib, Met(run.peak_mib < 2048), run.peak_mib / 2048);
  // On a shared machine the wall time says little; the CPU time spread over
  // every core is the least a quiet machine could take.
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  std::printf("  CPU / cores = %.1f s: the wall time's floor on this machine when it is quiet\n",
              run.cpu_seconds / cores);
  std::printf("  neighbours, both graphs, exact: %.2f s wall, %.2f s CPU (target < 10 s: %s, ratio "
              "%.2f)\n",
              neighbours, nb.is_null() ? 0.0 : nb.value("cpu_seconds", 0.0), Met(neighbours < 10),
              neighbours / 10);
  PrintLoad();
}

void Residual(const fs::path& root) {
  std::printf("\n== N ~ 10,000: `demoplan run --until residual` against scikit-learn's Isomap ==\n");
  const fs::path dataset = Simulate(root / "wam60", 3, 3, 10, root);
  const fs::path work = root / "w_residual";
  const Process run = MustRun({DEMOPLAN_BINARY, "run", "--quiet", "--until", "residual",
                               "--dataset", dataset.string(), "--workdir", work.string()},
                              root / "residual_run.log");
  const nlohmann::json record = LastRunRecord(work);
  std::printf("  stages (run record %s):\n", record.value("run_id", "").c_str());
  PrintStages(record, "");
  const int k = record.at("params").at("neighbours.k").get<int>();
  // The denoised points, the same the graphs were built from.
  std::string denoised;
  for (const auto& stage : record.at("stages")) {
    if (stage.at("name") == "denoise") denoised = stage.at("key").get<std::string>();
  }
  const fs::path h5 = work / "store" / "trajectories" / (denoised + ".h5");
  const fs::path csv = root / "denoised.csv";
  const fs::path script = root / "to_csv.py";
  {
    std::ofstream out(script);
    out << "import sys, h5py, numpy as np\n"
           "q = h5py.File(sys.argv[1], 'r')['q'][:]\n"
           "np.savetxt(sys.argv[2], q, delimiter=',', fmt='%.17g')\n"
           "print(q.shape[0])\n";
  }
  const Process convert = MustRun({"/usr/bin/python3", script.string(), h5.string(), csv.string()},
                                  root / "to_csv.log");
  const int points = std::atoi(convert.out.c_str());
  const Process sk = MustRun({"/usr/bin/python3", DEMOPLAN_SOURCE_DIR "/tests/oracle/isomap_oracle.py",
                              csv.string(), std::to_string(k), "2", "-"},
                             root / "sklearn.log");
  double fit = 0, fit_kib = 0;
  std::sscanf(sk.out.c_str(), "seconds %lf peak_kib %lf", &fit, &fit_kib);
  std::printf("  %d points, neighbours.k = %d\n", points, k);
  std::printf("  demoplan run --until residual: %.2f s wall, %.2f s CPU, peak %.0f MiB\n", run.seconds,
              run.cpu_seconds, run.peak_mib);
  std::printf("  scikit-learn Isomap(n_neighbors=%d, n_components=2): fit %.2f s, process %.2f s "
              "wall, %.2f s CPU, peak %.0f MiB\n", k, fit, sk.seconds, sk.cpu_seconds, sk.peak_mib);
  const double ratio = fit / run.seconds;
  std::printf("  speed: scikit-learn's fit alone / demoplan's whole process = %.2fx (target >= 10x: %s)\n",
              ratio, Met(ratio >= 10));
  // On a shared machine wall time depends on what else runs; CPU time much
  // less so (scikit-learn's fit is mostly one thread, demoplan uses all cores).
  std::printf("  CPU time: scikit-learn's process / demoplan's process = %.2fx\n",
              sk.cpu_seconds / run.cpu_seconds);
  std::printf("  memory: demoplan / scikit-learn = %.2f (target < 1: %s)\n", run.peak_mib / sk.peak_mib,
              Met(run.peak_mib < sk.peak_mib));
  PrintLoad();
}


// 200 sessions of 5,000 samples at 25 Hz: each a smooth path (u(t), v(t))
// over a swiss roll (u cos u, v, u sin u), rotated into 7-D by a fixed
// random orthogonal matrix. The path never rests, so denoising keeps every
// sample.
fs::path WriteMillionDataset(const fs::path& dir) {
  constexpr int kSessions = 200, kSamples = 5000;
  constexpr double kRate = 25.0, kPi = 3.14159265358979323846;
  fs::create_directories(dir / "sessions");
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  double rotation[7][7];
  {
    // Gram-Schmidt of a random matrix.
    std::normal_distribution<double> normal;
    for (auto& row : rotation) for (double& v : row) v = normal(rng);
    for (int i = 0; i < 7; ++i) {
      for (int j = 0; j < i; ++j) {
        double dot = 0;
        for (int c = 0; c < 7; ++c) dot += rotation[i][c] * rotation[j][c];
        for (int c = 0; c < 7; ++c) rotation[i][c] -= dot * rotation[j][c];
      }
      double norm = 0;
      for (int c = 0; c < 7; ++c) norm += rotation[i][c] * rotation[i][c];
      for (int c = 0; c < 7; ++c) rotation[i][c] /= std::sqrt(norm);
    }
  }
  std::ofstream yaml(dir / "dataset.yaml");
  yaml << "name: million\ndescription: swiss-roll paths in 7-D for the landmark benchmark\n"
          "channels:\n";
  for (int c = 0; c < 7; ++c) yaml << "  - {name: q" << c + 1 << ", unit: rad}\n";
  yaml << "sessions:\n";
  for (int s = 0; s < kSessions; ++s) {
    const std::string file = "sessions/s" + std::to_string(s) + ".csv";
    yaml << "  - {file: " << file << ", demonstrator: d" << s % 10 << "}\n";
    const double pu = unit(rng) * 2 * kPi, pv = unit(rng) * 2 * kPi;
    const double tu = 30 + 40 * unit(rng), tv = 20 + 40 * unit(rng);
    std::ofstream csv(dir / file);
    csv << "time,q1,q2,q3,q4,q5,q6,q7\n";
    char line[256];
    for (int i = 0; i < kSamples; ++i) {
      const double t = i / kRate;
      const double u = 1.5 * kPi * (2 + std::sin(2 * kPi * t / tu + pu));
      const double v = 10 * (1 + std::sin(2 * kPi * t / tv + pv));
      const double roll[7] = {0.1 * u * std::cos(u), 0.1 * v, 0.1 * u * std::sin(u), 0, 0, 0, 0};
      int at = std::snprintf(line, sizeof line, "%.2f", t);
      for (int c = 0; c < 7; ++c) {
        double q = 0;
        for (int k = 0; k < 3; ++k) q += rotation[c][k] * roll[k];
        at += std::snprintf(line + at, sizeof line - at, ",%.6f", q);
      }
      csv << line << "\n";
    }
  }
  return dir;
}

void Million(const fs::path& root) {
  std::printf("\n== landmark embedding of 1,000,000 points: `demoplan run --until embed` ==\n");
  const fs::path dataset = WriteMillionDataset(root / "million");
  const fs::path work = root / "w_million";
  const Process upstream = MustRun({DEMOPLAN_BINARY, "run", "--quiet", "--until", "neighbours",
                                    "--dataset", dataset.string(), "--workdir", work.string()},
                                   root / "million_neighbours.log");
  PrintLoad();
  const Process run = MustRun({DEMOPLAN_BINARY, "run", "--quiet", "--until", "embed", "--dataset",
                               dataset.string(), "--workdir", work.string()},
                              root / "million_embed.log");
  PrintLoad();
  const nlohmann::json first = LastRunRecordBefore(work, 1);
  const nlohmann::json record = LastRunRecord(work);
  std::printf("  upstream stages (run record %s; %.1f s wall, %.1f s CPU, peak %.0f MiB):\n",
              first.value("run_id", "").c_str(), upstream.seconds, upstream.cpu_seconds,
              upstream.peak_mib);
  PrintStages(first, "");
  std::printf("  embed (run record %s):\n", record.value("run_id", "").c_str());
  PrintStages(record, "embed");
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  std::printf("  embed process: %.2f s wall, %.2f s CPU, %.2f of %u cores busy, peak %.0f MiB "
              "(docs/design.md: < 4096 MiB: %s)\n",
              run.seconds, run.cpu_seconds, run.cpu_seconds / run.seconds, cores, run.peak_mib,
              Met(run.peak_mib < 4096));
  std::printf("  landmark embedding, the embed process's wall time: %.2f s (target < 30 s: %s, ratio "
              "%.2f)\n",
              run.seconds, Met(run.seconds < 30), run.seconds / 30);
  std::printf("  CPU / cores = %.1f s: the wall time's floor on this machine when it is quiet\n",
              run.cpu_seconds / cores);
}

}  // namespace

int main(int argc, char** argv) {
  std::string only;
  fs::path dataset, keep;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--only") {
      only = argv[i + 1];
    } else if (flag == "--dataset") {
      dataset = argv[i + 1];
    } else if (flag == "--keep") {
      keep = argv[i + 1];
    } else {
      std::fprintf(stderr, "usage: pipeline_bench [--only lab|residual|million] [--dataset DIR] [--keep DIR]\n");
      return 2;
    }
  }
  const fs::path root = keep.empty() ? fs::temp_directory_path() /
                                           ("demoplan_pipeline_bench_" + std::to_string(getpid()))
                                     : keep;
  fs::remove_all(root);
  fs::create_directories(root);
  std::printf("cores: %u (std::thread::hardware_concurrency)\n", std::thread::hardware_concurrency());
  if (only.empty() || only == "residual") Residual(root);
  if (only.empty() || only == "lab") Lab(root, dataset);
  if (only.empty() || only == "million") Million(root);
  if (keep.empty()) fs::remove_all(root);
  return 0;
}
