#include "common/interrupt.h"

#include <signal.h>

#include <atomic>

namespace demoplan {

namespace {

std::atomic<bool> g_requested{false};

extern "C" void OnInterruptSignal(int signal_number) {
  if (g_requested.exchange(true)) {
    // The second time: stop now, as the default action would.
    ::signal(signal_number, SIG_DFL);
    ::raise(signal_number);
  }
}

}  // namespace

void InstallInterruptHandlers() {
  struct sigaction action {};
  action.sa_handler = OnInterruptSignal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;  // no SA_RESTART: a blocking read returns EINTR
  ::sigaction(SIGINT, &action, nullptr);
  ::sigaction(SIGTERM, &action, nullptr);
}

bool InterruptRequested() { return g_requested.load(std::memory_order_relaxed); }

void SetInterruptRequested(bool requested) { g_requested = requested; }

}  // namespace demoplan
