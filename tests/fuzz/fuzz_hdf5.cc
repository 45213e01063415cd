// The HDF5 session reader on arbitrary bytes, as demoplan reads a session
// file: in a child process, demoplan-read-hdf5 (this build's, with the
// sanitizers), every demo it lists and the operator masks. libhdf5's crash
// or endless walk in the child is an InputError naming the file, as the
// user sees it; a sanitizer's report in the child (a fault in demoplan's own
// reader: the child exits non-zero) or a reply the parent cannot decode is
// a failure.
#include <string_view>

#include "stages/ingest/hdf5_isolation.h"
#include "stages/ingest/ingest.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace demoplan;
  const std::string path = fuzz::WriteInput("session.h5", data, size);
  IngestOptions options;
  options.max_samples = 100000;
  // Well inside libFuzzer's -timeout (run_fuzzer.sh): a slow walk is the
  // child's timeout, an input error.
  options.hdf5_read_s = 1;
  Hdf5Request request;
  request.operators = true;
  request.all_logs = true;
  fuzz::ExpectOnlyInputErrors([&] {
    try {
      ReadHdf5Isolated(path, request, options);
    } catch (const InputError& e) {
      if (std::string_view(e.what()).find("returned a malformed result") != std::string_view::npos) {
        std::fprintf(stderr, "the reader's reply did not decode: %s\n", e.what());
        std::abort();
      }
      throw;
    }
  });
  return 0;
}
