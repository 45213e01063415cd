#include "pipeline/huge_pages.h"

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace demoplan {
namespace {

constexpr char kReportTo[] = "DEMOPLAN_HUGE_PAGES_TEST_REPORT";

TEST(HugePages, TheTunableIsAddedUnlessGlibcMallocHugetlbIsSet) {
  EXPECT_EQ(TunablesWithHugePages(nullptr), "glibc.malloc.hugetlb=1");
  EXPECT_EQ(TunablesWithHugePages(""), "glibc.malloc.hugetlb=1");
  EXPECT_EQ(TunablesWithHugePages("glibc.malloc.arena_max=2"), "glibc.malloc.arena_max=2:glibc.malloc.hugetlb=1");
  EXPECT_EQ(TunablesWithHugePages("glibc.malloc.hugetlbx=1"), "glibc.malloc.hugetlbx=1:glibc.malloc.hugetlb=1");
  EXPECT_EQ(TunablesWithHugePages("glibc.malloc.hugetlb=0"), std::nullopt);
  EXPECT_EQ(TunablesWithHugePages("glibc.malloc.arena_max=2:glibc.malloc.hugetlb=2"), std::nullopt);
}

// Huge pages mapped into this process (kB), from /proc/self/smaps_rollup.
long AnonHugePagesKb() {
  std::ifstream in("/proc/self/smaps_rollup");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("AnonHugePages:", 0) == 0) return std::stol(line.substr(14));
  }
  return -1;
}

// The value of `name` in the environment this process was exec'd with, or
// "(unset)" (glibc may rewrite GLIBC_TUNABLES there, keeping one item).
std::string StartingValue(const std::string& name) {
  std::ifstream in("/proc/self/environ", std::ios::binary);
  for (std::string item; std::getline(in, item, '\0');) {
    if (item.rfind(name + "=", 0) == 0) return item.substr(name.size() + 1);
  }
  return "(unset)";
}

// Run by the test below in a process of its own: restarts as main does,
// touches a 64 MiB block from malloc, and writes how much of the process is
// on huge pages and what its environment says afterwards.
TEST(HugePages, ReportsItsEnvironment) {
  const char* report = std::getenv(kReportTo);
  if (report == nullptr) GTEST_SKIP() << "runs only as the restart test's child";
  std::ifstream cmdline("/proc/self/cmdline", std::ios::binary);
  std::vector<std::string> words;
  for (std::string word; std::getline(cmdline, word, '\0');) words.push_back(word);
  std::vector<char*> argv;
  for (std::string& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  RestartWithHugePages(argv.data());
  const std::size_t bytes = std::size_t{64} << 20;
  char* block = static_cast<char*>(std::malloc(bytes));
  ASSERT_NE(block, nullptr);
  for (std::size_t at = 0; at < bytes; at += 4096) block[at] = 1;
  const long huge = AnonHugePagesKb();
  std::free(block);
  const char* now = std::getenv("GLIBC_TUNABLES");
  std::ofstream(report) << huge << "\n"
                        << (now ? now : "(unset)") << "\n"
                        << (std::getenv("DEMOPLAN_GLIBC_TUNABLES_BEFORE") ? "marker left" : "no marker") << "\n"
                        << StartingValue("GLIBC_TUNABLES") << "\n";
}

struct Seen {
  long huge_kb = -1;
  std::string afterwards, marker, started_with;
};

// Execs this test binary as the child above with GLIBC_TUNABLES = `tunables`
// (nullptr: unset).
Seen RunChild(const char* tunables) {
  const std::string report = (std::filesystem::temp_directory_path() /
                              ("huge_pages_" + std::to_string(getpid()) + ".txt")).string();
  std::filesystem::remove(report);
  const pid_t pid = fork();
  if (pid == 0) {
    setenv(kReportTo, report.c_str(), 1);
    if (tunables) {
      setenv("GLIBC_TUNABLES", tunables, 1);
    } else {
      unsetenv("GLIBC_TUNABLES");
    }
    execl("/proc/self/exe", "huge_pages_test", "--gtest_filter=HugePages.ReportsItsEnvironment", nullptr);
    _exit(127);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  std::ifstream in(report);
  Seen seen;
  std::string huge;
  std::getline(in, huge);
  if (!huge.empty()) seen.huge_kb = std::stol(huge);
  std::getline(in, seen.afterwards);
  std::getline(in, seen.marker);
  std::getline(in, seen.started_with);
  std::filesystem::remove(report);
  return seen;
}

// The machine's transparent huge page mode: "always", "madvise", "never"
// ("" without THP).
std::string HugePageMode() {
  std::ifstream mode("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string text;
  std::getline(mode, text);
  const std::size_t open = text.find('['), close = text.find(']');
  return open == std::string::npos || close == std::string::npos ? "" : text.substr(open + 1, close - open - 1);
}

TEST(HugePages, TheRestartTurnsHugePagesOnAndPutsTheEnvironmentBack) {
  if (HugePageMode() != "madvise") GTEST_SKIP() << "huge pages are not given on request here: no restart";
  const Seen unset = RunChild(nullptr);
  EXPECT_EQ(unset.started_with, "glibc.malloc.hugetlb=1");  // restarted with the tunable
  EXPECT_GE(unset.huge_kb, 2048);                           // and glibc asked for huge pages
  EXPECT_EQ(unset.afterwards, "(unset)");
  EXPECT_EQ(unset.marker, "no marker");
  const Seen other = RunChild("glibc.malloc.arena_max=4");
  EXPECT_GE(other.huge_kb, 2048);
  EXPECT_EQ(other.afterwards, "glibc.malloc.arena_max=4");
  EXPECT_EQ(other.marker, "no marker");
  // The user's own setting stands: no restart, no huge pages.
  const Seen own = RunChild("glibc.malloc.hugetlb=0");
  EXPECT_EQ(own.started_with, "glibc.malloc.hugetlb=0");
  EXPECT_EQ(own.afterwards, "glibc.malloc.hugetlb=0");
  EXPECT_EQ(own.huge_kb, 0);
}

}  // namespace
}  // namespace demoplan
