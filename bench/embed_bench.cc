// Exact Isomap against scikit-learn on a 7-D swiss roll (the 3-D roll, 4 zero
// columns, a random rotation; k = 10, 2 components), and landmark mode at a
// million points. Each demoplan run is a forked child, so that its peak
// memory is its own; scikit-learn runs in /usr/bin/python3 from this process.
//
//   embed_bench                      N = 1,300, 5,000, 10,000 and 1,000,000
//   embed_bench --sizes 1300,5000    only these exact comparisons
//   embed_bench --no-million         skip the landmark run
//   embed_bench --million-only
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "stages/embed/embed.h"
#include "stages/neighbours/neighbours.h"
#include "testing/manifolds.h"

namespace {

using namespace demoplan;
using Clock = std::chrono::steady_clock;

struct Measure {
  double seconds = 0;        // whole embedding: graph, geodesics, MDS
  double graph_seconds = 0;  // of which the k-NN graph
  double peak_mib = 0;
  std::string note;
};

double PeakMiB() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss / 1024.0;
}

// Runs fn in a forked child and returns what it measured.
template <class Fn>
Measure InChild(Fn fn) {
  int fds[2];
  if (pipe(fds) != 0) std::abort();
  const pid_t pid = fork();
  if (pid == 0) {
    close(fds[0]);
    Measure m = fn();
    m.peak_mib = PeakMiB();
    const std::string line = std::to_string(m.seconds) + " " + std::to_string(m.graph_seconds) +
                             " " + std::to_string(m.peak_mib) + " " + m.note + "\n";
    if (write(fds[1], line.data(), line.size()) < 0) _exit(1);
    _exit(0);
  }
  close(fds[1]);
  std::string text;
  char buf[512];
  for (ssize_t got; (got = read(fds[0], buf, sizeof buf)) > 0;) text.append(buf, got);
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  Measure m;
  std::istringstream in(text);
  in >> m.seconds >> m.graph_seconds >> m.peak_mib;
  std::getline(in, m.note);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || text.empty()) m.note = "child failed";
  return m;
}

Measure Demoplan(const Eigen::MatrixXd& x, int landmarks, int dims) {
  return InChild([&] {
    Measure m;
    const auto start = Clock::now();
    NeighboursOptions no;
    no.k = 10;
    const NeighbourGraph graph = BuildSpatialGraph(x, no, SilentReporter());
    m.graph_seconds = std::chrono::duration<double>(Clock::now() - start).count();
    EmbedOptions eo;
    eo.dims = dims;
    eo.landmarks = landmarks;
    const MethodEmbedding e = EmbedGraph(graph, eo, SilentReporter());
    m.seconds = std::chrono::duration<double>(Clock::now() - start).count();
    m.note = e.info.value("mode", "") + ", " + e.info.value("solver", "");
    return m;
  });
}

Measure Sklearn(const Eigen::MatrixXd& x) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("embed_bench_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const std::string points = (dir / "points.csv").string();
  {
    std::ofstream out(points);
    out.precision(17);
    for (Eigen::Index i = 0; i < x.rows(); ++i) {
      for (Eigen::Index c = 0; c < x.cols(); ++c) out << (c ? "," : "") << x(i, c);
      out << "\n";
    }
  }
  const std::string command = "/usr/bin/python3 " DEMOPLAN_SOURCE_DIR
                              "/tests/oracle/isomap_oracle.py " + points + " 10 2 -";
  Measure m;
  FILE* p = popen(command.c_str(), "r");
  char line[256] = {0};
  double kib = 0;
  if (p && std::fgets(line, sizeof line, p) &&
      std::sscanf(line, "seconds %lf peak_kib %lf", &m.seconds, &kib) == 2) {
    m.peak_mib = kib / 1024.0;
  } else {
    m.note = "scikit-learn failed";
  }
  if (p) pclose(p);
  std::filesystem::remove_all(dir);
  return m;
}

std::vector<int> ParseSizes(const std::string& text) {
  std::vector<int> sizes;
  std::stringstream in(text);
  for (std::string item; std::getline(in, item, ',');) sizes.push_back(std::stoi(item));
  return sizes;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> sizes{1300, 5000, 10000};
  bool million = true, exact = true;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--sizes" && i + 1 < argc) {
      sizes = ParseSizes(argv[++i]);
    } else if (arg == "--no-million") {
      million = false;
    } else if (arg == "--million-only") {
      exact = false;
    } else {
      std::fprintf(stderr, "usage: embed_bench [--sizes N,N,...] [--no-million] [--million-only]\n");
      return 2;
    }
  }

  if (exact) {
    std::printf("exact Isomap, 7-D swiss roll, k = 10, 2 components (seconds include the k-NN graph)\n");
    std::printf("%8s  %10s %10s %8s  %12s %12s %8s\n", "N", "demoplan s", "sklearn s", "speedup",
                "demoplan MiB", "sklearn MiB", "memory");
    for (int n : sizes) {
      const Eigen::MatrixXd x = manifolds::SwissRoll7(n, 2026);
      const Measure ours = Demoplan(x, 0, 2);
      const Measure theirs = Sklearn(x);
      std::printf("%8d  %10.3f %10.3f %7.1fx  %12.1f %12.1f %7.2fx  (%s; graph %.3f s)%s\n", n,
                  ours.seconds, theirs.seconds, theirs.seconds / ours.seconds, ours.peak_mib,
                  theirs.peak_mib, ours.peak_mib / theirs.peak_mib, ours.note.c_str(),
                  ours.graph_seconds, theirs.note.empty() ? "" : (" " + theirs.note).c_str());
      std::fflush(stdout);
    }
  }
  if (million) {
    const int n = 1'000'000;
    const Eigen::MatrixXd x = manifolds::SwissRoll7(n, 2026);
    const Measure m = Demoplan(x, kAutoLandmarks, EmbedOptions{}.dims);
    std::printf("landmark Isomap, N = %d, embed.dims = %d, embed.landmarks = auto: %.1f s "
                "(graph %.1f s), peak %.0f MiB (%s); target < 300 s, < 4096 MiB\n",
                n, EmbedOptions{}.dims, m.seconds, m.graph_seconds, m.peak_mib, m.note.c_str());
  }
  return 0;
}
