#include "stages/assess/assess.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <random>

#include <gtest/gtest.h>

#include "stages/denoise/denoise.h"
#include "stages/ingest/ingest.h"

namespace demoplan {
namespace {

// Demonstrators moving along one 7-D reach; the "inexperienced" ones with
// hesitations, jitter and a personal detour, the "experienced" ones with
// small, smooth variations.
Trajectories MakeDemonstrations(int per_group, int sessions_each, unsigned seed = 3) {
  Trajectories t;
  t.dataset_name = "assess-world";
  for (int c = 0; c < 7; ++c) {
    t.channel_names.push_back("J" + std::to_string(c + 1));
    t.channel_units.push_back("rad");
  }
  t.lower = t.upper = t.velocity_limit = Eigen::VectorXd::Constant(7, std::nan(""));
  std::mt19937 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (int g = 0; g < 2; ++g) {
    const bool skilled = g == 0;
    for (int p = 0; p < per_group; ++p) {
      const std::string who = (skilled ? "expert-" : "novice-") + std::to_string(p + 1);
      for (int k = 0; k < sessions_each; ++k) {
        Session s;
        s.id = who + "-s" + std::to_string(k + 1);
        s.demonstrator = who;
        s.skill = skilled ? "experienced" : "inexperienced";
        const int n = 160;
        s.time_s.resize(n);
        s.q.resize(n, 7);
        // Inexperienced: each session off the common path in its own way
        // (per channel), an overshoot corrected by moving back (progress
        // runs backwards for a while), and more jitter.
        Eigen::VectorXd detour(7);
        for (int c = 0; c < 7; ++c) detour(c) = (skilled ? 0.01 : 0.15) * normal(rng);
        const double overshoot_at = 0.25 + 0.5 * std::abs(normal(rng)) / 3;
        for (int i = 0; i < n; ++i) {
          double u = static_cast<double>(i) / (n - 1);
          if (!skilled && u > overshoot_at && u < overshoot_at + 0.2) {
            u += 0.1 * std::sin(2 * M_PI * (u - overshoot_at) / 0.2);
          }
          s.time_s(i) = 0.02 * i;
          for (int c = 0; c < 7; ++c) {
            s.q(i, c) = std::sin(2.5 * u + 0.7 * c) + 0.4 * c * u + detour(c) * std::sin(M_PI * u) +
                        (skilled ? 0.003 : 0.02) * normal(rng);
          }
        }
        t.sessions.push_back(s);
      }
    }
  }
  return t;
}

ReusedOptions SmallOptions() {
  ReusedOptions o;
  o.embed.dims = 5;
  o.embed.landmarks = 0;
  o.neighbours.st_K = 4;
  o.neighbours.st_window = 5;
  o.neighbours.st_trivial_window = 10;
  return o;
}

TEST(RocAuc, CountsOrderedPairsAndHalfTies) {
  EXPECT_DOUBLE_EQ(RocAuc({3, 2, 1, 0}, {true, true, false, false}), 1.0);
  EXPECT_DOUBLE_EQ(RocAuc({0, 1, 2, 3}, {true, true, false, false}), 0.0);
  // Pairs (pos, neg): (2 vs 1) win, (2 vs 2) tie, (0 vs 1) loss, (0 vs 2) loss.
  EXPECT_DOUBLE_EQ(RocAuc({2, 0, 1, 2}, {true, true, false, false}), 1.5 / 4);
  EXPECT_TRUE(std::isnan(RocAuc({1, 2}, {true, true})));
}

TEST(FitThreshold, SeparatesTheClassesInTheMiddleOfTheGap) {
  EXPECT_DOUBLE_EQ(FitThreshold({0.1, 0.2, 0.8, 0.9}, {false, false, true, true}), 0.5);
  // Overlap: 0.3 is positive, 0.4 negative; the best cut keeps three of four.
  const double t = FitThreshold({0.1, 0.3, 0.4, 0.9}, {false, true, false, true});
  int right = 0;
  const std::vector<double> s{0.1, 0.3, 0.4, 0.9};
  const std::vector<bool> p{false, true, false, true};
  for (int i = 0; i < 4; ++i) right += (s[i] >= t) == p[i] ? 1 : 0;
  EXPECT_EQ(right, 3);
}

TEST(SessionSpread, MatchesAHandComputedValue) {
  // Two demonstrators, one session each, along x; the embedding puts A's
  // session on y = 0 and B's on y = 1. The consensus (median of two) is
  // y = 0.5, so each session is 0.5 away at every fraction.
  Trajectories t;
  t.channel_names = {"x"};
  t.channel_units = {"m"};
  for (int s = 0; s < 2; ++s) {
    Session session;
    session.id = s == 0 ? "a1" : "b1";
    session.demonstrator = s == 0 ? "A" : "B";
    session.time_s = Eigen::VectorXd::LinSpaced(11, 0, 1);
    session.q = Eigen::MatrixXd::Zero(11, 1);
    t.sessions.push_back(session);
  }
  MethodEmbedding shared;
  shared.coords.resize(22, 2);
  for (int i = 0; i < 22; ++i) {
    shared.coords(i, 0) = (i % 11) / 10.0;
    shared.coords(i, 1) = i < 11 ? 0.0 : 1.0;
    shared.point_index.push_back(i);
  }
  AssessOptions options;
  options.samples = 21;
  const auto spread = SessionSpread(t, shared, {"A", "B"}, options);
  // RMS radius: x spread over [0, 1] (variance of 11 equally spaced points
  // is 110 / 11 / 100 = 0.1), y = +-0.5 (variance 0.25).
  const double radius = std::sqrt(0.1 + 0.25);
  ASSERT_EQ(spread.size(), 2u);
  EXPECT_NEAR(spread[0], 0.5 / radius, 1e-12);
  EXPECT_NEAR(spread[1], 0.5 / radius, 1e-12);
}

TEST(SessionSpread, ConsistentSessionsSpreadLess) {
  const Trajectories t = MakeDemonstrations(2, 2);
  const MethodEmbedding svd = EmbedSvd(t.Stacked(), 3);
  AssessOptions options;
  const std::vector<std::string> who{"expert-1", "expert-2", "novice-1", "novice-2"};
  const auto spread = SessionSpread(t, svd, who, options);
  EXPECT_LT(std::max(spread[0], spread[1]), std::min(spread[2], spread[3]));
}

TEST(Assess, ExperiencedDemonstratorsScoreHigherAndAreAssessedRight) {
  const Trajectories t = MakeDemonstrations(3, 2);
  const ReusedOptions reused = SmallOptions();
  const Graphs graphs = BuildGraphs(t, reused.neighbours, SilentReporter());
  const Embeddings embeddings = RunEmbed(t, graphs, reused.embed, SilentReporter());
  const Assessment a = RunAssess(t, embeddings, reused, AssessOptions{}, SilentReporter());
  ASSERT_EQ(a.demonstrators.size(), 6u);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(a.demonstrators[i].label, "experienced") << i;
  EXPECT_EQ(a.positive_label, "experienced");
  EXPECT_DOUBLE_EQ(a.auc, 1.0);
  EXPECT_EQ(a.folds, 6);
  EXPECT_DOUBLE_EQ(a.accuracy, 1.0);
  for (const auto& d : a.demonstrators) {
    EXPECT_EQ(d.level, d.label) << d.demonstrator;
    EXPECT_EQ(static_cast<int>(d.residual.size()), reused.embed.dims);
    EXPECT_EQ(d.sessions.size(), 2u);
  }
  // The artifact keeps everything.
  const Assessment back = Assessment::FromArtifact(a.ToArtifact());
  ASSERT_EQ(back.demonstrators.size(), 6u);
  EXPECT_EQ(back.demonstrators[0].demonstrator, a.demonstrators[0].demonstrator);
  EXPECT_EQ(back.demonstrators[5].sessions, a.demonstrators[5].sessions);
  EXPECT_DOUBLE_EQ(back.auc, a.auc);
  EXPECT_EQ(back.Table().size(), 6u);
}

TEST(Assess, WithoutLabelsItRanks) {
  Trajectories t = MakeDemonstrations(2, 2);
  for (auto& s : t.sessions) s.skill.clear();
  const ReusedOptions reused = SmallOptions();
  const Graphs graphs = BuildGraphs(t, reused.neighbours, SilentReporter());
  const Embeddings embeddings = RunEmbed(t, graphs, reused.embed, SilentReporter());
  const Assessment a = RunAssess(t, embeddings, reused, AssessOptions{}, SilentReporter());
  EXPECT_FALSE(a.labelled());
  EXPECT_TRUE(std::isnan(a.auc));
  ASSERT_EQ(a.demonstrators.size(), 4u);
  EXPECT_EQ(a.demonstrators[0].level, "rank 1 of 4");
  EXPECT_EQ(a.demonstrators[0].demonstrator.rfind("expert", 0), 0u);
  EXPECT_EQ(a.demonstrators[1].demonstrator.rfind("expert", 0), 0u);
  // Without labels no number is NaN in the JSON table.
  for (const auto& row : a.Table()) EXPECT_TRUE(row["score"].is_number());
}

TEST(Assess, OnWamTouch3ExperiencedRankAboveInexperienced) {
  // DEMOPLAN_WAM_TOUCH3 points at another copy (e.g. one `demoplan simulate` wrote).
  const char* elsewhere = std::getenv("DEMOPLAN_WAM_TOUCH3");
  const std::string dataset =
      elsewhere != nullptr ? elsewhere : std::string(DEMOPLAN_SOURCE_DIR) + "/datasets/wam-touch3";
  if (!std::filesystem::exists(dataset + "/dataset.yaml")) {
    GTEST_SKIP() << "datasets/wam-touch3 is not there";
  }
  const Trajectories raw = IngestDataset(dataset, IngestOptions{}, SilentReporter());
  const Trajectories t = Denoise(raw, DenoiseOptions{}, SilentReporter());
  ReusedOptions reused;  // the defaults of a plain `demoplan run`
  const Graphs graphs = BuildGraphs(t, reused.neighbours, SilentReporter());
  const Embeddings embeddings = RunEmbed(t, graphs, reused.embed, SilentReporter());
  const Assessment a = RunAssess(t, embeddings, reused, AssessOptions{}, SilentReporter());
  double worst_experienced = std::numeric_limits<double>::infinity();
  double best_inexperienced = -worst_experienced;
  for (const auto& d : a.demonstrators) {
    std::printf("%-12s %-14s R(2) %.4f spread %.4f score %.3f rank %d level %s\n",
                d.demonstrator.c_str(), d.label.c_str(), d.residual_2d, d.spread, d.score, d.rank,
                d.level.c_str());
    if (d.label == "experienced") worst_experienced = std::min(worst_experienced, d.score);
    if (d.label == "inexperienced") best_inexperienced = std::max(best_inexperienced, d.score);
  }
  std::printf("%s\n", a.summary.c_str());
  EXPECT_GT(worst_experienced, best_inexperienced);
  EXPECT_DOUBLE_EQ(a.auc, 1.0);
}

}  // namespace
}  // namespace demoplan
