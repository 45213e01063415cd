#ifndef DEMOPLAN_PIPELINE_CLI_H_
#define DEMOPLAN_PIPELINE_CLI_H_

#include <functional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

namespace demoplan {

// One `demoplan <command>`: Setup adds the command's options to its CLI11
// subcommand and returns the function that runs it (returning the exit
// code). User errors are thrown as InputError (exit 2) or PlanRefused
// (exit 3); main turns them into messages and exit codes.
struct CommandDef {
  const char* name;
  const char* help;
  std::function<std::function<int()>(CLI::App&)> setup;
};

// `status --exit-code` when a stage is stale, as `git diff --exit-code`
// exits 1 when there are differences.
inline constexpr int kStaleExitCode = 1;

// The table of commands, in the order `demoplan --help` lists them.
std::vector<CommandDef> Commands();

// The commands, each in its own file (cli_<name>.cc).
std::function<int()> SetupRun(CLI::App& app);
std::function<int()> SetupStatus(CLI::App& app);
std::function<int()> SetupParams(CLI::App& app);
std::function<int()> SetupDag(CLI::App& app);
std::function<int()> SetupInspect(CLI::App& app);
std::function<int()> SetupVerify(CLI::App& app);
std::function<int()> SetupStage(CLI::App& app);
std::function<int()> SetupPlan(CLI::App& app);
std::function<int()> SetupAssess(CLI::App& app);
std::function<int()> SetupDiff(CLI::App& app);
std::function<int()> SetupReport(CLI::App& app);
std::function<int()> SetupExport(CLI::App& app);
std::function<int()> SetupSweepTable(CLI::App& app);
std::function<int()> SetupSimulate(CLI::App& app);
std::function<int()> SetupInit(CLI::App& app);

// Runs the command line; returns the process exit code.
int RunCommandLine(int argc, char** argv);

}  // namespace demoplan

#endif  // DEMOPLAN_PIPELINE_CLI_H_
