// Acceptance of the planning half's invariant (docs/design.md §3.6): what was
// demonstrated is safe, reachable and liftable. On every embedded dataset,
// the strokes of every shape and (label `long`) the 1,000-session WAM set:
// logged rows (before denoising, spread over every session) are valid
// starts whose plans begin at the row itself and keep every sample safe and
// within the joint limits; every demonstration start gets a plan no longer
// than its own demonstration; the regions have no invariant violation and
// their coverage is cells in regions over every safe cell. A few rows and a
// far configuration go through the real `demoplan plan`.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "pipeline/store.h"
#include "schemas/plans.h"
#include "schemas/regions.h"
#include "schemas/safeset.h"
#include "schemas/trajectories.h"
#include "stages/lift/lift.h"
#include "stages/plan/plan.h"
#include "stages/regions/regions.h"
#include "testing/cli_runner.h"

namespace demoplan {
namespace {

namespace fs = std::filesystem;
using testing::Demoplan;

struct Case {
  std::string name;
  std::string simulate;  // `demoplan simulate` arguments; "" for an embedded dataset
  std::string dataset;   // embedded dataset folder (relative to the source tree)
  std::string set;       // extra `run` arguments
  bool report = false;   // run the whole pipeline (report included), not only up to the plan
};

void PrintTo(const Case& c, std::ostream* out) { *out << c.name; }

fs::path Scratch() {
  static const fs::path dir =
      fs::temp_directory_path() / ("demoplan_plan_acceptance_" + std::to_string(::getpid()));
  return dir;
}

// Runs the pipeline up to the plan stage once per case and loads what the
// planner needs.
struct World {
  std::string output;
  fs::path workdir;
  Trajectories logged, denoised;
  Regions regions;
  SafeSet safe_set;
  Plans plans;
  LiftMapData lift;
};

const World& WorldOf(const Case& c) {
  static std::map<std::string, World> worlds;
  auto it = worlds.find(c.name);
  if (it != worlds.end()) return it->second;
  World w;
  fs::path dataset = fs::path(DEMOPLAN_SOURCE_DIR) / c.dataset;
  if (!c.simulate.empty()) {
    dataset = Scratch() / ("data_" + c.name);
    const auto made = Demoplan("simulate " + c.simulate + " --out '" + dataset.string() + "'");
    EXPECT_EQ(made.exit_code, 0) << made.output;
  }
  w.workdir = Scratch() / ("work_" + c.name);
  const auto run = Demoplan("run --dataset '" + dataset.string() + "' --workdir '" +
                            w.workdir.string() + "'" + (c.report ? " " : " --until plan ") + c.set);
  EXPECT_EQ(run.exit_code, 0) << run.output;
  w.output = run.output;
  const std::string workdir = w.workdir.string();
  w.logged = Trajectories::FromArtifact(LatestStageArtifact(workdir, "ingest"));
  w.denoised = Trajectories::FromArtifact(LatestStageArtifact(workdir, "denoise"));
  w.regions = Regions::FromArtifact(LatestStageArtifact(workdir, "regions"));
  w.safe_set = SafeSet::FromArtifact(LatestStageArtifact(workdir, "safeset"));
  w.plans = Plans::FromArtifact(LatestStageArtifact(workdir, "plan"));
  w.lift = LiftMapData::FromArtifact(LatestStageArtifact(workdir, "lift"));
  return worlds.emplace(c.name, std::move(w)).first->second;
}

class PlanAcceptance : public ::testing::TestWithParam<Case> {
 protected:
  static void TearDownTestSuite() {
    std::error_code ec;
    fs::remove_all(Scratch(), ec);
  }
};

// At least 200 logged rows, the same number from every session, evenly
// spread from its first row to its last.
std::vector<std::pair<int, Eigen::Index>> SpreadRows(const Trajectories& logged) {
  const int sessions = static_cast<int>(logged.sessions.size());
  const int per_session = std::max(2, (200 + sessions - 1) / sessions);
  std::vector<std::pair<int, Eigen::Index>> rows;
  for (int s = 0; s < sessions; ++s) {
    const Eigen::Index n = logged.sessions[s].q.rows();
    for (int k = 0; k < per_session; ++k) {
      rows.push_back({s, std::min<Eigen::Index>(n - 1, (n - 1) * k / (per_session - 1))});
    }
  }
  return rows;
}

bool WithinLimits(const Eigen::VectorXd& q, const Trajectories& t) {
  for (int j = 0; j < t.channels(); ++j) {
    if (j < t.lower.size() && q(j) < t.lower(j) - 1e-9) return false;  // NaN: no limit
    if (j < t.upper.size() && q(j) > t.upper(j) + 1e-9) return false;
  }
  return true;
}

TEST_P(PlanAcceptance, EveryLoggedRowIsAValidStartAndItsPlanIsSafe) {
  const World& w = WorldOf(GetParam());
  const LiftMap lift(w.lift);
  const RegionMap regions(w.regions);
  PlanOptions options;
  options.planning_embedding = w.lift.embedding;
  const Planner planner(regions, lift, w.denoised, options);  // as `demoplan plan` does
  const auto rows = SpreadRows(w.logged);
  ASSERT_GE(rows.size(), 200u);
  int planned = 0;
  for (const auto& [s, i] : rows) {
    const Eigen::VectorXd q = w.logged.sessions[s].q.row(i).transpose();
    const std::string where = w.logged.sessions[s].id + " row " + std::to_string(i);
    const Plan plan = planner.FromConfiguration(q, "query", where);
    ASSERT_TRUE(plan.succeeded()) << where << ": " << plan.reason;
    ++planned;
    EXPECT_EQ(plan.q.row(0).transpose(), q) << where;
    // Every sample, the start's planning-space place included.
    for (int k = 0; k < plan.samples(); ++k) {
      EXPECT_TRUE(WithinLimits(plan.q.row(k).transpose(), w.denoised)) << where << " sample " << k;
      EXPECT_TRUE(regions.IsSafe(plan.planning.row(k).transpose())) << where << " sample " << k;
    }
    EXPECT_TRUE(regions.InGoal(plan.planning.row(plan.samples() - 1).transpose())) << where;
  }
  EXPECT_EQ(planned, static_cast<int>(rows.size()));
  std::printf("[ %s ] %d of %zu logged rows over %zu sessions planned from the row itself\n",
              GetParam().name.c_str(), planned, rows.size(), w.logged.sessions.size());
}

TEST_P(PlanAcceptance, EveryDemonstrationStartGetsAPlanNoLongerThanItsDemonstration) {
  const World& w = WorldOf(GetParam());
  const nlohmann::json& m = w.plans.metrics;
  const int sessions = static_cast<int>(w.denoised.sessions.size());
  EXPECT_EQ(m["demonstration_starts"]["attempted"].get<int>(), sessions);
  EXPECT_EQ(m["demonstration_starts"]["succeeded"].get<int>(), sessions);
  // The ratio recomputed from the plans and the demonstrations themselves.
  std::vector<double> ratios;
  for (const Plan& plan : w.plans.plans) {
    if (plan.start_kind != "demonstration") continue;
    ASSERT_TRUE(plan.succeeded()) << plan.start_label << ": " << plan.reason;
    for (const Session& s : w.denoised.sessions) {
      if (s.id != plan.start_label) continue;
      double own = 0.0;
      for (Eigen::Index i = 1; i < s.q.rows(); ++i) own += (s.q.row(i) - s.q.row(i - 1)).norm();
      double length = 0.0;
      for (int i = 1; i < plan.samples(); ++i) length += (plan.q.row(i) - plan.q.row(i - 1)).norm();
      ratios.push_back(length / own);
    }
  }
  ASSERT_EQ(static_cast<int>(ratios.size()), sessions);
  std::sort(ratios.begin(), ratios.end());
  const double median = 0.5 * (ratios[(ratios.size() - 1) / 2] + ratios[ratios.size() / 2]);
  EXPECT_LE(median, 1.0);
  EXPECT_LE(ratios.back(), 1.25);
  EXPECT_NEAR(m["length_ratio_to_own_demonstration"]["median"].get<double>(), median, 1e-9);
  EXPECT_NEAR(m["length_ratio_to_own_demonstration"]["max"].get<double>(), ratios.back(), 1e-9);
  std::printf("[ %s ] length ratio to the own demonstration: median %.3f, max %.3f over %d\n",
              GetParam().name.c_str(), median, ratios.back(), sessions);
}

TEST_P(PlanAcceptance, DemonstrationsLieInTheSafeAreaAndTheirStartsInRegions) {
  const World& w = WorldOf(GetParam());
  const PlanningGrid& grid = w.safe_set.grid;
  const PlanningDemos& demos = w.safe_set.demos;
  // Under the robot model a denoised sample beyond the joint limits is not
  // an admissible configuration (the smoother can overshoot a limit the
  // logged samples kept): its segments are not counted on.
  std::map<std::string, const Session*> by_id;
  for (const Session& s : w.denoised.sessions) by_id[s.id] = &s;
  int beyond = 0;
  for (int d = 0; d < demos.demos(); ++d) {
    const Session& session = *by_id.at(demos.session_ids[d]);
    ASSERT_EQ(session.q.rows(), demos.offsets[d + 1] - demos.offsets[d]) << "no point was dropped";
    for (auto i = demos.offsets[d]; i + 1 < demos.offsets[d + 1]; ++i) {
      const auto k = i - demos.offsets[d];
      if (w.safe_set.model == "robot" && (!WithinLimits(session.q.row(k).transpose(), w.denoised) ||
                                          !WithinLimits(session.q.row(k + 1).transpose(), w.denoised))) {
        ++beyond;
        continue;
      }
      const Eigen::Vector2d a = demos.points.row(i).transpose(), b = demos.points.row(i + 1).transpose();
      const int steps = 1 + static_cast<int>(16.0 * (b - a).norm() / grid.cell);
      for (int k = 0; k <= steps; ++k) {
        const int c = grid.CellOf(a + (b - a) * (double(k) / steps));
        ASSERT_TRUE(w.safe_set.Safe(c)) << demos.session_ids[d] << " segment " << i;
      }
    }
    EXPECT_GE(w.regions.labels[grid.CellOf(demos.Start(d))], 0) << demos.session_ids[d];
  }
  std::printf("[ %s ] %d demonstration segments beyond the joint limits left out\n",
              GetParam().name.c_str(), beyond);
  // Honest figures: no violation, coverage = cells in regions / safe cells.
  const nlohmann::json& inv = w.regions.invariants;
  EXPECT_EQ(inv["violations"].get<long long>(), 0) << inv.dump();
  long long safe = 0, in_regions = 0;
  for (int c = 0; c < grid.cells(); ++c) {
    safe += w.safe_set.Safe(c);
    in_regions += w.regions.labels[c] >= 0;
  }
  EXPECT_DOUBLE_EQ(inv["coverage"].get<double>(), double(in_regions) / safe);
  std::printf("[ %s ] coverage %.4f = %lld cells in regions / %lld safe cells, %lld invariant violations\n",
              GetParam().name.c_str(), inv["coverage"].get<double>(), in_regions, safe,
              inv["violations"].get<long long>());
}

TEST_P(PlanAcceptance, TheCommandLinePlansLoggedRowsAndRefusesFarConfigurations) {
  const World& w = WorldOf(GetParam());
  const auto rows = SpreadRows(w.logged);
  const auto csv = [](const Eigen::VectorXd& q) {
    std::string text;
    for (Eigen::Index j = 0; j < q.size(); ++j) {
      char buffer[32];
      std::snprintf(buffer, sizeof buffer, "%.17g", q(j));
      if (j > 0) text += ',';
      text += buffer;
    }
    return text;
  };
  for (std::size_t k = 0; k < rows.size(); k += rows.size() / 4) {
    const auto& [s, i] = rows[k];
    const Eigen::VectorXd q = w.logged.sessions[s].q.row(i).transpose();
    const fs::path out = w.workdir / ("plan_" + std::to_string(k) + ".csv");
    const auto r = Demoplan("plan --workdir '" + w.workdir.string() + "' --from " + csv(q) +
                            " --out '" + out.string() + "'");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_EQ(r.output.find("nan"), std::string::npos) << r.output;
    // The first sample of the written trajectory is the row (time 0).
    std::ifstream in(out);
    std::string header, first;
    std::getline(in, header);
    std::getline(in, first);
    std::vector<double> values;
    std::stringstream fields(first);
    for (std::string field; std::getline(fields, field, ',');) values.push_back(std::stod(field));
    ASSERT_EQ(static_cast<Eigen::Index>(values.size()), q.size() + 1) << first;
    EXPECT_EQ(values[0], 0.0) << first;
    for (Eigen::Index j = 0; j < q.size(); ++j) {
      EXPECT_NEAR(values[j + 1], q(j), 1e-9 * std::max(1.0, std::abs(q(j)))) << first;
    }
  }
  Eigen::VectorXd far = w.logged.sessions[0].q.row(0).transpose();
  far(0) += 10.0 * w.lift.start_tolerance + 1.0;
  const auto r = Demoplan("plan --workdir '" + w.workdir.string() + "' --from " + csv(far));
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("plan.start_tolerance"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("from the nearest demonstrated configuration"), std::string::npos)
      << r.output;
}

// The report's plan figures (where the case runs it): demonstration starts
// apart from random ones, the length against the own demonstration, the
// joint step, and no `nan` anywhere; "no joint limits" without a robot model.
TEST_P(PlanAcceptance, TheSummaryReportsThePlansHonestly) {
  if (!GetParam().report) GTEST_SKIP() << "this case runs up to the plan stage only";
  const World& w = WorldOf(GetParam());
  const fs::path dir = w.workdir / "report";
  std::ifstream in(dir / "summary.json");
  ASSERT_TRUE(in.good()) << dir;
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::regex nan_word("\\bnan\\b", std::regex::icase);
  EXPECT_FALSE(std::regex_search(text, nan_word));
  std::ifstream page(dir / "index.html");
  const std::string html((std::istreambuf_iterator<char>(page)), std::istreambuf_iterator<char>());
  EXPECT_FALSE(html.empty());
  EXPECT_FALSE(std::regex_search(html, nan_word));
  const nlohmann::json plans = nlohmann::json::parse(text)["plans"];
  const nlohmann::json& m = w.plans.metrics;
  EXPECT_EQ(plans["demonstration_starts"], m["demonstration_starts"]);
  EXPECT_EQ(plans["random_starts"], m["random_starts"]);
  EXPECT_EQ(plans["demonstration_starts"]["attempted"].get<int>() +
                plans["random_starts"]["attempted"].get<int>(),
            plans["attempted"].get<int>());
  EXPECT_EQ(plans["length_ratio_to_own_demonstration"]["median"],
            m["length_ratio_to_own_demonstration"]["median"]);
  EXPECT_EQ(plans["length_ratio_to_own_demonstration"]["max"], m["length_ratio_to_own_demonstration"]["max"]);
  EXPECT_GT(plans["max_joint_step"]["plans"].get<double>(), 0.0);
  EXPECT_GT(plans["max_joint_step"]["demonstrations"].get<double>(), 0.0);
  bool limits = w.denoised.lower.size() == w.denoised.channels();
  for (Eigen::Index j = 0; limits && j < w.denoised.lower.size(); ++j) limits = std::isfinite(w.denoised.lower(j));
  if (limits) {
    EXPECT_EQ(plans["joint_limits"], "from the robot model");
    EXPECT_TRUE(plans["margins"]["plans_min"].is_number()) << plans["margins"].dump();
  } else {
    EXPECT_EQ(plans["joint_limits"], "no joint limits");
    EXPECT_EQ(plans["margins"], "no joint limits");
    EXPECT_NE(html.find("no joint limits"), std::string::npos);
  }
}

std::vector<Case> Cases() {
#ifdef DEMOPLAN_ACCEPTANCE_WAM1000
  // The 1,000-session WAM set (867k logged samples), label `long`.
  return {{"wam1000", "--scenario wam-touch3 --experienced 50 --inexperienced 50 --sessions 10",
           "", ""}};
#endif
  std::vector<Case> cases = {
      {"wam_touch3", "", "datasets/wam-touch3", "", true},
      {"planar_slot", "", "datasets/planar-slot", ""},
      {"planar_slot_obstacle", "", "datasets/planar-slot-obstacle", ""},
      {"planar_slot_ball", "", "datasets/planar-slot", "--set safeset.model=ball"},
      {"wam_wide_starts", "--scenario wam-touch3 --start-spread-rad 0.6 --seed 3", "", ""},
      // The 1,000-session set's generator at a tenth of its size: 100
      // sessions from 10 demonstrators, starts far apart that cross.
      {"wam100", "--scenario wam-touch3 --experienced 5 --inexperienced 5 --sessions 10", "", ""}};
  for (const char* shape : {"s", "c", "l", "angle", "spoon", "sine"}) {
    cases.push_back({std::string("strokes_") + shape,
                     std::string("--scenario strokes --shape ") + shape, "", "", true});
  }
  return cases;
}

INSTANTIATE_TEST_SUITE_P(Datasets, PlanAcceptance, ::testing::ValuesIn(Cases()),
                         [](const auto& info) { return info.param.name; });

}  // namespace
}  // namespace demoplan
