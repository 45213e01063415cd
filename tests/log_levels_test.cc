// --quiet, the default and --verbose: what each command says besides its
// output, on standard error, with the output itself unchanged.
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "testing/cli_runner.h"

namespace demoplan {
namespace {

namespace fs = std::filesystem;

struct Streams {
  int exit_code = -1;
  std::string out, err;
};

class LogLevels : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("demoplan_log_levels_" + std::to_string(::getpid()));
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  void TearDown() override { fs::remove_all(root_); }

  // Standard output and standard error apart.
  Streams Run(const std::string& args) {
    const fs::path out = root_ / "out.txt", err = root_ / "err.txt";
    const std::string command = std::string("cd '") + DEMOPLAN_SOURCE_DIR + "' && '" +
                                DEMOPLAN_BINARY + "' " + args + " >'" + out.string() + "' 2>'" +
                                err.string() + "'";
    const int status = std::system(command.c_str());
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, testing::Slurp(out.string()),
            testing::Slurp(err.string())};
  }
  std::string FirstRun(const std::string& level, const std::string& name) {
    return "run " + level + " --until denoise --dataset datasets/planar-slot --workdir '" +
           (root_ / name).string() + "'";
  }

  fs::path root_;
};

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

// The table's lines without their timings, which differ between runs.
std::vector<std::string> TableShape(const std::string& out) {
  static const std::regex kSeconds(R"( +[0-9.]+ s(  |$))");
  std::vector<std::string> shape;
  for (const auto& line : Lines(out)) {
    shape.push_back(line.rfind("run ", 0) == 0 ? "run" : std::regex_replace(line, kSeconds, " T$1"));
  }
  return shape;
}

TEST_F(LogLevels, QuietPrintsTheTableAndNothingElse) {
  const Streams quiet = Run(FirstRun("--quiet", "q"));
  ASSERT_EQ(quiet.exit_code, 0) << quiet.err;
  EXPECT_EQ(quiet.err, "");
  const auto lines = Lines(quiet.out);
  ASSERT_EQ(lines.size(), 3u) << quiet.out;
  EXPECT_EQ(lines[0].rfind("[ 1/2] ingest", 0), 0u) << lines[0];
  EXPECT_EQ(lines[1].rfind("[ 2/2] denoise", 0), 0u) << lines[1];
  EXPECT_EQ(lines[2].rfind("run ", 0), 0u) << lines[2];
}

TEST_F(LogLevels, DefaultSaysWhyEachStageRunsAndVerboseAddsTheStagesOwnLines) {
  const Streams quiet = Run(FirstRun("-q", "q"));
  const Streams normal = Run(FirstRun("", "n"));
  const Streams verbose = Run(FirstRun("--verbose", "v"));
  ASSERT_EQ(normal.exit_code, 0) << normal.err;
  ASSERT_EQ(verbose.exit_code, 0) << verbose.err;
  // The output is the same at every level.
  EXPECT_EQ(TableShape(normal.out), TableShape(quiet.out));
  EXPECT_EQ(TableShape(verbose.out), TableShape(quiet.out));
  EXPECT_EQ(normal.err, "ingest: not run before in this workdir\ndenoise: not run before in this workdir\n");
  // Verbose: every default line, in order, and more.
  const auto more = Lines(verbose.err);
  std::size_t at = 0;
  for (const auto& line : Lines(normal.err)) {
    while (at < more.size() && more[at] != line) ++at;
    EXPECT_LT(at, more.size()) << "--verbose lacks \"" << line << "\":\n" << verbose.err;
  }
  EXPECT_GT(more.size(), Lines(normal.err).size());
  EXPECT_NE(verbose.err.find("demoplan run: dataset datasets/planar-slot"), std::string::npos)
      << verbose.err;
  // denoise's own message (Reporter::Info) is its summary.
  const std::string summary = Lines(quiet.out)[1].substr(Lines(quiet.out)[1].find(" s  ") + 4);
  EXPECT_NE(verbose.err.find("denoise: " + summary), std::string::npos) << verbose.err;
}

TEST_F(LogLevels, ErrorsKeepTheirTextAndExitCodeAtEveryLevel) {
  const std::string bad = " --workdir '" + (root_ / "e").string() + "' --set neighbours.kk=3";
  const Streams normal = Run("run" + bad);
  EXPECT_EQ(normal.exit_code, 2);
  EXPECT_NE(normal.err.find("error: "), std::string::npos) << normal.err;
  for (const char* level : {" --quiet", " --verbose"}) {
    const Streams r = Run(std::string("run") + level + bad);
    EXPECT_EQ(r.exit_code, 2) << level;
    EXPECT_EQ(r.err, normal.err) << level;
    EXPECT_EQ(r.out, "") << level;
  }
}

TEST_F(LogLevels, EveryCommandTakesTheLevelsAndNotBoth) {
  for (const char* command : {"params", "dag", "verify --workdir /nonexistent-demoplan"}) {
    const Streams normal = Run(command);
    const Streams quiet = Run(std::string(command) + " --quiet");
    EXPECT_EQ(quiet.exit_code, normal.exit_code) << command;
    EXPECT_EQ(quiet.out, normal.out) << command;
    EXPECT_EQ(Run(std::string(command) + " -v").exit_code, normal.exit_code) << command;
  }
  const Streams both = Run("params -q -v");
  EXPECT_EQ(both.exit_code, 2);
  EXPECT_NE(both.err.find("excludes"), std::string::npos) << both.err;
}

}  // namespace
}  // namespace demoplan
