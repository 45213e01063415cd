// The skill assessment's statistics and kinematic measures against
// independent references (scikit-learn, scipy, the published SPARC
// definition) on families of random cases: AUC and Spearman's rho with
// ties, speed peaks by prominence, SPARC, and the penalised logistic and
// ordinal models; and whole assessments of simulated skill groups (several
// scenarios, seeds and traits) recomputed from the features they measured:
// the combined score, every feature's and the score's agreement with the
// levels and ratings, and the supervised model held out one demonstrator
// at a time.
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <algorithm>
#include <random>
#include <string>
#include <vector>

#include <unistd.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "stages/assess/assess.h"
#include "stages/assess/features.h"
#include "stages/assess/statistics.h"
#include "tests/sweep/skill_sweep.h"

namespace demoplan {
namespace {

namespace fs = std::filesystem;

// Runs the oracle script over `cases` and returns its results.
nlohmann::json RunOracle(const nlohmann::json& cases, const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("demoplan_assess_oracle_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string in = (dir / (name + ".json")).string(), out = (dir / (name + ".out.json")).string();
  std::ofstream(in) << cases.dump();
  const std::string command = std::string(DEMOPLAN_PYTHON3) + " " + DEMOPLAN_SOURCE_DIR +
                              "/tests/oracle/assess_oracle.py " + in + " " + out;
  EXPECT_EQ(std::system(command.c_str()), 0) << command;
  std::ifstream result(out);
  nlohmann::json j = nlohmann::json::parse(result);
  fs::remove_all(dir);
  return j;
}

std::vector<double> Tied(std::mt19937& rng, int n, int distinct) {
  std::uniform_int_distribution<int> value(0, distinct - 1);
  std::vector<double> v(n);
  for (double& x : v) x = value(rng) * 0.5;
  return v;
}

TEST(AssessOracle, AucWithTiesMatchesScikitLearn) {
  std::mt19937 rng(11);
  nlohmann::json cases = nlohmann::json::array();
  std::vector<std::pair<std::vector<double>, std::vector<bool>>> mine;
  for (int c = 0; c < 40; ++c) {
    const int n = 5 + c * 2;
    std::vector<double> scores = Tied(rng, n, c % 2 == 0 ? 4 : 50);
    std::vector<bool> positive(n);
    std::vector<int> labels(n);
    for (int i = 0; i < n; ++i) {
      labels[i] = (rng() % 3 == 0 || i == 0) && i != 1 ? 1 : 0;
      positive[i] = labels[i] == 1;
    }
    cases.push_back({{"kind", "auc"}, {"scores", scores}, {"positive", labels}});
    mine.push_back({scores, positive});
  }
  const nlohmann::json expected = RunOracle(cases, "auc");
  for (std::size_t c = 0; c < mine.size(); ++c) {
    EXPECT_NEAR(RocAuc(mine[c].first, mine[c].second), expected[c].get<double>(), 1e-12) << "case " << c;
  }
}

TEST(AssessOracle, SpearmanWithTiesMatchesScipy) {
  std::mt19937 rng(12);
  nlohmann::json cases = nlohmann::json::array();
  std::vector<std::pair<std::vector<double>, std::vector<double>>> mine;
  for (int c = 0; c < 40; ++c) {
    const int n = 4 + c;
    std::vector<double> x = Tied(rng, n, 3 + c % 7), y = Tied(rng, n, 2 + c % 5);
    // Some cases correlated, so that rho spans its range.
    if (c % 3 == 0) {
      for (int i = 0; i < n; ++i) y[i] = x[i] + (rng() % 2);
    }
    cases.push_back({{"kind", "spearman"}, {"x", x}, {"y", y}});
    mine.push_back({x, y});
  }
  const nlohmann::json expected = RunOracle(cases, "spearman");
  for (std::size_t c = 0; c < mine.size(); ++c) {
    if (expected[c].is_null()) {
      EXPECT_TRUE(std::isnan(Spearman(mine[c].first, mine[c].second))) << "case " << c;
      continue;
    }
    EXPECT_NEAR(Spearman(mine[c].first, mine[c].second), expected[c].get<double>(), 1e-12) << "case " << c;
  }
}

TEST(AssessOracle, SpeedPeaksByProminenceMatchScipy) {
  std::mt19937 rng(13);
  std::normal_distribution<double> normal(0.0, 1.0);
  nlohmann::json cases = nlohmann::json::array();
  std::vector<std::vector<double>> signals;
  std::vector<std::pair<double, double>> thresholds;
  for (int c = 0; c < 20; ++c) {
    const int n = 50 + 20 * c;
    std::vector<double> x(n);
    double walk = 0;
    for (int i = 0; i < n; ++i) {
      walk = 0.9 * walk + normal(rng);
      // Quantised in some cases, so that plateaus occur.
      x[i] = c % 2 == 0 ? std::round(walk * 2) / 2 : walk;
    }
    const double prominence = 0.2 + 0.1 * (c % 5), height = c % 3 == 0 ? -10.0 : 0.0;
    cases.push_back({{"kind", "peaks"}, {"x", x}, {"prominence", prominence}, {"height", height}});
    signals.push_back(x);
    thresholds.push_back({prominence, height});
  }
  const nlohmann::json expected = RunOracle(cases, "peaks");
  for (std::size_t c = 0; c < signals.size(); ++c) {
    const Eigen::VectorXd x = Eigen::Map<const Eigen::VectorXd>(signals[c].data(), signals[c].size());
    EXPECT_EQ(ProminentPeaks(x, thresholds[c].first, thresholds[c].second), expected[c].get<std::vector<int>>())
        << "case " << c;
  }
}

TEST(AssessOracle, SparcMatchesThePublishedDefinition) {
  std::mt19937 rng(14);
  std::normal_distribution<double> normal(0.0, 1.0);
  nlohmann::json cases = nlohmann::json::array();
  std::vector<std::pair<Eigen::VectorXd, double>> mine;
  for (int c = 0; c < 16; ++c) {
    const double fs = c % 2 == 0 ? 25.0 : 100.0;
    const int n = static_cast<int>(fs * (1.0 + 0.5 * c));
    Eigen::VectorXd v(n);
    const int bumps = 1 + c % 4;
    for (int i = 0; i < n; ++i) {
      const double tau = static_cast<double>(i) / (n - 1);
      // One or more minimum-jerk speed bells, some with noise on top.
      const double local = std::fmod(tau * bumps, 1.0);
      v[i] = 30 * local * local * (1 - local) * (1 - local) + (c % 3 == 0 ? 0.05 * std::abs(normal(rng)) : 0.0);
    }
    cases.push_back({{"kind", "sparc"},
                     {"speed", std::vector<double>(v.data(), v.data() + n)},
                     {"fs", fs},
                     {"fc", 10.0},
                     {"amp", 0.05},
                     {"pad", 4}});
    mine.push_back({v, fs});
  }
  const nlohmann::json expected = RunOracle(cases, "sparc");
  for (std::size_t c = 0; c < mine.size(); ++c) {
    EXPECT_NEAR(Sparc(mine[c].first, mine[c].second, 10.0, 0.05, 4), expected[c].get<double>(), 1e-9)
        << "case " << c;
  }
}

// Random cases x (n x f) and levels from a latent score with noise.
void RandomCase(std::mt19937& rng, int n, int f, int levels, Eigen::MatrixXd* x, std::vector<int>* y) {
  std::normal_distribution<double> normal(0.0, 1.0);
  x->resize(n, f);
  y->assign(n, 0);
  Eigen::VectorXd w(f);
  for (int j = 0; j < f; ++j) w[j] = normal(rng);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < f; ++j) (*x)(i, j) = normal(rng);
    const double latent = x->row(i).dot(w) + normal(rng);
    // Cut the latent score into levels at its quantiles, roughly.
    (*y)[i] = std::clamp(static_cast<int>(std::floor((latent + 2.5) / 5.0 * levels)), 0, levels - 1);
  }
  for (int k = 0; k < levels; ++k) (*y)[k] = k;  // every level occurs
}

TEST(AssessOracle, PenalisedLogisticMatchesScikitLearn) {
  std::mt19937 rng(15);
  nlohmann::json cases = nlohmann::json::array();
  std::vector<std::pair<Eigen::MatrixXd, std::vector<int>>> data;
  std::vector<double> lambdas;
  for (int c = 0; c < 12; ++c) {
    Eigen::MatrixXd x;
    std::vector<int> y;
    RandomCase(rng, 20 + 5 * c, 2 + c % 5, 2, &x, &y);
    const double lambda = c % 3 == 0 ? 0.1 : c % 3 == 1 ? 1.0 : 10.0;
    nlohmann::json xs = nlohmann::json::array();
    for (Eigen::Index i = 0; i < x.rows(); ++i) {
      std::vector<double> row(x.cols());
      for (Eigen::Index j = 0; j < x.cols(); ++j) row[j] = x(i, j);
      xs.push_back(row);
    }
    // scikit-learn minimises |w|^2 / 2 + C sum(log loss): lambda = 1 / C.
    cases.push_back({{"kind", "logistic"}, {"x", xs}, {"y", y}, {"C", 1.0 / lambda}});
    data.push_back({x, y});
    lambdas.push_back(lambda);
  }
  const nlohmann::json expected = RunOracle(cases, "logistic");
  for (std::size_t c = 0; c < data.size(); ++c) {
    OrdinalFitOptions options;
    options.lambda = lambdas[c];
    const OrdinalModel m = FitOrdinalLogistic(data[c].first, data[c].second, 2, options);
    ASSERT_TRUE(m.converged) << "case " << c;
    const auto w = expected[c]["weights"].get<std::vector<double>>();
    for (std::size_t j = 0; j < w.size(); ++j) EXPECT_NEAR(m.weights[j], w[j], 1e-4) << "case " << c << " w" << j;
    // P(level 1) = sigma(eta - theta_0): the intercept is -theta_0.
    EXPECT_NEAR(-m.thresholds[0], expected[c]["intercept"].get<double>(), 1e-4) << "case " << c;
    // A convex problem: ours is the optimum, scikit-learn's no better.
    OrdinalModel theirs;
    theirs.weights = Eigen::Map<const Eigen::VectorXd>(w.data(), w.size());
    theirs.thresholds = Eigen::VectorXd::Constant(1, -expected[c]["intercept"].get<double>());
    EXPECT_LE(OrdinalObjective(m, data[c].first, data[c].second, lambdas[c]),
              OrdinalObjective(theirs, data[c].first, data[c].second, lambdas[c]) + 1e-10)
        << "case " << c;
  }
}

TEST(AssessOracle, OrdinalModelReachesTheOptimumScipyFinds) {
  std::mt19937 rng(16);
  nlohmann::json cases = nlohmann::json::array();
  struct Case {
    Eigen::MatrixXd x;
    std::vector<int> y;
    int levels;
    double lambda;
    bool nonnegative;
  };
  std::vector<Case> data;
  for (int c = 0; c < 12; ++c) {
    Case k;
    k.levels = 3 + c % 2;
    RandomCase(rng, 30 + 4 * c, 2 + c % 4, k.levels, &k.x, &k.y);
    k.lambda = c % 3 == 0 ? 0.1 : c % 3 == 1 ? 1.0 : 10.0;
    k.nonnegative = c % 2 == 1;
    nlohmann::json xs = nlohmann::json::array();
    for (Eigen::Index i = 0; i < k.x.rows(); ++i) {
      std::vector<double> row(k.x.cols());
      for (Eigen::Index j = 0; j < k.x.cols(); ++j) row[j] = k.x(i, j);
      xs.push_back(row);
    }
    cases.push_back({{"kind", "ordinal"}, {"x", xs}, {"y", k.y}, {"levels", k.levels}, {"lambda", k.lambda},
                     {"nonnegative", k.nonnegative}});
    data.push_back(k);
  }
  const nlohmann::json expected = RunOracle(cases, "ordinal");
  for (std::size_t c = 0; c < data.size(); ++c) {
    const Case& k = data[c];
    OrdinalFitOptions options;
    options.lambda = k.lambda;
    options.nonnegative = k.nonnegative;
    const OrdinalModel m = FitOrdinalLogistic(k.x, k.y, k.levels, options);
    EXPECT_TRUE(m.converged) << "case " << c;
    const double ours = OrdinalObjective(m, k.x, k.y, k.lambda);
    const double theirs = expected[c]["objective"].get<double>();
    // A convex problem: ours is the optimum, at least as low as scipy's.
    EXPECT_LE(ours, theirs + 1e-9) << "case " << c;
    EXPECT_NEAR(ours, theirs, 1e-6 * std::max(1.0, std::abs(theirs))) << "case " << c;
    const auto w = expected[c]["weights"].get<std::vector<double>>();
    for (std::size_t j = 0; j < w.size(); ++j) {
      EXPECT_NEAR(m.weights[j], w[j], 2e-4) << "case " << c << " w" << j;
      if (k.nonnegative) {
        EXPECT_GE(m.weights[j], 0.0);
      }
    }
    const auto theta = expected[c]["thresholds"].get<std::vector<double>>();
    for (std::size_t j = 0; j < theta.size(); ++j) EXPECT_NEAR(m.thresholds[j], theta[j], 2e-4) << "case " << c;
  }
}

nlohmann::json Values(const std::vector<double>& v) {
  nlohmann::json out = nlohmann::json::array();
  for (double x : v) out.push_back(std::isfinite(x) ? nlohmann::json(x) : nlohmann::json());
  return out;
}

// NaN where the oracle says null.
double Number(const nlohmann::json& j) { return j.is_number() ? j.get<double>() : std::nan(""); }

void ExpectSame(double ours, const nlohmann::json& theirs, double tolerance, const std::string& what) {
  if (theirs.is_null()) {
    EXPECT_TRUE(std::isnan(ours)) << what << ": " << ours << ", the oracle has none";
  } else {
    EXPECT_NEAR(ours, theirs.get<double>(), tolerance) << what;
  }
}

// The inputs of an assessment, as the oracle reads them.
nlohmann::json AssessmentCase(const Assessment& a, const AssessOptions& options) {
  std::vector<ChannelGroup> groups;
  for (const auto& name : a.feature_names) {
    if (name.rfind("path_length:", 0) == 0) groups.push_back({name.substr(12), "", {}, 1.0});
  }
  const std::vector<FeatureDef> defs = Features(groups);
  nlohmann::json features = nlohmann::json::array();
  for (std::size_t j = 0; j < a.feature_names.size(); ++j) {
    EXPECT_EQ(defs[j].name, a.feature_names[j]);
    features.push_back({{"name", defs[j].name},
                        {"better", defs[j].better},
                        {"log_scale", defs[j].log_scale},
                        {"per_session", defs[j].per_session},
                        {"replicated", defs[j].replicated},
                        {"in_score", a.agreement[j].in_score}});
  }
  nlohmann::json x = nlohmann::json::array(), level = nlohmann::json::array(), rating = nlohmann::json::array();
  std::map<std::string, int> index;
  for (const auto& d : a.demonstrators) {
    index[d.demonstrator] = static_cast<int>(x.size());
    x.push_back(Values(d.features));
    const auto it = std::find(a.levels.begin(), a.levels.end(), d.label);
    level.push_back(it == a.levels.end() ? -1 : static_cast<int>(it - a.levels.begin()));
    rating.push_back(std::isfinite(d.rating) ? nlohmann::json(d.rating) : nlohmann::json());
  }
  nlohmann::json xs = nlohmann::json::array(), session_of = nlohmann::json::array();
  for (const auto& s : a.sessions) {
    xs.push_back(Values(s.features));
    session_of.push_back(index.at(s.demonstrator));
  }
  return {{"kind", "assessment"},
          {"demonstrator_features", x},
          {"session_features", xs},
          {"session_demonstrator", session_of},
          {"features", features},
          {"level", level},
          {"levels", a.levels.size()},
          {"rating", rating},
          {"clip", options.clip},
          {"prior_reliability", options.prior_reliability},
          {"max_reliability", options.max_reliability},
          {"nonnegative", options.signed_weights},
          // The penalties FeatureDocumentation names.
          {"lambdas", {0.01, 0.1, 1.0, 10.0, 100.0}}};
}

TEST(AssessOracle, WholeAssessmentsOfSimulatedGroupsMatchTheirRecomputation) {
  struct Family {
    SweepCase which;
    int intermediate;
    bool signed_weights;
  };
  std::vector<Family> family;
  for (const char* traits : {"timing", "path", "tremor"}) {
    for (int seed = 1; seed <= 2; ++seed) family.push_back({{"wam-traits", traits, seed}, 0, seed == 1});
  }
  // Three ordered levels, ratings, 6-D tool tips.
  family.push_back({{"bimanual-transfer", "all", 3}, 3, true});
  family.push_back({{"bimanual-transfer", "timing", 4}, 3, false});

  const std::string scratch =
      (fs::temp_directory_path() / ("demoplan_assess_oracle_sim_" + std::to_string(::getpid()))).string();
  nlohmann::json cases = nlohmann::json::array();
  std::vector<Assessment> ours;
  for (const auto& member : family) {
    SweepOptions options;
    options.experienced = options.inexperienced = member.intermediate > 0 ? 3 : 5;
    options.intermediate = member.intermediate;
    options.sessions = 2;
    options.assess.signed_weights = member.signed_weights;
    ours.push_back(AssessSimulated(member.which, options, scratch));
    cases.push_back(AssessmentCase(ours.back(), options.assess));
  }
  const nlohmann::json expected = RunOracle(cases, "assessment");
  ASSERT_EQ(expected.size(), family.size());
  for (std::size_t c = 0; c < family.size(); ++c) {
    const Assessment& a = ours[c];
    const nlohmann::json& e = expected[c];
    const std::string name = family[c].which.scenario + " " + family[c].which.traits + " seed " +
                             std::to_string(family[c].which.seed);
    SCOPED_TRACE(name);
    for (std::size_t j = 0; j < a.agreement.size(); ++j) {
      const FeatureAgreement& g = a.agreement[j];
      ExpectSame(g.reliability, e["reliability"][j], 1e-9, g.name + " reliability");
      ExpectSame(g.weight, e["weight"][j], 1e-9, g.name + " weight");
      ExpectSame(g.auc, e["features"][j]["auc"], 1e-12, g.name + " AUC");
      ExpectSame(g.spearman_level, e["features"][j]["spearman_level"], 1e-12, g.name + " rho (levels)");
      ExpectSame(g.spearman_rating, e["features"][j]["spearman_rating"], 1e-12, g.name + " rho (ratings)");
    }
    for (std::size_t d = 0; d < a.demonstrators.size(); ++d) {
      const DemonstratorSkill& skill = a.demonstrators[d];
      ExpectSame(skill.score, e["score"][d], 1e-9, skill.demonstrator + " score");
      // Held out: the penalty chosen inside the fold, the fit, the score.
      // scikit-learn's lbfgs stops on its relative-reduction test where the
      // optimum is flat (C = 100 on nearly separable groups), some 1e-4
      // short of it; a wrong penalty, scale or leak moves the score by far
      // more.
      const double held = Number(e["held_out_score"][d]);
      ExpectSame(skill.supervised_score, e["held_out_score"][d], 1e-3 * std::max(1.0, std::abs(held)),
                 skill.demonstrator + " held-out score");
      if (e["held_out_level"][d].is_number()) {
        EXPECT_EQ(skill.level, a.levels[e["held_out_level"][d].get<int>()]) << skill.demonstrator;
      }
    }
    ExpectSame(a.auc, e["combined"]["auc"], 1e-12, "combined AUC");
    ExpectSame(a.spearman_level, e["combined"]["spearman_level"], 1e-12, "combined rho (levels)");
    ExpectSame(a.spearman_rating, e["combined"]["spearman_rating"], 1e-12, "combined rho (ratings)");
    ExpectSame(a.supervised_auc, e["supervised"]["auc"], 1e-12, "supervised AUC");
    ExpectSame(a.supervised_spearman_level, e["supervised"]["spearman_level"], 1e-12, "supervised rho (levels)");
    ExpectSame(a.accuracy, e["accuracy"], 1e-12, "accuracy");
    EXPECT_EQ(a.folds, static_cast<int>(e["lambdas"].size()));
    std::printf("%s: combined AUC %.3f, supervised (held out) %.3f, accuracy %.2f, best feature AUC %.3f\n",
                name.c_str(), a.auc, a.supervised_auc, a.accuracy,
                std::max_element(a.agreement.begin(), a.agreement.end(),
                                 [](const FeatureAgreement& l, const FeatureAgreement& r) {
                                   return !(l.auc >= r.auc);
                                 })->auc);
  }
}

}  // namespace
}  // namespace demoplan
