#include "pipeline/huge_pages.h"

#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <string_view>

namespace demoplan {
namespace {

constexpr char kTunables[] = "GLIBC_TUNABLES";
constexpr char kHugePages[] = "glibc.malloc.hugetlb=1";
// What GLIBC_TUNABLES was before the restart: "-" when it was unset,
// "=" and its value otherwise.
constexpr char kBefore[] = "DEMOPLAN_GLIBC_TUNABLES_BEFORE";

bool HugePagesOff() {
  std::ifstream mode("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string text;
  if (!std::getline(mode, text)) return true;  // no THP in this kernel
  return text.find("[never]") != std::string::npos;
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
  if (HugePagesOff()) return;
  const char* current = std::getenv(kTunables);
  const std::optional<std::string> wanted = TunablesWithHugePages(current);
  if (!wanted) return;
  const std::string before = current == nullptr ? "-" : std::string("=") + current;
  if (setenv(kBefore, before.c_str(), 1) != 0 || setenv(kTunables, wanted->c_str(), 1) != 0) {
    Restore(before.c_str());
    return;
  }
  execv("/proc/self/exe", argv);
  Restore(before.c_str());  // the restart failed: carry on without
}

}  // namespace demoplan
