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

// The stage on a world: its shared embedding, then the assessment (the
// world's sessions stand in for their own logs).
Assessment AssessWorld(const Trajectories& t, const AssessOptions& options = AssessOptions{},
                       Embeddings* shared = nullptr) {
  const ReusedOptions reused = SmallOptions();
  const Graphs graphs = BuildGraphs(t, reused.neighbours, SilentReporter());
  const Embeddings embeddings = RunEmbed(t, graphs, reused.embed, SilentReporter());
  if (shared != nullptr) *shared = embeddings;
  return RunAssess(t, embeddings, reused, options, SilentReporter(), &t);
}

TEST(RocAuc, CountsOrderedPairsAndHalfTies) {
  EXPECT_DOUBLE_EQ(RocAuc({3, 2, 1, 0}, {true, true, false, false}), 1.0);
  EXPECT_DOUBLE_EQ(RocAuc({0, 1, 2, 3}, {true, true, false, false}), 0.0);
  // Pairs (pos, neg): (2 vs 1) win, (2 vs 2) tie, (0 vs 1) loss, (0 vs 2) loss.
  EXPECT_DOUBLE_EQ(RocAuc({2, 0, 1, 2}, {true, true, false, false}), 1.5 / 4);
  EXPECT_TRUE(std::isnan(RocAuc({1, 2}, {true, true})));
  // A score that is not finite is left out.
  EXPECT_DOUBLE_EQ(RocAuc({3, std::nan(""), 1}, {true, true, false}), 1.0);
}

TEST(Statistics, AverageRanksRobustScaleAndReliability) {
  EXPECT_EQ(AverageRanks({10, 20, 20, 5}), (std::vector<double>{2, 3.5, 3.5, 1}));
  // Median 3, |deviations| 2 1 0 1 2: MAD 1.
  const RobustScale r = RobustLocationScale({1, 2, 3, 4, 5});
  EXPECT_DOUBLE_EQ(r.centre, 3);
  EXPECT_DOUBLE_EQ(r.scale, 1.4826);
  EXPECT_DOUBLE_EQ(r.Z(10, 3.0), 3.0);  // clipped
  // Most values at the median: the mean absolute deviation stands in.
  const RobustScale zeros = RobustLocationScale({0, 0, 0, 0, 4});
  EXPECT_DOUBLE_EQ(zeros.centre, 0);
  EXPECT_NEAR(zeros.scale, 0.8 * std::sqrt(std::acos(-1.0) / 2), 1e-12);
  EXPECT_DOUBLE_EQ(RobustLocationScale({2, 2, 2}).Z(5, 3), 0.0);
  // One-way ANOVA by hand: groups {1, 3}, {5, 7}, {9, 11}: group means
  // 2, 6, 10, grand mean 6; MS_between = 2 * (16 + 0 + 16) / 2 = 32,
  // MS_within = 6 * 1 / 3 = 2; 1 - 2 / 32.
  EXPECT_NEAR(MeanReliability({1, 3, 5, 7, 9, 11}, {0, 0, 1, 1, 2, 2}, 3), 1 - 2.0 / 32, 1e-12);
  EXPECT_DOUBLE_EQ(MeanReliability({1, 1, 5, 5}, {0, 0, 1, 1}, 2), 1.0);
  EXPECT_DOUBLE_EQ(MeanReliability({1, 5, 5, 1}, {0, 0, 1, 1}, 2), 0.0);
  EXPECT_TRUE(std::isnan(MeanReliability({1, 2}, {0, 1}, 2)));  // one session each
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

// The top-d Lanczos MDS against the full dense eigensolve of the same B, on
// ST-Isomap geodesics of repeated noisy reaches (one demonstrator's sessions)
// and on spatial-graph geodesics of 3-D and 7-D clouds, over several seeds
// and sizes: eigenvalues and coordinates, signs included, to tolerance.
TEST(TopEigenpairsMds, EqualsTheFullDenseEigensolve) {
  int compared = 0;
  for (unsigned seed = 1; seed <= 4; ++seed) {
    std::mt19937 rng(seed);
    std::normal_distribution<double> noise(0, 0.01);
    std::uniform_real_distribution<double> vary(-0.3, 0.3);
    // Sessions of one reach, each with its own offset and speed.
    Trajectories t;
    for (int c = 0; c < 4; ++c) {
      t.channel_names.push_back("j" + std::to_string(c));
      t.channel_units.push_back("rad");
    }
    const int sessions = 3 + static_cast<int>(seed % 3);
    for (int s = 0; s < sessions; ++s) {
      Session session;
      session.id = "s" + std::to_string(s);
      const int samples = 30 + 20 * static_cast<int>(seed) + 5 * s;
      session.time_s.resize(samples);
      session.q.resize(samples, 4);
      const double offset = vary(rng), speed = 1 + vary(rng);
      for (int i = 0; i < samples; ++i) {
        const double u = static_cast<double>(i) / (samples - 1);
        session.time_s[i] = i / 25.0;
        for (int c = 0; c < 4; ++c) {
          session.q(i, c) = std::sin(2.5 * u * speed + 0.6 * c) + 0.2 * offset * c + noise(rng);
        }
      }
      t.sessions.push_back(std::move(session));
    }
    NeighboursOptions st;
    st.st_K = std::min(st.st_K, sessions);
    const NeighbourGraph st_graph =
        BuildStGraph(NeighbourSpace(t, st), t.SessionOffsets(), st, SilentReporter());
    // Clouds: 3-D and 7-D, up to the dense limit.
    std::vector<NeighbourGraph> graphs{st_graph};
    for (int dims : {3, 7}) {
      const int n = dims == 3 ? 150 * static_cast<int>(seed) : kDenseMdsLimit - 10 * static_cast<int>(seed);
      Eigen::MatrixXd points(n, dims);
      std::normal_distribution<double> unit(0, 1);
      for (int i = 0; i < n; ++i) {
        for (int d = 0; d < dims; ++d) points(i, d) = unit(rng) * (1.0 + d);
      }
      graphs.push_back(BuildSpatialGraph(points, NeighboursOptions{}, SilentReporter()));
    }
    for (const NeighbourGraph& g : graphs) {
      const GeodesicMatrix geodesics = AllPairsGeodesics(g, "test", SilentReporter());
      // The dense solver's first columns do not depend on how many are asked for.
      ASSERT_LE(geodesics.size(), kDenseMdsLimit);
      const MdsResult dense = ClassicalMds(geodesics, 10, SilentReporter());
      ASSERT_EQ(dense.solver, "dense");
      for (int dims : {2, 5, 10}) {
        const MdsResult top = TopEigenpairsMds(geodesics, dims, SilentReporter());
        ASSERT_EQ(top.solver.rfind("spectra", 0), 0u) << top.solver;
        ASSERT_EQ(top.coords.rows(), dense.coords.rows());
        ASSERT_EQ(top.coords.cols(), dims);
        const double scale = dense.eigenvalues[0];
        for (int c = 0; c < dims; ++c) {
          EXPECT_NEAR(top.eigenvalues[c], dense.eigenvalues[c], 1e-9 * scale) << "seed " << seed << " column " << c;
          const double size = dense.coords.col(c).norm();
          EXPECT_LT((top.coords.col(c) - dense.coords.col(c)).norm(), 1e-6 * size)
              << "seed " << seed << " n " << geodesics.size() << " column " << c << " of " << dims;
        }
        ++compared;
      }
    }
  }
  EXPECT_EQ(compared, 4 * 3 * 3);
}

TEST(Assess, ExperiencedDemonstratorsScoreHigherAndAreAssessedRight) {
  const Trajectories t = MakeDemonstrations(3, 2);
  const Assessment a = AssessWorld(t);
  ASSERT_EQ(a.demonstrators.size(), 6u);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(a.demonstrators[i].label, "experienced") << i;
  EXPECT_EQ(a.levels, (std::vector<std::string>{"inexperienced", "experienced"}));
  EXPECT_EQ(a.positive_label, "experienced");
  EXPECT_DOUBLE_EQ(a.auc, 1.0);
  EXPECT_EQ(a.folds, 6);
  EXPECT_DOUBLE_EQ(a.accuracy, 1.0);
  EXPECT_DOUBLE_EQ(a.supervised_auc, 1.0);
  for (const auto& d : a.demonstrators) {
    EXPECT_EQ(d.level, d.label) << d.demonstrator;
    EXPECT_EQ(static_cast<int>(d.residual.size()), 5);
    EXPECT_EQ(d.sessions.size(), 2u);
    // The breakdown adds up to the score.
    double sum = 0;
    for (double c : d.contributions) sum += c;
    EXPECT_NEAR(sum, d.score, 1e-12) << d.demonstrator;
  }
  // Every feature of every session is there, and the set features only per
  // demonstrator.
  ASSERT_EQ(a.sessions.size(), 12u);
  const int residual = a.FeatureIndex("residual"), task_time = a.FeatureIndex("task_time");
  ASSERT_GE(residual, 0);
  ASSERT_GE(task_time, 0);
  EXPECT_TRUE(std::isnan(a.sessions[0].features[residual]));
  EXPECT_GT(a.sessions[0].features[task_time], 2.0);
  // The artifact keeps everything.
  const Assessment back = Assessment::FromArtifact(a.ToArtifact());
  ASSERT_EQ(back.demonstrators.size(), 6u);
  EXPECT_EQ(back.demonstrators[0].demonstrator, a.demonstrators[0].demonstrator);
  EXPECT_EQ(back.demonstrators[5].sessions, a.demonstrators[5].sessions);
  for (std::size_t j = 0; j < a.feature_names.size(); ++j) {
    const double x = a.demonstrators[2].features[j], y = back.demonstrators[2].features[j];
    EXPECT_TRUE(x == y || (std::isnan(x) && std::isnan(y))) << a.feature_names[j];
  }
  EXPECT_EQ(back.feature_names, a.feature_names);
  EXPECT_EQ(back.sessions[3].features[task_time], a.sessions[3].features[task_time]);
  EXPECT_DOUBLE_EQ(back.auc, a.auc);
  EXPECT_EQ(back.agreement.size(), a.agreement.size());
  EXPECT_EQ(back.model, a.model);
  EXPECT_EQ(back.Table().size(), 6u);
}

TEST(Assess, WithoutLabelsItRanks) {
  Trajectories t = MakeDemonstrations(2, 2);
  for (auto& s : t.sessions) s.skill.clear();
  const Assessment a = AssessWorld(t);
  EXPECT_FALSE(a.labelled());
  EXPECT_TRUE(std::isnan(a.auc));
  EXPECT_EQ(a.folds, 0);
  ASSERT_EQ(a.demonstrators.size(), 4u);
  EXPECT_EQ(a.demonstrators[0].level, "rank 1 of 4");
  EXPECT_EQ(a.demonstrators[0].demonstrator.rfind("expert", 0), 0u);
  EXPECT_EQ(a.demonstrators[1].demonstrator.rfind("expert", 0), 0u);
  // Without labels no number is NaN in the JSON table.
  for (const auto& row : a.Table()) EXPECT_TRUE(row["score"].is_number());
}

TEST(Assess, TheCombinedScoreDoesNotSeeTheLabels) {
  Trajectories t = MakeDemonstrations(3, 2);
  const Assessment a = AssessWorld(t);
  // Swap the labels of the two groups: every score stays, the AUC turns.
  for (auto& s : t.sessions) s.skill = s.skill == "experienced" ? "inexperienced" : "experienced";
  const Assessment b = AssessWorld(t);
  ASSERT_EQ(a.demonstrators.size(), b.demonstrators.size());
  for (std::size_t i = 0; i < a.demonstrators.size(); ++i) {
    EXPECT_EQ(a.demonstrators[i].demonstrator, b.demonstrators[i].demonstrator);
    EXPECT_DOUBLE_EQ(a.demonstrators[i].score, b.demonstrators[i].score);
  }
  EXPECT_DOUBLE_EQ(b.auc, 1.0 - a.auc);
}

TEST(Assess, AHeldOutDemonstratorsOwnLabelNeverReachesItsScore) {
  // Leave one demonstrator out: their supervised score comes from a model
  // fitted on the others, so changing their own label leaves it as it is.
  Trajectories t = MakeDemonstrations(4, 2, 5);
  const Assessment a = AssessWorld(t);
  const std::string held = "expert-2";
  for (auto& s : t.sessions) {
    if (s.demonstrator == held) s.skill = "inexperienced";
  }
  const Assessment b = AssessWorld(t);
  auto find = [&](const Assessment& x, const std::string& who) {
    for (const auto& d : x.demonstrators) {
      if (d.demonstrator == who) return d;
    }
    ADD_FAILURE() << who;
    return DemonstratorSkill{};
  };
  EXPECT_TRUE(std::isfinite(find(a, held).supervised_score));
  EXPECT_DOUBLE_EQ(find(a, held).supervised_score, find(b, held).supervised_score);
  // Another demonstrator's fold did train on the changed label.
  EXPECT_NE(find(a, "novice-1").supervised_score, find(b, "novice-1").supervised_score);
}

TEST(Assess, OrderedLevelsRatingsAndEachFeatureAlone) {
  // Three groups: the middle one halfway in every trait.
  Trajectories low = MakeDemonstrations(3, 2, 8), high = MakeDemonstrations(3, 2, 9);
  Trajectories t = low;
  t.sessions.clear();
  for (const auto& s : high.sessions) {
    if (s.skill == "experienced") t.sessions.push_back(s);  // experts
  }
  for (const auto& s : low.sessions) {
    Session middle = s;
    if (s.skill == "experienced") continue;
    t.sessions.push_back(s);  // novices
    // Intermediates: a novice's session blended halfway to an expert's.
    const Session& expert = high.sessions[&s - &low.sessions[0] - 6];
    middle.id = "mid-" + s.id;
    middle.demonstrator = "mid-" + s.demonstrator;
    middle.q = 0.5 * (s.q + expert.q);
    t.sessions.push_back(middle);
  }
  t.skill_levels = {"novice", "intermediate", "expert"};
  for (auto& s : t.sessions) {
    s.skill = s.demonstrator.rfind("expert", 0) == 0 ? "expert" : s.demonstrator.rfind("mid", 0) == 0 ? "intermediate" : "novice";
    s.rating = s.skill == "expert" ? 4.5 : s.skill == "intermediate" ? 3.0 : 1.5;
  }
  t.sessions[0].rating = 3.5;  // one rating out of line
  const Assessment a = AssessWorld(t);
  EXPECT_EQ(a.levels, t.skill_levels);
  EXPECT_EQ(a.positive_label, "expert");
  EXPECT_EQ(a.folds, 9);
  EXPECT_TRUE(std::isfinite(a.supervised_spearman_level));
  // Recomputed from the table: the AUC (expert against novice), rho
  // against the levels and the mean ratings, for the score and each
  // feature alone (its sign by meaning).
  std::vector<double> score, level, rating;
  std::vector<bool> expert;
  std::vector<double> extreme_score;
  for (const auto& d : a.demonstrators) {
    score.push_back(d.score);
    level.push_back(d.label == "expert" ? 2 : d.label == "intermediate" ? 1 : 0);
    rating.push_back(d.rating);
    if (d.label != "intermediate") {
      extreme_score.push_back(d.score);
      expert.push_back(d.label == "expert");
    }
  }
  EXPECT_NEAR(a.auc, RocAuc(extreme_score, expert), 1e-12);
  EXPECT_NEAR(a.spearman_level, Spearman(score, level), 1e-12);
  EXPECT_NEAR(a.spearman_rating, Spearman(score, rating), 1e-12);
  const int f = a.FeatureIndex("spread");
  std::vector<double> feature;
  for (const auto& d : a.demonstrators) feature.push_back(-d.features[f]);
  ASSERT_TRUE(std::isfinite(Spearman(feature, level)));
  EXPECT_NEAR(a.agreement[f].spearman_level, Spearman(feature, level), 1e-12);
  EXPECT_NEAR(a.agreement[f].spearman_rating, Spearman(feature, rating), 1e-12);
  // The mean rating of expert-1 takes the out-of-line session in.
  for (const auto& d : a.demonstrators) {
    if (d.demonstrator == "expert-1") {
      EXPECT_DOUBLE_EQ(d.rating, 4.0);
    }
  }
}

TEST(Assess, TheVerdictSaysWhenTheCombinedScoreFallsShort) {
  const Trajectories t = MakeDemonstrations(3, 2);
  const Assessment a = AssessWorld(t);
  // A score of the weakest feature alone.
  int weakest = -1;
  for (std::size_t j = 0; j < a.agreement.size(); ++j) {
    if (!std::isfinite(a.agreement[j].auc)) continue;
    if (weakest < 0 || a.agreement[j].auc < a.agreement[weakest].auc) weakest = static_cast<int>(j);
  }
  ASSERT_GE(weakest, 0);
  AssessOptions options;
  options.score_features = a.feature_names[weakest];
  const Assessment weak = AssessWorld(t, options);
  double best = 0;
  for (const auto& g : weak.agreement) best = std::max(best, std::isfinite(g.auc) ? g.auc : 0.0);
  const bool short_of_best = weak.auc < best - 1e-9;
  EXPECT_NE(weak.verdict.find("the combined score's "), std::string::npos) << weak.verdict;
  EXPECT_EQ(weak.verdict.find("is NOT as good") != std::string::npos, short_of_best) << weak.verdict;
  EXPECT_TRUE(short_of_best) << "the weakest feature " << a.feature_names[weakest] << " has AUC "
                             << a.agreement[weakest].auc;
}

TEST(Assess, NewSessionsScoreAsTheStageScoredThem) {
  const Trajectories t = MakeDemonstrations(3, 2);
  Embeddings shared;
  const Assessment a = AssessWorld(t, AssessOptions{}, &shared);
  // A demonstrator's own sessions, scored as new: the same features and
  // score as the stage gave them.
  for (const std::string who : {"expert-2", "novice-3"}) {
    Trajectories own = t;
    own.sessions.clear();
    for (const auto& s : t.sessions) {
      if (s.demonstrator == who) own.sessions.push_back(s);
    }
    const NewSessionsScore s = ScoreNewSessions(a, t, shared, own, &own, SmallOptions(), SilentReporter());
    const DemonstratorSkill* stored = nullptr;
    for (const auto& d : a.demonstrators) {
      if (d.demonstrator == who) stored = &d;
    }
    ASSERT_NE(stored, nullptr);
    EXPECT_NEAR(s.skill.score, stored->score, 1e-9) << who;
    EXPECT_TRUE(std::isfinite(s.skill.supervised_score)) << who;
    for (std::size_t j = 0; j < a.feature_names.size(); ++j) {
      if (std::isnan(stored->features[j])) continue;
      EXPECT_NEAR(s.skill.features[j], stored->features[j], 1e-9 * std::max(1.0, std::abs(stored->features[j])))
          << who << " " << a.feature_names[j];
    }
    EXPECT_EQ(s.rank_among, stored->rank) << who;
  }
  // One session alone: the features of a set are left out, the rest scored.
  Trajectories one = t;
  one.sessions = {t.sessions[0]};
  const NewSessionsScore single = ScoreNewSessions(a, t, shared, one, &one, SmallOptions(), SilentReporter());
  EXPECT_TRUE(std::isnan(single.skill.features[a.FeatureIndex("residual")]));
  EXPECT_TRUE(std::isnan(single.skill.features[a.FeatureIndex("variability")]));
  EXPECT_TRUE(std::isfinite(single.skill.score));
  EXPECT_FALSE(single.skill.level.empty());
}

TEST(AssessOptions, NamesAnUnknownScoreFeature) {
  AssessOptions options;
  options.score_features = "task_time,speediness";
  std::string error;
  EXPECT_FALSE(options.Check(&error));
  EXPECT_NE(error.find("unknown feature 'speediness'"), std::string::npos) << error;
  options.score_features = "task_time, path_length:joints";
  EXPECT_TRUE(options.Check(&error)) << error;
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
  const Assessment a = RunAssess(t, embeddings, reused, AssessOptions{}, SilentReporter(), &raw);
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
