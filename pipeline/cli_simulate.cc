// `demoplan simulate --out DIR [--scenario S] [--seed N] [...]`: write a
// synthetic dataset. Every option is a declaration of SimulateParams(), so
// --help lists each with its default and range.
#include <iostream>
#include <map>
#include <memory>

#include "common/error.h"
#include "common/params.h"
#include "datasets/simulator.h"
#include "pipeline/cli.h"

namespace demoplan {

std::function<int()> SetupSimulate(CLI::App& app) {
  struct Args {
    std::string out;
    std::map<std::string, std::string> given;  // declared name -> text
  };
  auto args = std::make_shared<Args>();
  app.add_option("--out", args->out, "the dataset folder to write (created if needed)")
      ->required();
  const auto& table = SimulateParams();
  for (const ParamDecl& decl : table.Decls()) {
    std::string flag = decl.name.substr(decl.name.find('.') + 1);
    std::replace(flag.begin(), flag.end(), '_', '-');
    const std::string help = decl.meaning + " [default " + FormatParamValue(decl.default_value) +
                             "; " + decl.Allowed() + "]";
    app.add_option_function<std::string>(
        "--" + flag, [args, name = decl.name](const std::string& text) { args->given[name] = text; },
        help);
  }
  return [args, &table]() {
    nlohmann::json values = nlohmann::json::object();
    for (const ParamDecl& decl : table.Decls()) {
      auto it = args->given.find(decl.name);
      if (it == args->given.end()) continue;
      std::string flag = decl.name.substr(decl.name.find('.') + 1);
      std::replace(flag.begin(), flag.end(), '_', '-');
      values[decl.name] = ParseParamText(decl, it->second, "--" + flag);
    }
    const SimulateOptions options = table.Parse(values);
    const SimulateResult result = Simulate(options, args->out);
    std::cout << result.summary << "\n";
    return 0;
  };
}

}  // namespace demoplan
