// `demoplan params`, `dag`, `inspect` and `verify`: commands that read.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>

#include "common/error.h"
#include "common/format.h"
#include "pipeline/cli.h"
#include "pipeline/cli_common.h"
#include "pipeline/driver.h"
#include "pipeline/store.h"

namespace demoplan {

namespace {

// What a parameter accepts, for scripts: the bounds that exist (inclusive),
// the words it takes, and the same in a sentence.
nlohmann::json AllowedJson(const ParamDecl& p) {
  nlohmann::json allowed = {{"text", p.Allowed()}};
  if (p.kind == ParamKind::kInt || p.kind == ParamKind::kDouble) {
    if (!std::isinf(p.min)) allowed["min"] = p.min;
    if (!std::isinf(p.max)) allowed["max"] = p.max;
  }
  std::vector<std::string> words = p.choices;
  for (const auto& [word, value] : p.keywords) {
    if (std::find(words.begin(), words.end(), word) == words.end()) words.push_back(word);
  }
  if (!words.empty()) allowed["choices"] = words;
  if (p.kind == ParamKind::kBool) allowed["choices"] = {true, false};
  return allowed;
}

}  // namespace

std::function<int()> SetupParams(CLI::App& app) {
  auto stage = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  app.add_option("STAGE", *stage, "only this stage's parameters");
  app.add_flag("--json", *json, "machine-readable output");
  return [stage, json]() {
    const StageGraph graph = DefaultStageGraph();
    // A group of stages ("neighbours", "embed") lists each of them.
    auto selected = [&](const std::string& name) {
      return stage->empty() || name == *stage || name.rfind(*stage + ".", 0) == 0;
    };
    const bool any = std::any_of(graph.stages().begin(), graph.stages().end(),
                                 [&](const StageDef& s) { return selected(s.name); });
    if (!any) graph.Get(*stage);  // unknown stage: exit 2 with a suggestion
    nlohmann::json out = nlohmann::json::array();
    for (const auto& s : graph.stages()) {
      if (!selected(s.name)) continue;
      for (const auto& p : s.params) {
        out.push_back({{"stage", s.name}, {"name", p.name}, {"type", p.TypeName()},
                       {"default", p.default_value}, {"allowed", AllowedJson(p)},
                       {"meaning", p.meaning}});
      }
    }
    if (*json) {
      std::cout << out.dump(2) << "\n";
      return 0;
    }
    std::string current;
    for (const auto& p : out) {
      if (p["stage"] != current) {
        current = p["stage"];
        std::cout << (current == out[0]["stage"] ? "" : "\n") << current << "\n";
      }
      std::printf("  %-30s %-8s default %-10s %s\n      %s\n", p["name"].get<std::string>().c_str(),
                  p["type"].get<std::string>().c_str(),
                  FormatParamValue(p["default"]).c_str(),
                  p["allowed"]["text"].get<std::string>().c_str(),
                  p["meaning"].get<std::string>().c_str());
    }
    if (!stage->empty() && graph.Has(*stage) && !graph.Get(*stage).reference.empty()) {
      std::cout << "\n" << graph.Get(*stage).reference;
    }
    return 0;
  };
}

std::function<int()> SetupDag(CLI::App& app) {
  auto dot = std::make_shared<bool>(false);
  auto json = std::make_shared<bool>(false);
  auto sources = std::make_shared<ParamSources>();
  app.add_flag("--dot", *dot, "Graphviz output");
  app.add_flag("--json", *json, "machine-readable output");
  app.add_option("--params", sources->params_file,
                 "YAML file of parameters (they choose the embedding the planning stages read)");
  app.add_option("--set", sources->sets, "parameter override STAGE.PARAM=VALUE");
  return [dot, json, sources]() {
    const StageGraph templated = DefaultStageGraph();
    // The graph these parameters run: planning.embedding and
    // assess.embedding choose which embed stage the stages below read.
    const StageGraph graph = templated.Bind(ResolveParams(templated, *sources));
    if (*json) {
      nlohmann::json stages = nlohmann::json::array();
      for (const auto& s : graph.stages()) {
        nlohmann::json params = nlohmann::json::array();
        for (const auto& p : s.params) params.push_back(p.name);
        stages.push_back({{"name", s.name},
                          {"version", s.version},
                          {"output_type", s.output_type},
                          {"reads_dataset", s.reads_dataset},
                          {"inputs", s.inputs},
                          {"input_templates", templated.Get(s.name).inputs},
                          {"params", params}});
      }
      std::cout << stages.dump(2) << "\n";
      return 0;
    }
    if (*dot) {
      std::cout << "digraph demoplan {\n  rankdir=LR;\n";
      if (graph.Has("ingest")) std::cout << "  dataset [shape=folder];\n  dataset -> ingest;\n";
      for (const auto& s : graph.stages()) {
        std::cout << "  \"" << s.name << "\" [shape=box, label=\"" << s.name << "\\n("
                  << s.output_type << ")\"];\n";
        for (const auto& i : s.inputs) {
          std::cout << "  \"" << i << "\" -> \"" << s.name << "\";\n";
        }
      }
      std::cout << "}\n";
      return 0;
    }
    for (const auto& s : graph.stages()) {
      std::string inputs = s.reads_dataset ? "dataset" : "";
      for (const auto& i : s.inputs) inputs += (inputs.empty() ? "" : ", ") + i;
      // A selected input shows the parameter that selected it.
      const auto& given = templated.Get(s.name).inputs;
      inputs = s.reads_dataset ? "dataset" : "";
      for (std::size_t k = 0; k < s.inputs.size(); ++k) {
        const std::string param = InputTemplateParam(given[k]);
        inputs += (inputs.empty() ? "" : ", ") + s.inputs[k] +
                  (param.empty() ? "" : " (" + param + ")");
      }
      std::printf("%-19s v%-2d %-13s <- %s\n", s.name.c_str(), s.version, s.output_type.c_str(),
                  inputs.c_str());
    }
    return 0;
  };
}

std::function<int()> SetupInspect(CLI::App& app) {
  auto file = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  app.add_option("FILE", *file, "an artifact (.h5)")->required();
  app.add_flag("--json", *json, "machine-readable output");
  return [file, json]() {
    const ArtifactSummary a = ReadArtifactSummary(*file);
    nlohmann::json datasets = nlohmann::json::array();
    for (const auto& d : a.datasets) {
      datasets.push_back({{"name", d.name}, {"dtype", d.dtype}, {"shape", d.shape}});
    }
    const nlohmann::json out = {{"file", *file},
                                {"schema", a.type},
                                {"schema_version", a.schema_version},
                                {"demoplan_version", a.header.demoplan_version},
                                {"stage", a.header.stage},
                                {"stage_version", a.header.stage_version},
                                {"params", a.header.params},
                                {"inputs", a.header.inputs},
                                {"content_hash", a.header.content_hash},
                                {"created", a.header.created},
                                {"summary", a.meta.value("summary", "")},
                                {"datasets", datasets}};
    if (*json) {
      std::cout << out.dump(2) << "\n";
      return 0;
    }
    std::cout << *file << "\n"
              << "  schema        " << a.type << " v" << a.schema_version << "\n"
              << "  stage         " << a.header.stage << " v" << a.header.stage_version << "\n"
              << "  demoplan      " << a.header.demoplan_version << "\n"
              << "  created       " << a.header.created << "\n"
              << "  content_hash  " << a.header.content_hash << "\n"
              << "  summary       " << a.meta.value("summary", "") << "\n"
              << "  params        " << a.header.params.dump() << "\n"
              << "  inputs\n";
    for (const auto& i : a.header.inputs) std::cout << "    " << i << "\n";
    std::cout << "  datasets\n";
    for (const auto& d : a.datasets) {
      std::string shape;
      for (auto s : d.shape) shape += (shape.empty() ? "" : " x ") + std::to_string(s);
      std::printf("    %-32s %-8s %s\n", d.name.c_str(), d.dtype.c_str(), shape.c_str());
    }
    return 0;
  };
}

std::function<int()> SetupVerify(CLI::App& app) {
  auto workdir = std::make_shared<std::string>(kDefaultWorkdir);
  auto json = std::make_shared<bool>(false);
  app.add_option("--workdir", *workdir, "the workdir")->capture_default_str();
  app.add_flag("--json", *json, "machine-readable output");
  return [workdir, json]() {
    int checked = 0;
    const auto problems = Store(*workdir).Verify(&checked);
    if (*json) {
      nlohmann::json corrupt = nlohmann::json::array();
      for (const auto& p : problems) corrupt.push_back({{"path", p.path}, {"problem", p.problem}});
      std::cout << nlohmann::json({{"checked", checked}, {"corrupt", corrupt}}).dump(2) << "\n";
      return problems.empty() ? 0 : 2;
    }
    for (const auto& p : problems) std::cout << "CORRUPT " << p.path << ": " << p.problem << "\n";
    std::cout << "checked " << Counted(checked, "artifact", "artifacts") << ": "
              << (problems.empty()
                      ? "all intact"
                      : WithThousands(static_cast<long long>(problems.size())) + " corrupt")
              << "\n";
    return problems.empty() ? 0 : 2;
  };
}

}  // namespace demoplan
