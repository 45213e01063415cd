#include "stages/plan/plan.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <cstdio>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/error.h"
#include "testing/plan_test_world.h"

namespace demoplan {
namespace {

using ::testing::HasSubstr;
using ::testing::ThrowsMessage;

using plan_test::kChannels;
using plan_test::MakeWorld;
using plan_test::Sheet;
using plan_test::World;

const World& TheWorld() {
  static const World world = MakeWorld();
  return world;
}

struct Fixture {
  LiftMap lift;
  RegionMap regions;
  Fixture() : lift(TheWorld().lift), regions(TheWorld().regions) {}
};

PlanOptions WithPolicy(const std::string& policy) {
  PlanOptions options;
  options.policy = policy;
  return options;
}

// Distance from q to the nearest point of the demonstrations' joint-space
// paths, by brute force.
double DistanceToDemonstrations(const Eigen::VectorXd& q, const Trajectories& trajectories) {
  double best = std::numeric_limits<double>::infinity();
  for (const Session& s : trajectories.sessions) {
    for (Eigen::Index i = 0; i + 1 < s.q.rows(); ++i) {
      const Eigen::VectorXd a = s.q.row(i).transpose(), ab = (s.q.row(i + 1) - s.q.row(i)).transpose();
      const double t = std::clamp((q - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
      best = std::min(best, (a + t * ab - q).norm());
    }
  }
  return best;
}

void ExpectPlanIsSafe(const Plan& plan, const RegionMap& regions, const LiftMap& lift,
                      const Trajectories& trajectories) {
  const double demonstration_step =
      Planner(regions, lift, trajectories, PlanOptions{}).demonstration_step();
  ASSERT_TRUE(plan.succeeded()) << plan.start_label << ": " << plan.reason;
  ASSERT_GT(plan.samples(), 1);
  int lifted = 0;
  for (int i = 0; i < plan.samples(); ++i) {
    const Eigen::VectorXd q = plan.q.row(i).transpose();
    EXPECT_TRUE(((q - trajectories.lower).array() >= 0.0).all()) << "sample " << i;
    EXPECT_TRUE(((trajectories.upper - q).array() >= 0.0).all()) << "sample " << i;
    if (i > 0) {
      EXPECT_GT(plan.time_s(i), plan.time_s(i - 1));
    }
    if (i > 0) {
      // Continuous in joint space: no step beyond 2.5 times the
      // demonstrations' largest at this sampling (a step along the followed
      // demonstration, at most 1.5 times it, plus a blend's).
      EXPECT_LE((plan.q.row(i) - plan.q.row(i - 1)).norm(), 2.5 * demonstration_step + 1e-12)
          << "sample " << i;
    }
    if (!plan.lifted[i]) continue;
    ++lifted;
    const Eigen::Vector2d x = plan.planning.row(i).transpose();
    EXPECT_TRUE(regions.IsSafe(x)) << "sample " << i << " at " << x.transpose();
    // A lifted configuration is a demonstrated one (on a demonstration's
    // joint-space path), at a place near the sample: on the sheet the first
    // two channels are the planning coordinates.
    EXPECT_LT(DistanceToDemonstrations(q, trajectories), 1e-9) << "sample " << i;
    EXPECT_LT((q.head<2>() - x).norm(), 0.15) << "sample " << i << " at " << x.transpose();
  }
  EXPECT_GE(lifted, 1);
  EXPECT_EQ(plan.time_s(0), 0.0);
  EXPECT_TRUE(regions.InGoal(plan.planning.row(plan.samples() - 1).transpose()));
}

TEST(Plan, EveryLiftedSampleOfEveryPipelinePlanIsSafeAndWithinLimits) {
  const World& w = TheWorld();
  const Fixture f;
  PlanOptions options;
  options.random_starts = 30;
  const Plans plans = RunPlans(w.regions, w.lift, w.safe_set, w.trajectories, options,
                               SilentReporter());
  ASSERT_EQ(plans.plans.size(), 8u + 30u);
  int succeeded = 0;
  for (const Plan& plan : plans.plans) {
    EXPECT_EQ(plan.policy, "refuse");
    if (plan.start_kind == "demonstration") {
      EXPECT_TRUE(plan.succeeded()) << plan.start_label << ": " << plan.reason;
    }
    if (!plan.succeeded()) continue;
    ++succeeded;
    ExpectPlanIsSafe(plan, f.regions, f.lift, w.trajectories);
  }
  EXPECT_GE(succeeded, 34);
  EXPECT_EQ(plans.metrics["attempted"], 38);
  EXPECT_EQ(plans.metrics["succeeded"], succeeded);
  EXPECT_NEAR(plans.metrics["success_rate"].get<double>(), succeeded / 38.0, 1e-12);
  EXPECT_TRUE(plans.metrics["margin"]["plans_mean"].is_number());
  EXPECT_TRUE(plans.metrics["margin"]["demonstrations_min"].is_number());
  EXPECT_TRUE(plans.metrics["path_length"]["demonstrations_mean"].is_number());
  EXPECT_NE(plans.summary.find("of 38 starts"), std::string::npos) << plans.summary;
}

TEST(Plan, DemonstrationStartReachesTheGoalThroughRegionsNearerTheGoal) {
  const World& w = TheWorld();
  const Fixture f;
  const Planner planner(f.regions, f.lift, w.trajectories, PlanOptions{});
  const Plan plan =
      planner.FromConfiguration(w.trajectories.sessions[2].q.row(0).transpose(), "query", "s3");
  ExpectPlanIsSafe(plan, f.regions, f.lift, w.trajectories);
  EXPECT_FALSE(plan.start_outside);
  // The first sample is the start configuration itself.
  EXPECT_LT((plan.q.row(0) - w.trajectories.sessions[2].q.row(0)).norm(), 1e-12);
  ASSERT_FALSE(plan.regions_visited.empty());
  EXPECT_EQ(plan.regions_visited.back(), RegionMap::kGoal);
  EXPECT_GT(plan.path_length, 0.0);
  EXPECT_GT(plan.duration_s, 0.0);
}

TEST(Plan, SamplesAreAtMostTheSpacingApart) {
  const World& w = TheWorld();
  const Fixture f;
  PlanOptions options;
  options.spacing = 0.013;
  const Planner planner(f.regions, f.lift, w.trajectories, options);
  const Plan plan = planner.FromPoint(Eigen::Vector2d(0.0, -0.95), "query", "point");
  ASSERT_TRUE(plan.succeeded()) << plan.reason;
  for (int i = 1; i < plan.samples(); ++i) {
    EXPECT_LE((plan.planning.row(i) - plan.planning.row(i - 1)).norm(), 0.013 + 1e-12);
  }
}

TEST(Plan, TimeLawKeepsEveryJointWithinItsScaledVelocityLimit) {
  const World& w = TheWorld();
  const Fixture f;
  PlanOptions options;
  options.velocity_scale = 0.25;
  const Planner planner(f.regions, f.lift, w.trajectories, options);
  const Plan plan = planner.FromPoint(Eigen::Vector2d(0.3, -0.9), "query", "point");
  ASSERT_TRUE(plan.succeeded()) << plan.reason;
  double fastest = 0.0;
  for (int i = 1; i < plan.samples(); ++i) {
    const double dt = plan.time_s(i) - plan.time_s(i - 1);
    ASSERT_GT(dt, 0.0);
    fastest = std::max(fastest, (plan.q.row(i) - plan.q.row(i - 1)).cwiseAbs().maxCoeff() / dt);
  }
  EXPECT_LE(fastest, 0.25 * 2.0 * (1.0 + 1e-9));
  EXPECT_GT(fastest, 0.1);  // it does move at a useful fraction of the limit
  EXPECT_TRUE(std::isfinite(plan.max_acceleration));
}

TEST(Plan, StartOutsideIsRefusedAndAsksForAnOperator) {
  const World& w = TheWorld();
  const Fixture f;
  const Planner planner(f.regions, f.lift, w.trajectories, PlanOptions{});
  // Far off the demonstrated sheet in configuration space.
  Eigen::VectorXd q = Sheet(0.0, -0.5);
  q(6) += 1.0;
  const Plan plan = planner.FromConfiguration(q, "query", "--from");
  EXPECT_EQ(plan.outcome, "refused");
  EXPECT_EQ(plan.policy, "refuse");
  EXPECT_TRUE(plan.start_outside);
  EXPECT_NE(plan.reason.find("outside the demonstrated area"), std::string::npos) << plan.reason;
  EXPECT_NE(plan.reason.find("operator must guide the arm"), std::string::npos) << plan.reason;
  EXPECT_EQ(plan.samples(), 0);
  EXPECT_THAT([&] { ThrowIfNotSucceeded(plan); },
              ThrowsMessage<PlanRefused>(HasSubstr("operator")));
  // A planning-space point far outside is refused the same way.
  EXPECT_EQ(planner.FromPoint(Eigen::Vector2d(1.1, -1.1), "query", "p").outcome, "refused");
}

TEST(Plan, NearestRegionPolicyApproachesInJointSpaceAndRecordsIt) {
  const World& w = TheWorld();
  const Fixture f;
  const Planner planner(f.regions, f.lift, w.trajectories, WithPolicy("nearest-region"));
  Eigen::VectorXd q = Sheet(0.0, -0.5);
  q(6) += 0.5;
  const Plan plan = planner.FromConfiguration(q, "query", "--from");
  ASSERT_TRUE(plan.succeeded()) << plan.reason;
  EXPECT_TRUE(plan.start_outside);
  EXPECT_EQ(plan.policy, "nearest-region");
  EXPECT_NE(plan.reason.find("nearest region"), std::string::npos) << plan.reason;
  EXPECT_EQ(plan.lifted[0], 0);
  EXPECT_LT((plan.q.row(0).transpose() - q).norm(), 1e-12);
  for (int i = 0; i < plan.samples(); ++i) {
    if (plan.lifted[i]) {
      EXPECT_TRUE(f.regions.IsSafe(plan.planning.row(i).transpose()));
    }
  }
  EXPECT_TRUE(f.regions.InGoal(plan.planning.row(plan.samples() - 1).transpose()));
}

TEST(Plan, NearestSafePolicyExecutesTheNearestSafePointsAction) {
  const World& w = TheWorld();
  const Fixture f;
  const Planner planner(f.regions, f.lift, w.trajectories, WithPolicy("nearest-safe"));
  // Inside the triangulation's hull but outside the safe area: between the
  // outermost demonstrations and the hull edge near the bottom corners.
  Eigen::Vector2d x(-0.75, -0.7);
  ASSERT_LT(f.regions.Locate(x), 0);
  const Plan plan = planner.FromPoint(x, "query", "p");
  ASSERT_TRUE(plan.succeeded()) << plan.reason;
  EXPECT_TRUE(plan.start_outside);
  EXPECT_EQ(plan.policy, "nearest-safe");
  EXPECT_NE(plan.reason.find("nearest safe point"), std::string::npos) << plan.reason;
  EXPECT_TRUE(f.regions.InGoal(plan.planning.row(plan.samples() - 1).transpose()));
}

TEST(Plan, ControlStepLiftsTheWaypointOfTheStartsRegion) {
  const World& w = TheWorld();
  const Fixture f;
  const Planner planner(f.regions, f.lift, w.trajectories, PlanOptions{});
  const Eigen::VectorXd q = w.trajectories.sessions[0].q.row(5).transpose();
  const auto step = planner.ControlStep(q);
  ASSERT_TRUE(step.has_value());
  EXPECT_GE(step->region, 0);
  // On the demonstration the arm is on, at a place near the waypoint.
  EXPECT_LT(DistanceToDemonstrations(step->waypoint_q, w.trajectories), 1e-9);
  EXPECT_LT((step->waypoint_q.head<2>() - step->waypoint).norm(), 0.15);
  Eigen::VectorXd far = q;
  far(6) += 5.0;
  EXPECT_FALSE(planner.ControlStep(far).has_value() &&
               planner.FromConfiguration(far, "query", "x").succeeded());
}

TEST(Plan, TightJointLimitsFailThePlanWithAReason) {
  World w = TheWorld();
  const LiftMap lift(w.lift);
  const RegionMap regions(w.regions);
  // Channel j1 (= x) may not go below -0.2: starts on the left lift outside.
  w.trajectories.lower(0) = -0.2;
  const Planner planner(regions, lift, w.trajectories, PlanOptions{});
  const Plan plan = planner.FromPoint(Eigen::Vector2d(-0.7, -0.95), "query", "p");
  EXPECT_EQ(plan.outcome, "failed");
  EXPECT_NE(plan.reason.find("limits of channel j1"), std::string::npos) << plan.reason;
  EXPECT_THROW(ThrowIfNotSucceeded(plan), PlanRefused);
}

TEST(Plan, MeasurePathAgainstHandComputedValues) {
  Eigen::MatrixXd q(3, 2);
  q << 0.0, 0.0, 3.0, 4.0, 3.0, 5.0;
  const Eigen::VectorXd lower = Eigen::Vector2d(-1.0, std::nan(""));
  const Eigen::VectorXd upper = Eigen::Vector2d(4.0, 5.5);
  const PathMetrics m = MeasurePath(q, lower, upper);
  EXPECT_DOUBLE_EQ(m.path_length, 6.0);
  EXPECT_DOUBLE_EQ(m.margin, 0.5);            // j2 at 5.0 below 5.5
  EXPECT_DOUBLE_EQ(m.margin_fraction, 0.2);   // j1: min(1, 1) / 5
  const PathMetrics none = MeasurePath(q, Eigen::Vector2d::Constant(std::nan("")),
                                       Eigen::Vector2d::Constant(std::nan("")));
  EXPECT_TRUE(std::isnan(none.margin));
}

TEST(Plan, PlansArtifactRoundTripsThroughAFile) {
  const World& w = TheWorld();
  PlanOptions options;
  options.random_starts = 5;
  const Plans plans = RunPlans(w.regions, w.lift, w.safe_set, w.trajectories, options,
                               SilentReporter());
  Artifact a = plans.ToArtifact();
  const std::string path = ::testing::TempDir() + "/plans_roundtrip.h5";
  WriteArtifactFile(a, path);
  const Plans read = Plans::FromArtifact(ReadArtifactFile(path, {true, "plans"}));
  std::remove(path.c_str());
  ASSERT_EQ(read.plans.size(), plans.plans.size());
  for (std::size_t i = 0; i < plans.plans.size(); ++i) {
    EXPECT_EQ(read.plans[i].outcome, plans.plans[i].outcome);
    EXPECT_EQ(read.plans[i].q, plans.plans[i].q);
    EXPECT_EQ(read.plans[i].time_s, plans.plans[i].time_s);
    EXPECT_EQ(read.plans[i].regions_visited, plans.plans[i].regions_visited);
    EXPECT_EQ(read.plans[i].start_q.size(), plans.plans[i].start_q.size());
  }
  EXPECT_EQ(read.metrics, plans.metrics);
}

TEST(Plan, SameSeedGivesTheSameRandomStarts) {
  const World& w = TheWorld();
  PlanOptions options;
  options.random_starts = 6;
  const Plans a = RunPlans(w.regions, w.lift, w.safe_set, w.trajectories, options, SilentReporter());
  const Plans b = RunPlans(w.regions, w.lift, w.safe_set, w.trajectories, options, SilentReporter());
  options.seed = 2;
  const Plans c = RunPlans(w.regions, w.lift, w.safe_set, w.trajectories, options, SilentReporter());
  bool differs = false;
  for (std::size_t i = 8; i < a.plans.size(); ++i) {
    EXPECT_EQ(a.plans[i].start_label, b.plans[i].start_label);
    differs = differs || a.plans[i].start_label != c.plans[i].start_label;
  }
  EXPECT_TRUE(differs);
}

TEST(Plan, OptionsCheckNamesTheParameter) {
  PlanOptions options;
  std::string error;
  EXPECT_TRUE(options.Check(&error));
  options.policy = "hope";
  EXPECT_FALSE(options.Check(&error));
  EXPECT_NE(error.find("plan.policy"), std::string::npos);
  bool declared = false;
  for (const auto& d : PlanParams().Decls()) {
    if (d.name == "plan.policy") {
      declared = true;
      EXPECT_EQ(d.default_value, "refuse");
    }
  }
  EXPECT_TRUE(declared);
}

}  // namespace
}  // namespace demoplan
