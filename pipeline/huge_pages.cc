#include "pipeline/huge_pages.h"

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string_view>

namespace demoplan {
namespace {

constexpr char kTunables[] = "GLIBC_TUNABLES";
constexpr char kHugePages[] = "glibc.malloc.hugetlb=1";
// What GLIBC_TUNABLES was before the restart: "-" when it was unset,
// "=" and its value otherwise.
constexpr char kBefore[] = "DEMOPLAN_GLIBC_TUNABLES_BEFORE";

// glibc's hugetlb tunable acts only where the kernel gives huge pages to
// the memory asked for them (madvise); "always" needs no asking, "never"
// gives none.
bool HugePagesOnRequest() {
  std::ifstream mode("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string text;
  return std::getline(mode, text) && text.find("[madvise]") != std::string::npos;
}

// The running binary's path, when /proc/self/exe is the file this code was
// loaded from (under a loader, valgrind or an emulator it is another
// program, which must not be run with demoplan's arguments); "" otherwise.
std::string ThisBinary() {
  char path[4096];
  const ssize_t length = readlink("/proc/self/exe", path, sizeof path - 1);
  if (length <= 0) return "";
  path[length] = '\0';
  struct stat exe;
  if (stat(path, &exe) != 0) return "";
  // The mapping that holds this function: "start-end perms offset dev inode path".
  const auto here = reinterpret_cast<std::uintptr_t>(&ThisBinary);
  std::ifstream maps("/proc/self/maps");
  for (std::string line; std::getline(maps, line);) {
    std::istringstream fields(line);
    std::uintptr_t start = 0, end = 0;
    char dash = 0;
    std::string perms, offset, device;
    unsigned long inode = 0;
    fields >> std::hex >> start >> dash >> end >> perms >> offset >> device >> std::dec >> inode;
    if (!fields || here < start || here >= end) continue;
    return inode == exe.st_ino ? std::string(path) : "";
  }
  return "";
}

void Restore(const char* before) {
  if (before[0] == '=') {
    setenv(kTunables, before + 1, 1);
  } else {
    unsetenv(kTunables);
  }
  unsetenv(kBefore);
}

}  // namespace

std::optional<std::string> TunablesWithHugePages(const char* current) {
  if (current == nullptr || current[0] == '\0') return std::string(kHugePages);
  // Tunables are name=value items separated by colons.
  constexpr std::string_view kName = "glibc.malloc.hugetlb=";
  for (std::string_view rest(current);;) {
    const std::size_t end = rest.find(':');
    if (rest.substr(0, std::min(end, rest.size())).substr(0, kName.size()) == kName) return std::nullopt;
    if (end == std::string_view::npos) break;
    rest.remove_prefix(end + 1);
  }
  return std::string(current) + ":" + kHugePages;
}

void RestartWithHugePages(char** argv) {
  if (const char* before = std::getenv(kBefore)) {
    // The restarted process: glibc has read the tunables.
    const std::string saved(before);
    Restore(saved.c_str());
    return;
  }
  if (!HugePagesOnRequest()) return;
  const char* current = std::getenv(kTunables);
  const std::optional<std::string> wanted = TunablesWithHugePages(current);
  if (!wanted) return;
  const std::string binary = ThisBinary();
  if (binary.empty()) return;
  const std::string before = current == nullptr ? "-" : std::string("=") + current;
  if (setenv(kBefore, before.c_str(), 1) != 0 || setenv(kTunables, wanted->c_str(), 1) != 0) {
    Restore(before.c_str());
    return;
  }
  // By its own path, so that the process keeps its name (ps, pgrep).
  execv(binary.c_str(), argv);
  Restore(before.c_str());  // the restart failed: carry on without
}

}  // namespace demoplan
