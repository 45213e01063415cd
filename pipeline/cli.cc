#include "pipeline/cli.h"

#include "pipeline/log.h"

#include <filesystem>
#include <iostream>
#include <map>
#include <new>

#include "common/error.h"
#include "common/file_io.h"
#include "common/interrupt.h"
#include "common/reporter.h"

namespace demoplan {

std::vector<CommandDef> Commands() {
  return {
      {"run", "run the pipeline, reusing every artifact that is up to date", SetupRun},
      {"status", "say which stages are up to date and why the others are stale", SetupStatus},
      {"params", "list every parameter: type, default, range, meaning", SetupParams},
      {"dag", "print the stage graph", SetupDag},
      {"inspect", "print an artifact's header and datasets", SetupInspect},
      {"verify", "re-hash every artifact in the store", SetupVerify},
      {"stage", "run one stage on artifact files, outside the driver", SetupStage},
      {"plan", "plan from a start configuration with the newest run's regions and lift map",
       SetupPlan},
      {"diff", "compare two runs: the parameters that differ and the metrics that moved",
       SetupDiff},
      {"report", "export any run's report (index.html, figures, summary.json) from the store",
       SetupReport},
      {"export", "write a workflow for an external engine: `export snakemake` sweeps datasets x a "
                 "parameter grid",
       SetupExport},
      {"sweep-table", "the table of an exported sweep's reports (its workflow's last rule)",
       SetupSweepTable},
      {"assess", "print the skill assessment of the newest run's demonstrators", SetupAssess},
      {"simulate", "write a synthetic demonstration dataset (wam-touch3, planar-slot, ...)",
       SetupSimulate},
      {"init", "write the dataset.yaml inferred for a folder of session logs", SetupInit},
  };
}

int RunCommandLine(int argc, char** argv) {
  OpenClosedStandardDescriptors();
  CLI::App app{"demoplan: reaching plans for robot arms from logged kinesthetic demonstrations"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("demoplan ") + DEMOPLAN_VERSION);
  std::map<CLI::App*, std::function<int()>> runners;
  bool quiet = false;
  bool verbose = false;
  try {
    for (const auto& command : Commands()) {
      CLI::App* sub = app.add_subcommand(command.name, command.help);
      runners[sub] = command.setup(*sub);
      // On every command, so that a script can silence any of them the same way.
      CLI::Option* q = sub->add_flag("-q,--quiet", quiet,
                                     "only the command's output, warnings and errors");
      sub->add_flag("-v,--verbose", verbose,
                    "also the stages' own messages, and progress as lines off a terminal")
          ->excludes(q);
    }
    try {
      app.parse(argc, argv);
    } catch (const CLI::CallForHelp& e) {
      return app.exit(e);
    } catch (const CLI::CallForAllHelp& e) {
      return app.exit(e);
    } catch (const CLI::CallForVersion& e) {
      return app.exit(e);
    } catch (const CLI::ParseError& e) {
      app.exit(e);
      return 2;
    }
    SetVerbosity(quiet ? Verbosity::kQuiet : verbose ? Verbosity::kVerbose : Verbosity::kNormal);
    for (CLI::App* sub : app.get_subcommands()) {
      // The commands that write a store or an artifact stop cleanly on
      // Ctrl-C (exit 130, temporaries removed); the others end at once.
      if (sub->get_name() == "run" || sub->get_name() == "stage") InstallInterruptHandlers();
      return runners.at(sub)();
    }
    return 2;
  } catch (const InputError& e) {
    Log().error("error: {}", e.what());
    return 2;
  } catch (const PlanRefused& e) {
    Log().error("refused: {}", e.what());
    return 3;
  } catch (const Cancelled&) {
    Log().error("interrupted: stopped on request; nothing half-written was kept");
    return kInterruptedExitCode;
  } catch (const std::filesystem::filesystem_error& e) {
    // The environment, not demoplan: a path that cannot be created, read or
    // renamed (permissions, a full disk, a file where a folder should be).
    Log().error("error: {}: {}", e.path1().string(), e.code().message());
    return 2;
  } catch (const std::bad_alloc&) {
    // Straight to the stream: formatting a log message could itself fail to allocate.
    std::cerr << "error: out of memory; the input or the parameters ask for more than this "
                 "machine has (see the limits in `demoplan params`)\n";
    return 2;
  } catch (const std::exception& e) {
    Log().error("internal error: {}", e.what());
    return 1;
  }
}

}  // namespace demoplan
