#ifndef DEMOPLAN_TESTING_CLI_RUNNER_H_
#define DEMOPLAN_TESTING_CLI_RUNNER_H_

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

namespace demoplan::testing {

struct CommandResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};

// Runs the built `demoplan` with `args` (shell words) from the source tree;
// `stderr_too` false keeps only standard output (for --json).
inline CommandResult Demoplan(const std::string& args, bool stderr_too = true) {
  const std::string command = std::string("cd '") + DEMOPLAN_SOURCE_DIR + "' && '" +
                              DEMOPLAN_BINARY + "' " + args +
                              (stderr_too ? " 2>&1" : " 2>/dev/null");
  CommandResult result;
  FILE* pipe = ::popen(command.c_str(), "r");
  if (pipe == nullptr) return result;
  std::array<char, 4096> buffer;
  std::size_t n;
  while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0) result.output.append(buffer.data(), n);
  const int status = ::pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

// The whole of a file, as bytes ("" when it cannot be read).
inline std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace demoplan::testing

#endif  // DEMOPLAN_TESTING_CLI_RUNNER_H_
