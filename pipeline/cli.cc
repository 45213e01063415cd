#include "pipeline/cli.h"

#include <filesystem>
#include <iostream>
#include <map>
#include <new>

#include "schemas/error.h"
#include "schemas/file_io.h"
#include "schemas/interrupt.h"
#include "schemas/reporter.h"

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
  CLI::App app{"demoplan: reaching plans for robot arms from logged kinesthetic demonstrations"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("demoplan ") + DEMOPLAN_VERSION);
  std::map<CLI::App*, std::function<int()>> runners;
  try {
    for (const auto& command : Commands()) {
      CLI::App* sub = app.add_subcommand(command.name, command.help);
      runners[sub] = command.setup(*sub);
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
    for (CLI::App* sub : app.get_subcommands()) {
      // The commands that write a store or an artifact stop cleanly on
      // Ctrl-C (exit 130, temporaries removed); the others end at once.
      if (sub->get_name() == "run" || sub->get_name() == "stage") InstallInterruptHandlers();
      return runners.at(sub)();
    }
    return 2;
  } catch (const InputError& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  } catch (const PlanRefused& e) {
    std::cerr << "refused: " << e.what() << "\n";
    return 3;
  } catch (const Cancelled&) {
    std::cerr << "interrupted: stopped on request; nothing half-written was kept\n";
    return kInterruptedExitCode;
  } catch (const std::filesystem::filesystem_error& e) {
    // The environment, not demoplan: a path that cannot be created, read or
    // renamed (permissions, a full disk, a file where a folder should be).
    std::cerr << "error: " << e.path1().string() << ": " << e.code().message() << "\n";
    return 2;
  } catch (const std::bad_alloc&) {
    std::cerr << "error: out of memory; the input or the parameters ask for more than this "
                 "machine has (see the limits in `demoplan params`)\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "internal error: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace demoplan
