#ifndef DEMOPLAN_TESTING_HOSTILE_FIXTURE_H_
#define DEMOPLAN_TESTING_HOSTILE_FIXTURE_H_

// Worlds for the reliability tests: small datasets written on the fly, the
// built `demoplan` run under a time limit (a hang is a failure, not a stuck
// suite), and what a run left in its workdir.

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace demoplan::testing {

namespace fs = std::filesystem;

struct Outcome {
  int exit_code = -1;  // 128 + signal when the process was killed
  std::string output;  // standard output and error
};

// Runs a shell command line; `limit_s` kills it (exit 137) when it hangs.
inline Outcome Shell(const std::string& command, int limit_s = 120) {
  const std::string line = "timeout -s KILL " + std::to_string(limit_s) + " bash -c '" +
                           [&] {
                             std::string quoted;
                             for (char c : command) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
                             return quoted;
                           }() +
                           "' 2>&1";
  Outcome outcome;
  FILE* pipe = ::popen(line.c_str(), "r");
  if (pipe == nullptr) return outcome;
  std::array<char, 4096> buffer;
  std::size_t n;
  while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0) {
    outcome.output.append(buffer.data(), n);
  }
  const int status = ::pclose(pipe);
  outcome.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return outcome;
}

inline std::string Quote(const fs::path& p) { return "\"" + p.string() + "\""; }

// `demoplan ARGS` from the source tree.
inline Outcome Demoplan(const std::string& args, int limit_s = 300) {
  return Shell(std::string("cd ") + DEMOPLAN_SOURCE_DIR + " && " + DEMOPLAN_BINARY + " " + args,
               limit_s);
}

inline void WriteText(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream(path, std::ios::binary) << text;
}

inline std::string ReadText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// A session that moves: two channels along a smooth curve, `samples` rows
// at 50 Hz, shifted by `phase`.
inline std::string SessionCsv(int samples, double phase) {
  std::ostringstream csv;
  csv << "time,j1,j2\n";
  for (int i = 0; i < samples; ++i) {
    const double t = i * 0.02;
    csv << t << "," << std::sin(t + phase) << "," << std::cos(0.7 * t + phase) << "\n";
  }
  return csv.str();
}

// A small dataset folder: dataset.yaml naming `files` (each a session with
// the demonstrator of its index), and a CSV for every name ending in .csv
// that does not exist yet.
inline void WriteDataset(const fs::path& dir, const std::vector<std::string>& files,
                         const std::string& extra_manifest = "") {
  fs::create_directories(dir);
  std::string manifest = "name: hostile\nchannels: [j1, j2]\n" + extra_manifest + "sessions:\n";
  for (std::size_t i = 0; i < files.size(); ++i) {
    manifest += "  - {file: \"" + files[i] + "\", demonstrator: d" + std::to_string(i) + "}\n";
    const fs::path session = dir / files[i];
    std::error_code ec;
    if (files[i].size() > 4 && files[i].substr(files[i].size() - 4) == ".csv" &&
        !fs::exists(fs::symlink_status(session, ec)) && files[i].find("..") == std::string::npos &&
        files[i].front() != '/') {
      WriteText(session, SessionCsv(60, 0.3 * i));
    }
  }
  WriteText(dir / "dataset.yaml", manifest);
}

// Every file under `dir` whose name marks it temporary.
inline std::vector<std::string> Temporaries(const fs::path& dir) {
  std::vector<std::string> found;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(dir, ec);
       !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.find(".tmp-") != std::string::npos || name.rfind(".report-", 0) == 0) {
      found.push_back(it->path().string());
    }
  }
  return found;
}

// A scratch folder per test, removed afterwards.
class ScratchTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    root_ = fs::temp_directory_path() / ("demoplan_rel_" + std::to_string(::getpid()) + "_" +
                                         info->test_suite_name() + "_" + info->name());
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(root_, ec);
  }
  fs::path root_;
};

}  // namespace demoplan::testing

#endif  // DEMOPLAN_TESTING_HOSTILE_FIXTURE_H_
