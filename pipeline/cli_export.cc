// `demoplan export snakemake`: a sweep over datasets and a parameter grid as
// a Snakemake workflow, one rule per stage run, and `demoplan sweep-table`,
// its last rule.
//
// A rule's output is named by a key of what determines it (dataset, stage,
// version, the stage's own parameters and its inputs' keys), so a stage that
// two grid points share is one rule and runs once; Snakemake schedules the
// rest, locally or on a cluster through its own profiles.
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <set>

#include "common/error.h"
#include "common/file_io.h"
#include "common/hash.h"
#include "common/params.h"
#include "pipeline/cli.h"
#include "pipeline/cli_common.h"
#include "pipeline/driver.h"
#include "pipeline/run_compare.h"
#include "reports/sweep_figure.h"
#include "schemas/artifact.h"

namespace demoplan {

namespace fs = std::filesystem;

namespace {

// Where `sweep-table --out TABLE` writes its figure, without the extension:
// sweep.csv -> sweep_residual_variance(.png, .svg).
std::string SweepFigureStem(const std::string& table) {
  return fs::path(table).replace_extension("").string() + "_residual_variance";
}

struct GridAxis {
  std::string name;
  std::vector<std::string> values;
};

// "neighbours.k=8,10" -> {neighbours.k, {8, 10}}.
GridAxis ParseGrid(const std::string& text) {
  const std::size_t eq = text.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == text.size()) {
    throw InputError("--grid " + Excerpt(text), "expected STAGE.PARAM=V1,V2,...");
  }
  GridAxis axis{text.substr(0, eq), {}};
  std::string rest = text.substr(eq + 1);
  std::size_t start = 0;
  while (start <= rest.size()) {
    const std::size_t comma = rest.find(',', start);
    const std::string value = rest.substr(start, comma == std::string::npos ? std::string::npos
                                                                            : comma - start);
    if (value.empty()) throw InputError("--grid " + Excerpt(text), "an empty value");
    axis.values.push_back(value);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return axis;
}

// Every combination of the axes' values, the first axis slowest.
std::vector<std::vector<std::string>> GridPoints(const std::vector<GridAxis>& axes) {
  std::vector<std::vector<std::string>> points = {{}};
  for (const auto& axis : axes) {
    std::vector<std::vector<std::string>> next;
    for (const auto& p : points) {
      for (const auto& v : axis.values) {
        next.push_back(p);
        next.back().push_back(axis.name + "=" + v);
      }
    }
    points = std::move(next);
  }
  return points;
}

// One word for a POSIX shell, single-quoted, inside a Python string of a
// Snakefile (so braces, which Snakemake formats, are doubled).
std::string ShellWord(const std::string& text) {
  std::string quoted = "'";
  for (char c : text) {
    if (c == '\'') {
      quoted += "'\\''";
    } else if (c == '{' || c == '}') {
      quoted += std::string(2, c);
    } else {
      quoted += c;
    }
  }
  return quoted + "'";
}

std::string PythonString(const std::string& text) { return nlohmann::json(text).dump(); }

// A stage name as a Snakemake rule or input name (a Python identifier):
// "embed.isomap" -> "embed_isomap".
std::string PythonName(std::string name) {
  std::replace(name.begin(), name.end(), '.', '_');
  return name;
}

struct Rule {
  std::string name;    // Snakemake rule name
  std::string stage;
  std::string output;  // relative to the workflow folder
  std::vector<std::pair<std::string, std::string>> inputs;  // role -> file
  std::string command;
};

std::string CurrentExecutable() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return ec ? "demoplan" : self.string();
}

struct ExportArgs {
  std::vector<std::string> datasets;
  std::vector<std::string> grid;
  std::string out;
  std::vector<std::string> allow_read;
  ParamSources params;
};

// The --grid axes; InputError for a parameter swept twice.
std::vector<GridAxis> ParseGridAxes(const std::vector<std::string>& grid) {
  std::vector<GridAxis> axes;
  std::set<std::string> swept;
  for (const auto& g : grid) {
    axes.push_back(ParseGrid(g));
    if (!swept.insert(axes.back().name).second) {
      throw InputError("--grid " + Excerpt(g), axes.back().name + " is swept twice");
    }
  }
  return axes;
}

// The workflow so far: its points (workflow.json) and one rule per distinct
// stage output, in the order they were first needed.
struct Workflow {
  nlohmann::json json = {{"points", nlohmann::json::array()}};
  std::map<std::string, Rule> rules;  // by output
  std::vector<std::string> rule_order;
};

// The `demoplan stage` call that computes one stage's output: its inputs,
// the dataset, the readable folders and the parameters that differ from
// the defaults.
std::string StageCommand(const StageDef& def, const fs::path& dataset, bool needs_dataset,
                         const nlohmann::json& params, const nlohmann::json& defaults,
                         const ExportArgs& args) {
  std::string command = "{DEMOPLAN} stage " + def.name;
  for (const auto& i : def.inputs) command += " --in " + i + "={input." + PythonName(i) + ":q}";
  if (needs_dataset) command += " --dataset " + ShellWord(dataset.string());
  for (const auto& dir : args.allow_read) command += " --allow-read " + ShellWord(fs::absolute(dir).string());
  for (const auto& [name, value] : params.items()) {
    if (defaults.contains(name) && defaults.at(name) == value) continue;
    command += " --set " + ShellWord(name + "=" + FormatParamValue(value));
  }
  return command + " --out {output:q}";
}

// One grid point on one dataset: each stage's key and output, and a rule
// for each output no earlier point made. Returns the stages' output files.
nlohmann::json AddPointRules(const StageGraph& graph, const nlohmann::json& resolved,
                             const fs::path& dataset, const nlohmann::json& defaults,
                             const ExportArgs& args, Workflow* workflow) {
  std::map<std::string, std::string> key_of;
  nlohmann::json stage_files = nlohmann::json::object();
  for (const auto& def : graph.stages()) {
    const nlohmann::json params = StageParams(def, resolved);
    nlohmann::json what = {{"stage", def.name}, {"version", def.version}, {"params", params}};
    const bool needs_dataset = def.reads_dataset || static_cast<bool>(def.files);
    if (needs_dataset) what["dataset"] = dataset.string();
    nlohmann::json inputs = nlohmann::json::array();
    for (const auto& i : def.inputs) inputs.push_back(key_of.at(i));
    what["inputs"] = inputs;
    const std::string key = Sha256Hex(what.dump()).substr(0, 16);
    key_of[def.name] = key;
    const std::string output = "store/" + def.name + "/" + key + ".h5";
    stage_files[def.name] = output;
    if (workflow->rules.count(output)) continue;
    Rule rule{PythonName(def.name) + "_" + key, def.name, output, {}, ""};
    for (const auto& i : def.inputs) {
      rule.inputs.emplace_back(PythonName(i), "store/" + i + "/" + key_of.at(i) + ".h5");
    }
    rule.command = StageCommand(def, dataset, needs_dataset, params, defaults, args);
    workflow->rules.emplace(output, rule);
    workflow->rule_order.push_back(output);
  }
  return stage_files;
}

// Every dataset at every grid point.
Workflow PlanWorkflow(const ExportArgs& args) {
  const StageGraph templated = DefaultStageGraph();
  const std::vector<GridAxis> axes = ParseGridAxes(args.grid);
  const nlohmann::json defaults = ResolveParams(templated, {});
  Workflow workflow;
  for (const auto& dataset_given : args.datasets) {
    const fs::path dataset = fs::absolute(dataset_given).lexically_normal();
    if (!fs::is_directory(dataset)) throw InputError(dataset_given, "is not a dataset folder");
    for (const auto& point : GridPoints(axes)) {
      ParamSources sources = args.params;
      sources.sets.insert(sources.sets.end(), point.begin(), point.end());
      const nlohmann::json resolved = ResolveParams(templated, sources);  // checks every value
      // Each point reads the embeddings its own planning.embedding names.
      const StageGraph graph = templated.Bind(resolved);
      const nlohmann::json stage_files = AddPointRules(graph, resolved, dataset, defaults, args, &workflow);
      nlohmann::json grid = nlohmann::json::object();
      for (const auto& axis : axes) grid[axis.name] = resolved.at(axis.name);
      workflow.json["points"].push_back({{"dataset", dataset.string()},
                                         {"dataset_name", dataset.filename().string()},
                                         {"grid", grid},
                                         {"stages", stage_files}});
    }
  }
  return workflow;
}

// The Snakefile: `all`, the `sweep` rule over every point's report, then
// the stage rules.
std::string Snakefile(const Workflow& workflow) {
  std::string snakefile =
      "# Written by `demoplan export snakemake`: one rule per stage run, outputs named by\n"
      "# what determines them, so a stage that grid points share runs once.\n"
      "#   snakemake --cores 2            (here)\n"
      "#   snakemake --profile PROFILE    (a cluster, e.g. SLURM, through Snakemake's profiles)\n"
      "configfile: \"config.yaml\"\n"
      "DEMOPLAN = config[\"demoplan\"]\n\n"
      "rule all:\n    input: \"sweep.csv\", " +
      PythonString(SweepFigureStem("sweep.csv") + ".png") + ", " +
      PythonString(SweepFigureStem("sweep.csv") + ".svg") + "\n\n";
  std::vector<std::string> reports;
  for (const auto& p : workflow.json["points"]) reports.push_back(p["stages"]["report"]);
  snakefile += "rule sweep:\n    input:\n";
  for (const auto& r : std::set<std::string>(reports.begin(), reports.end())) {
    snakefile += "        " + PythonString(r) + ",\n";
  }
  snakefile += "        \"workflow.json\",\n";
  // The figure `sweep-table` writes beside the table is an output too, so
  // that Snakemake knows, checks and removes it.
  snakefile += "    output:\n        table=\"sweep.csv\",\n        png=" +
               PythonString(SweepFigureStem("sweep.csv") + ".png") + ",\n        svg=" +
               PythonString(SweepFigureStem("sweep.csv") + ".svg") + ",\n";
  snakefile +=
      "    shell: \"{DEMOPLAN} sweep-table --workflow workflow.json --out {output.table:q}\"\n\n";
  for (const auto& output : workflow.rule_order) {
    const Rule& rule = workflow.rules.at(output);
    snakefile += "rule " + rule.name + ":\n";
    if (!rule.inputs.empty()) {
      snakefile += "    input:\n";
      for (const auto& [role, file] : rule.inputs) {
        snakefile += "        " + role + "=" + PythonString(file) + ",\n";
      }
    }
    snakefile += "    output: " + PythonString(rule.output) + "\n";
    snakefile += "    shell: " + PythonString(rule.command) + "\n\n";
  }
  return snakefile;
}

int ExportSnakemake(const ExportArgs& args) {
  const Workflow workflow = PlanWorkflow(args);
  const fs::path out(args.out);
  fs::create_directories(out);
  WriteOutputFile((out / "Snakefile").string(), Snakefile(workflow));
  WriteOutputFile((out / "config.yaml").string(),
                  "# The demoplan binary every rule calls.\ndemoplan: " +
                      nlohmann::json(CurrentExecutable()).dump() + "\n");
  WriteOutputFile((out / "workflow.json").string(), workflow.json.dump(2) + "\n");
  const std::size_t points = workflow.json["points"].size();
  std::cout << "wrote " << (out / "Snakefile").string() << ": " << points << " points ("
            << args.datasets.size() << " datasets x " << points / args.datasets.size()
            << " grid points), " << workflow.rules.size()
            << " stage rules; run it with `snakemake --cores 2` in " << out.string() << "\n";
  return 0;
}

}  // namespace

std::function<int()> SetupExport(CLI::App& app) {
  auto args = std::make_shared<ExportArgs>();
  app.require_subcommand(1);
  CLI::App* snakemake = app.add_subcommand(
      "snakemake", "a Snakefile whose rules are `demoplan stage` calls, over datasets x grid");
  snakemake->add_option("--dataset", args->datasets, "a dataset folder; repeatable")->required();
  snakemake->add_option("--grid", args->grid,
                        "a swept parameter: STAGE.PARAM=V1,V2,...; repeatable (the grid is "
                        "every combination)");
  snakemake->add_option("--out", args->out, "the workflow folder (Snakefile, config.yaml, store/)")
      ->required();
  snakemake->add_option("--allow-read", args->allow_read,
                        "a folder robot models may also be read from (as for `run`)");
  snakemake->add_option("--params", args->params.params_file, "YAML file of parameters");
  snakemake->add_option("--set", args->params.sets, "a fixed override STAGE.PARAM=VALUE");
  return [args]() -> int { return ExportSnakemake(*args); };
}

std::function<int()> SetupSweepTable(CLI::App& app) {
  struct Args {
    std::string workflow;
    std::string out;
  };
  auto args = std::make_shared<Args>();
  app.add_option("--workflow", args->workflow, "workflow.json of `demoplan export snakemake`")
      ->required();
  app.add_option("--out", args->out, "the table (CSV)")->required();
  return [args]() -> int {
    const std::string text =
        ReadBoundedFile(args->workflow, 64u << 20, "the 64 MB limit of a workflow file", "workflow");
    nlohmann::json workflow;
    try {
      workflow = nlohmann::json::parse(text);
    } catch (const nlohmann::json::exception&) {
      throw InputError(args->workflow, "not JSON");
    }
    if (!workflow.contains("points") || !workflow["points"].is_array() ||
        workflow["points"].empty()) {
      throw InputError(args->workflow, "no 'points' list");
    }
    const fs::path base = fs::path(args->workflow).parent_path();
    static const std::vector<std::string> kMetrics = {
        "residual_variance.svd.R(2)", "residual_variance.isomap.R(2)",
        "residual_variance.stisomap.R(2)", "elbow.svd", "elbow.isomap", "elbow.stisomap",
        "regions.count", "regions.coverage", "plans.success_rate", "assessment_metrics.auc"};
    std::vector<std::string> grid_names;
    const nlohmann::json first_grid = workflow["points"][0].value("grid", nlohmann::json::object());
    for (const auto& [name, value] : first_grid.items()) grid_names.push_back(name);
    std::string csv = "dataset";
    for (const auto& n : grid_names) csv += "," + n;
    for (const auto& m : kMetrics) csv += "," + m;
    csv += "\n";
    std::vector<SweepPoint> sweep;
    for (const auto& point : workflow["points"]) {
      const std::string report_file = (base / point.at("stages").at("report").get<std::string>()).string();
      ReadOptions options;
      options.expected_type = "report";
      const Artifact report = ReadArtifactFile(report_file, options);
      const nlohmann::json summary = report.meta().value("summary_json", nlohmann::json::object());
      std::map<std::string, nlohmann::json> metrics;
      for (const auto& [name, value] : HeadlineMetrics(summary)) metrics[name] = value;
      sweep.push_back({point.value("dataset_name", ""), point.at("grid"), summary});
      csv += point.value("dataset_name", "");
      for (const auto& n : grid_names) csv += "," + FormatParamValue(point.at("grid").at(n));
      for (const auto& m : kMetrics) {
        csv += ",";
        if (metrics.count(m)) csv += metrics[m].dump();
      }
      csv += "\n";
    }
    WriteOutputFile(args->out, csv);
    // The sweep report's figure beside the table: R(2) against the swept
    // parameter.
    const plot::Rendered figure = SweepFigure(SweepFigureDataOf(sweep));
    const fs::path stem = SweepFigureStem(args->out);
    WriteOutputFile(stem.string() + ".png", std::string(figure.png.begin(), figure.png.end()));
    WriteOutputFile(stem.string() + ".svg", figure.svg);
    std::cout << "wrote " << args->out << ": " << workflow["points"].size() << " rows, and its figure "
              << stem.string() << ".png (.svg)\n";
    return 0;
  };
}

}  // namespace demoplan
