#ifndef DEMOPLAN_COMMON_INTERRUPT_H_
#define DEMOPLAN_COMMON_INTERRUPT_H_

// Ctrl-C (SIGINT) and SIGTERM ask the process to stop: long loops and
// waits poll InterruptRequested() and throw Cancelled (reporter.h), which
// unwinds through every writer's clean-up and ends as exit code 130. A
// second signal ends the process at once; the next run on the workdir
// removes what that leaves.

namespace demoplan {

void InstallInterruptHandlers();
bool InterruptRequested();
// For tests: as if the user pressed Ctrl-C (or not).
void SetInterruptRequested(bool requested);

// The exit code of a run stopped by SIGINT (128 + 2), as shells report it.
inline constexpr int kInterruptedExitCode = 130;

}  // namespace demoplan

#endif  // DEMOPLAN_COMMON_INTERRUPT_H_
