#ifndef DEMOPLAN_PIPELINE_HUGE_PAGES_H_
#define DEMOPLAN_PIPELINE_HUGE_PAGES_H_

// Transparent huge pages for everything malloc hands out. The arrays the
// stages work in (geodesic rows, graphs read from the store, artifact
// datasets) run to gigabytes; on 4 KiB pages every one of those pages
// faults once and their random access misses the TLB. glibc backs its
// memory with huge pages when its tunable glibc.malloc.hugetlb is 1, but
// it reads tunables only from the environment it starts in (GLIBC_TUNABLES),
// so the process restarts itself once to set it.

#include <optional>
#include <string>

namespace demoplan {

// The GLIBC_TUNABLES value that adds glibc.malloc.hugetlb=1 to `current`
// (nullptr: unset), or nullopt when `current` already sets
// glibc.malloc.hugetlb (the user's choice stands).
std::optional<std::string> TunablesWithHugePages(const char* current);

// Called first thing in main: where this machine gives transparent huge
// pages on request (enabled = madvise) and GLIBC_TUNABLES does not already
// set glibc.malloc.hugetlb, execs the running binary again by its path with
// the same arguments and the tunable added (not when /proc/self/exe is
// another program, as under a loader or valgrind).
// In the restarted process it puts GLIBC_TUNABLES back as it was, so that
// programs demoplan starts do not inherit the setting. When the restart
// cannot be made it returns and the process carries on as it is.
void RestartWithHugePages(char** argv);

}  // namespace demoplan

#endif  // DEMOPLAN_PIPELINE_HUGE_PAGES_H_
