// `demoplan plan`: plan from a start configuration with the newest run's
// regions and lift map, and write the timed joint-space trajectory.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "common/error.h"
#include "common/file_io.h"
#include "common/format.h"
#include "pipeline/cli.h"
#include "pipeline/cli_common.h"
#include "pipeline/log.h"
#include "pipeline/store.h"
#include "schemas/liftmap.h"
#include "schemas/regions.h"
#include "schemas/trajectories.h"
#include "stages/lift/lift.h"
#include "stages/plan/plan.h"
#include "stages/regions/regions.h"

namespace demoplan {

namespace {

std::vector<std::string> SplitCommas(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) fields.emplace_back(Trim(field));
  if (!line.empty() && line.back() == ',') fields.push_back("");
  return fields;
}

bool ParseNumber(const std::string& text, double* value) {
  if (text.empty()) return false;
  char* end = nullptr;
  errno = 0;
  *value = std::strtod(text.c_str(), &end);
  return errno == 0 && end == text.c_str() + text.size() && std::isfinite(*value);
}

// `--from`: comma-separated channel values in the dataset's channel order.
Eigen::VectorXd ParseStart(const std::string& text, const std::vector<std::string>& channels) {
  const auto fields = SplitCommas(text);
  if (fields.size() != channels.size()) {
    throw InputError("--from", "has " + std::to_string(fields.size()) + " values, expected " +
                                   std::to_string(channels.size()) + " (one per channel: " +
                                   [&] {
                                     std::string names;
                                     for (const auto& c : channels) names += (names.empty() ? "" : ",") + c;
                                     return names;
                                   }() + ")");
  }
  Eigen::VectorXd q(static_cast<Eigen::Index>(fields.size()));
  for (std::size_t j = 0; j < fields.size(); ++j) {
    if (!ParseNumber(fields[j], &q(static_cast<Eigen::Index>(j)))) {
      throw InputError("--from", "value " + std::to_string(j + 1) + " ('" + Excerpt(fields[j]) +
                                     "', channel " + channels[j] + ") is not a finite number");
    }
  }
  return q;
}

constexpr std::uint64_t kMaxStartsBytes = 64u << 20;

// `--from-file`: one start configuration per row, in channel order; an
// optional header row (channel names); a leading `time` column is ignored.
// `lines` receives each start's line in the file.
std::vector<Eigen::VectorXd> ReadStarts(const std::string& path,
                                        const std::vector<std::string>& channels,
                                        std::vector<long>* lines) {
  std::istringstream in(ReadBoundedFile(path, kMaxStartsBytes, "the 64 MB limit of --from-file",
                                        "start configurations file"));
  std::vector<Eigen::VectorXd> starts;
  std::string line;
  long row = 0;
  bool skip_time = false;
  const auto c = channels.size();
  while (std::getline(in, line)) {
    ++row;
    if (Trim(line).empty()) continue;
    auto fields = SplitCommas(line);
    double probe = 0.0;
    if (starts.empty() && row == 1 && !ParseNumber(fields.front(), &probe)) {
      // A header: channel names, perhaps after a time column.
      std::string first = fields.front();
      for (auto& ch : first) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
      skip_time = first == "time" || first == "t" || first == "time_s";
      const auto named = fields.size() - (skip_time ? 1 : 0);
      if (named != c) {
        throw InputError(Place(path, row), "the header has " + std::to_string(named) +
                                               " channel columns, expected " + std::to_string(c));
      }
      continue;
    }
    if (row == 1 && fields.size() == c + 1) skip_time = true;
    const std::size_t offset = skip_time ? 1 : 0;
    if (fields.size() != c + offset) {
      throw InputError(Place(path, row), "has " + std::to_string(fields.size()) +
                                             " columns, expected " + std::to_string(c + offset));
    }
    Eigen::VectorXd q(static_cast<Eigen::Index>(c));
    for (std::size_t j = 0; j < c; ++j) {
      if (!ParseNumber(fields[j + offset], &q(static_cast<Eigen::Index>(j)))) {
        throw InputError(Place(path, row, static_cast<long>(j + offset + 1)),
                         "'" + Excerpt(fields[j + offset]) + "' is not a finite number");
      }
    }
    starts.push_back(q);
    lines->push_back(row);
  }
  if (starts.empty()) throw InputError(path, "holds no start configuration");
  return starts;
}

// The run's own plan parameters, then --policy.
PlanOptions RunPlanOptions(const std::string& workdir, const LiftMap& lift,
                           const std::string& policy) {
  nlohmann::json resolved = nlohmann::json::object();
  if (const auto record = Store(workdir).LatestRunRecord()) {
    resolved = record->value("params", nlohmann::json::object());
  }
  PlanOptions options = PlanParams().Parse(resolved);
  options.planning_embedding = lift.data().embedding;
  if (!policy.empty()) options.policy = policy;
  std::string error;
  if (!options.Check(&error)) throw InputError("plan parameters", error);
  return options;
}

// The trajectory CSV of every plan that succeeded: time and the channels,
// after the plan's number when `numbered`.
std::string PlansCsv(const std::vector<Plan>& plans, const std::vector<std::string>& channels,
                     bool numbered) {
  std::string csv = numbered ? "plan,time" : "time";
  for (const auto& name : channels) csv += "," + name;
  csv += "\n";
  for (std::size_t p = 0; p < plans.size(); ++p) {
    const Plan& plan = plans[p];
    if (!plan.succeeded()) continue;
    for (int i = 0; i < plan.samples(); ++i) {
      if (numbered) csv += std::to_string(p + 1) + ",";
      csv += Significant(plan.time_s(i), 10);
      for (Eigen::Index j = 0; j < plan.q.cols(); ++j) csv += "," + Significant(plan.q(i, j), 10);
      csv += "\n";
    }
  }
  return csv;
}

// Plan `p`'s outcome as JSON, and said in a line on standard error. `lines`
// are the starts' lines in --from-file (empty for --from).
nlohmann::json PlanOutcome(const Plan& plan, std::size_t p, const std::vector<long>& lines) {
  const std::string label =
      lines.empty() ? "plan" : "plan " + std::to_string(p + 1) + " (line " +
                                   std::to_string(lines[p]) + ")";
  nlohmann::json outcome = {{"plan", p + 1},
                            {"outcome", plan.succeeded() ? "planned" : plan.outcome},
                            {"policy", plan.policy}};
  if (!lines.empty()) outcome["line"] = lines[p];
  if (!plan.reason.empty()) outcome["reason"] = plan.reason;
  if (!plan.succeeded()) {
    Log().warn("{}: {}: {}", label, plan.outcome, plan.reason);
    return outcome;
  }
  outcome["samples"] = plan.samples();
  outcome["duration_s"] = plan.duration_s;
  outcome["joint_space_length"] = plan.path_length;
  outcome["regions"] = plan.regions_visited;
  if (std::isfinite(plan.margin)) outcome["joint_limit_margin"] = plan.margin;
  std::string route;
  for (int r : plan.regions_visited) route += (route.empty() ? "" : " -> ") + std::to_string(r);
  Log().info("{}: {} samples, {} s, joint-space length {}{}, regions {} (policy {}){}", label,
             plan.samples(), Significant(plan.duration_s, 3), Significant(plan.path_length, 3),
             std::isfinite(plan.margin) ? ", joint-limit margin " + Significant(plan.margin, 3)
                                        : std::string(", no joint limits"),
             route, plan.policy, plan.reason.empty() ? "" : "; " + plan.reason);
  return outcome;
}

struct PlanArgs {
  std::string workdir = kDefaultWorkdir;
  std::string from;
  std::string from_file;
  std::string policy;
  std::string out;
  bool json = false;
};

// `demoplan plan` once its arguments are parsed: the exit code.
int PlanCommand(const PlanArgs& args) {
  if (args.from.empty() && args.from_file.empty()) {
    throw InputError("demoplan plan", "give a start with --from Q or --from-file CSV");
  }
  const Regions regions = Regions::FromArtifact(LatestStageArtifact(args.workdir, "regions"));
  const LiftMap lift = LiftMap::FromArtifact(LatestStageArtifact(args.workdir, "lift"));
  const Trajectories trajectories =
      Trajectories::FromArtifact(LatestStageArtifact(args.workdir, "denoise"));
  const PlanOptions options = RunPlanOptions(args.workdir, lift, args.policy);

  std::vector<Eigen::VectorXd> starts;
  std::vector<long> lines;
  if (!args.from.empty()) {
    starts.push_back(ParseStart(args.from, trajectories.channel_names));
  } else {
    starts = ReadStarts(args.from_file, trajectories.channel_names, &lines);
  }

  // Every row is planned, and each row's outcome reported: one refused
  // start does not hide what the others would do.
  const RegionMap region_map(regions);
  const Planner planner(region_map, lift, trajectories, options);
  std::vector<Plan> plans;
  for (std::size_t i = 0; i < starts.size(); ++i) {
    plans.push_back(planner.FromConfiguration(
        starts[i], "query", lines.empty() ? "--from" : "line " + std::to_string(lines[i])));
  }
  if (args.from_file.empty() && !args.json) ThrowIfNotSucceeded(plans.front());

  const bool numbered = !args.from_file.empty();
  const auto succeeded = std::count_if(plans.begin(), plans.end(),
                                       [](const Plan& plan) { return plan.succeeded(); });
  if (succeeded > 0) {
    const std::string csv = PlansCsv(plans, trajectories.channel_names, numbered);
    if (!args.out.empty()) {
      WriteOutputFile(args.out, csv);
    } else if (!args.json) {
      std::cout << csv;
    }
  }
  nlohmann::json outcomes = nlohmann::json::array();
  for (std::size_t p = 0; p < plans.size(); ++p) outcomes.push_back(PlanOutcome(plans[p], p, lines));
  if (args.json) std::cout << outcomes.dump(2) << "\n";
  if (numbered) {
    const std::string refused =
        succeeded < static_cast<long>(plans.size())
            ? fmt::format("; {} refused (see above; an operator must guide the arm from those)",
                          static_cast<long>(plans.size()) - succeeded)
            : std::string();
    Log().log(refused.empty() ? spdlog::level::info : spdlog::level::warn,
              "{} of {} starts planned{}", succeeded, plans.size(), refused);
  }
  if (succeeded > 0 && !args.out.empty()) Log().info("wrote {}", args.out);
  // Exit 3 when any start was refused: scripts see it, and the plans
  // that could be made are still written.
  return succeeded == static_cast<long>(plans.size()) ? 0 : 3;
}

}  // namespace

std::function<int()> SetupPlan(CLI::App& app) {
  auto args = std::make_shared<PlanArgs>();
  app.add_option("--workdir", args->workdir, "the workdir of a finished `demoplan run`")
      ->capture_default_str();
  auto* from = app.add_option("--from", args->from,
                              "start configuration: comma-separated channel values in the "
                              "dataset's channel order (e.g. seven joint angles, rad)");
  auto* from_file = app.add_option("--from-file", args->from_file,
                                   "CSV of start configurations, one per row (optional header, "
                                   "optional leading time column)");
  from->excludes(from_file);
  app.add_option("--policy", args->policy,
                 "a start outside every region: refuse (default: the run's plan.policy), "
                 "nearest-region or nearest-safe")
      ->check(CLI::IsMember({"refuse", "nearest-region", "nearest-safe"}));
  app.add_option("--out", args->out, "write the trajectory CSV here (default: standard output)");
  app.add_flag("--json", args->json,
               "print each start's outcome as JSON on standard output (the trajectory CSV then "
               "goes only to --out)");

  return [args] { return PlanCommand(*args); };
}

}  // namespace demoplan
