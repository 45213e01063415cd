#ifndef DEMOPLAN_TESTS_FUZZ_FUZZ_SUPPORT_H_
#define DEMOPLAN_TESTS_FUZZ_FUZZ_SUPPORT_H_

// What every fuzz target shares: a scratch folder of its own, and the rule
// that a reader may only fail with InputError (exit 2 for the user). Any
// other exception is a bug, reported as a crash.

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>

#include "common/error.h"

namespace demoplan::fuzz {

inline const std::filesystem::path& Scratch() {
  static const std::filesystem::path dir = [] {
    auto d = std::filesystem::temp_directory_path() /
             ("demoplan_fuzz_" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    std::atexit([] {
      std::error_code ec;
      std::filesystem::remove_all(std::filesystem::temp_directory_path() /
                                      ("demoplan_fuzz_" + std::to_string(::getpid())),
                                  ec);
    });
    return d;
  }();
  return dir;
}

inline std::string WriteInput(const std::string& name, const std::uint8_t* data, std::size_t size) {
  const auto path = Scratch() / name;
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path.string();
}

// Runs `read`; an InputError is the expected refusal, anything else aborts.
template <class Fn>
void ExpectOnlyInputErrors(Fn&& read) {
  try {
    read();
  } catch (const InputError&) {
  } catch (const std::exception& e) {
    std::fprintf(stderr, "not an InputError: %s\n", e.what());
    std::abort();
  }
}

}  // namespace demoplan::fuzz

#endif  // DEMOPLAN_TESTS_FUZZ_FUZZ_SUPPORT_H_
