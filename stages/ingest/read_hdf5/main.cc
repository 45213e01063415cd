// demoplan-read-hdf5: reads one session HDF5 file and writes what it holds
// to standard output as the stream of hdf5_isolation.h. demoplan runs it as
// a child for every session HDF5 file, so that libhdf5's crash or endless
// walk on a hostile file ends this process, not demoplan. It is not meant
// to be run by hand; its arguments are Hdf5ReaderArguments'.

#include <sys/resource.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <exception>
#include <new>
#include <string>
#include <vector>

#include "common/error.h"
#include "common/hdf5_file.h"
#include "stages/ingest/hdf5_isolation.h"
#include "stages/ingest/ingest.h"

#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define DEMOPLAN_UNDER_ASAN 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__)
#define DEMOPLAN_UNDER_ASAN 1
#endif

#ifdef DEMOPLAN_UNDER_ASAN
// The fuzz build's child: AddressSanitizer reports a fault in demoplan's own
// code (exit 1, which fails the fuzz target), while a fault inside libhdf5
// is left to kill the process by its signal, as in a release build, where
// the parent reports the file as malformed. An allocation libhdf5 cannot
// have returns NULL, as glibc's does under RLIMIT_AS, which the sanitizer's
// reserved address space rules out here.
extern "C" const char* __asan_default_options() {
  return "detect_leaks=0:allocator_may_return_null=1:max_allocation_size_mb=2048:"
         "handle_segv=0:handle_sigbus=0:handle_sigfpe=0:handle_abort=0:handle_sigill=0";
}
#endif

namespace {

using namespace demoplan;

void Limit(int resource, rlim_t soft, rlim_t hard) {
  const rlimit limit{soft, hard};
  if (::setrlimit(resource, &limit) != 0) {
    std::perror("setrlimit");
    std::_Exit(70);
  }
}

bool WriteAll(const std::string& bytes) {
  std::size_t at = 0;
  while (at < bytes.size()) {
    const ssize_t n = ::write(1, bytes.data() + at, bytes.size() - at);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return false;
    at += static_cast<std::size_t>(n);
  }
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  Hdf5ReaderCall call;
  try {
    call = ParseHdf5ReaderArguments(std::vector<std::string>(argv + 1, argv + argc));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "demoplan-read-hdf5: %s\n", e.what());
    return 64;
  }
  // The limits come first, before the file is opened: no core dump of a
  // crash on a hostile file, a bounded CPU time (SIGXCPU, then SIGKILL at
  // the hard limit), and a bounded address space, under which an allocation
  // fails instead of the machine swapping.
  Limit(RLIMIT_CORE, 0, 0);
  if (call.cpu_s > 0) Limit(RLIMIT_CPU, call.cpu_s, call.cpu_s + 1);
#ifndef DEMOPLAN_UNDER_ASAN
  if (call.memory_mb > 0) {
    const rlim_t bytes = static_cast<rlim_t>(call.memory_mb) << 20;
    Limit(RLIMIT_AS, bytes, bytes);
  }
#endif
  IngestOptions options;
  options.hdf5_key = call.key;
  options.hdf5_time_key = call.time_key;
  options.hdf5_rate_hz = call.rate_hz;
  options.max_samples = static_cast<int>(call.max_samples);
  options.max_channels = static_cast<int>(call.max_channels);
  SilenceHdf5();
  std::string reply;
  try {
    reply = EncodeHdf5Contents(ReadHdf5InProcess(call.path, call.request, options));
  } catch (const InputError& e) {
    reply = EncodeHdf5Error(e.where(), e.problem());
  } catch (const std::bad_alloc&) {
    reply.clear();
    reply.shrink_to_fit();
    reply = EncodeHdf5Error(call.path, "reading it needs more memory than ingest.hdf5_read_mb = " +
                                           std::to_string(call.memory_mb) + " MB allows");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "demoplan-read-hdf5: %s\n", e.what());
    return 1;
  }
  return WriteAll(reply) ? 0 : 74;
}
