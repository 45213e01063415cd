#include "stages/denoise/denoise.h"

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Dense>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "common/error.h"

namespace demoplan {
namespace {

const char* const kJointNames[] = {"j1", "j2", "j3", "j4", "j5", "j6", "j7"};

constexpr double kPi = 3.14159265358979323846;

// A smooth 7-DOF reach: what the denoised log should look like.
Eigen::RowVectorXd TrueSignal(double t_s) {
  Eigen::RowVectorXd q(7);
  for (int c = 0; c < 7; ++c) q(c) = 0.5 * std::sin(2 * kPi * 0.25 * t_s + c) + 0.05 * c * t_s;
  return q;
}

Session Logged(double duration_s, double rate_hz, double noise_sd, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0, noise_sd);
  const int n = static_cast<int>(duration_s * rate_hz) + 1;
  Session s;
  s.id = "s" + std::to_string(seed);
  s.time_s.resize(n);
  s.q.resize(n, 7);
  for (int i = 0; i < n; ++i) {
    s.time_s(i) = i / rate_hz;
    s.q.row(i) = TrueSignal(s.time_s(i));
    for (int c = 0; c < 7; ++c) s.q(i, c) += noise(rng);
  }
  return s;
}

Trajectories OneSession(Session s) {
  Trajectories t;
  for (int c = 0; c < 7; ++c) {
    t.channel_names.push_back(kJointNames[c]);
    t.channel_units.push_back("rad");
  }
  t.sessions.push_back(std::move(s));
  return t;
}

double RmsError(const Session& s) {
  double sum = 0;
  for (int i = 0; i < s.q.rows(); ++i) sum += (s.q.row(i) - TrueSignal(s.time_s(i))).squaredNorm();
  return std::sqrt(sum / (s.q.rows() * 7.0));
}

class KnownSignal : public ::testing::TestWithParam<std::string> {};

// Noise of 0.01 rad at 500 Hz: after resampling to 30 Hz and smoothing the
// RMS error against the true signal is below 0.003 rad (less than a third
// of the noise).
TEST_P(KnownSignal, IsRecoveredWithinTolerance) {
  const Trajectories raw = OneSession(Logged(8.0, 500.0, 0.01, 1));
  DenoiseOptions o;
  o.smoother = GetParam();
  o.resample_hz = 30;
  o.trim_idle = false;
  const Trajectories out = Denoise(raw, o, SilentReporter());
  ASSERT_EQ(out.sessions.size(), 1u);
  const Session& s = out.sessions[0];
  EXPECT_EQ(s.q.rows(), 8 * 30 + 1);
  EXPECT_NEAR(RmsError(raw.sessions[0]), 0.01, 0.001);
  EXPECT_LT(RmsError(s), 0.003) << o.smoother;
}

INSTANTIATE_TEST_SUITE_P(Denoise, KnownSignal, ::testing::Values("whittaker", "savgol"));

TEST(Denoise, GlitchesAreReplacedByTheLocalMedian) {
  Session s = Logged(4.0, 100.0, 0.001, 2);
  const std::vector<int> spikes{17, 50, 123, 200, 333};
  for (int i : spikes) s.q(i, i % 7) += (i % 2 ? 0.4 : -0.3);
  const int replaced = HampelFilter(s.q, 5, 3.0, 0.005);
  EXPECT_EQ(replaced, static_cast<int>(spikes.size()));
  for (int i : spikes) EXPECT_NEAR(s.q(i, i % 7), TrueSignal(s.time_s(i))(i % 7), 0.02);
}

// 3 s at rest, 4 s of motion, 2 s at rest, logged at 100 Hz with encoder
// noise: both rests are shortened to idle_duration_s (0.5 s), within the
// speed span's half plus one sample.
TEST(Denoise, IdleHeadAndTailAreTrimmedToTheThreshold) {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0, 1e-5);
  const double rate = 100;
  const int n = 9 * 100 + 1;
  Eigen::VectorXd t(n);
  Eigen::MatrixXd q(n, 7);
  for (int i = 0; i < n; ++i) {
    t(i) = i / rate;
    const double u = std::clamp((t(i) - 3.0) / 4.0, 0.0, 1.0);
    for (int c = 0; c < 7; ++c) q(i, c) = 0.8 * (1 - std::cos(kPi * u)) / 2 * (c + 1) / 7.0 + noise(rng);
  }
  const double span = 0.1, threshold = 0.5;
  const IdleTrim trim = TrimIdle(t, q, 0.02, threshold, span);
  EXPECT_GT(trim.head, 0);
  EXPECT_GT(trim.tail, 0);
  const double tolerance = span / 2 + 1 / rate + 0.05;  // onset under the speed threshold
  EXPECT_NEAR(3.0 - t(0), threshold, tolerance);
  EXPECT_NEAR(t(t.size() - 1) - 7.0, threshold, tolerance);
  // A second pass finds nothing longer than the threshold.
  const IdleTrim again = TrimIdle(t, q, 0.02, threshold, span);
  EXPECT_EQ(again.head + again.tail, 0);
}

TEST(Denoise, ShortRestsAreKept) {
  Session s = Logged(5.0, 100.0, 0.0, 4);
  const auto n = s.q.rows();
  const IdleTrim trim = TrimIdle(s.time_s, s.q, 0.02, 0.5, 0.1);
  EXPECT_EQ(trim.head + trim.tail, 0);
  EXPECT_EQ(s.q.rows(), n);
}

TEST(Denoise, NoDuplicatesRemain) {
  // Stationary logging at 500 Hz: every sample repeated a few times.
  Session logged = Logged(3.0, 100.0, 0.0, 5);
  Session s;
  s.id = "dup";
  std::mt19937 rng(5);
  std::uniform_int_distribution<int> repeats(1, 6);
  std::vector<int> counts;
  int total = 0, expected_duplicates = 0;
  for (int i = 0; i < logged.q.rows(); ++i) {
    counts.push_back(repeats(rng));
    total += counts.back();
    expected_duplicates += counts.back() - 1;
  }
  s.time_s.resize(total);
  s.q.resize(total, 7);
  for (int i = 0, row = 0; i < logged.q.rows(); ++i) {
    for (int r = 0; r < counts[i]; ++r, ++row) {
      s.time_s(row) = row / 500.0;
      s.q.row(row) = logged.q.row(i);
    }
  }
  DenoiseOptions o;
  o.resample_hz = 0;
  o.smoother = "none";
  o.trim_idle = false;
  o.hampel = false;
  const Trajectories out = Denoise(OneSession(s), o, SilentReporter());
  const Session& d = out.sessions[0];
  EXPECT_EQ(out.processing["duplicates"], expected_duplicates);
  EXPECT_EQ(d.q.rows(), logged.q.rows());
  for (int i = 1; i < d.q.rows(); ++i) {
    EXPECT_GT((d.q.row(i) - d.q.row(i - 1)).cwiseAbs().maxCoeff(), o.duplicate_tol) << "row " << i;
    EXPECT_GT(d.time_s(i), d.time_s(i - 1));
  }
  // And with every step at its default.
  const Trajectories full = Denoise(OneSession(s), DenoiseOptions{}, SilentReporter());
  const Session& f = full.sessions[0];
  for (int i = 1; i < f.q.rows(); ++i) {
    EXPECT_GT((f.q.row(i) - f.q.row(i - 1)).cwiseAbs().maxCoeff(), 1e-9) << "row " << i;
  }
}

// The Whittaker-Eilers result solves (I + lambda D'D) z = y, with D built
// here as a dense difference matrix.
TEST(Denoise, WhittakerResultSatisfiesItsNormalEquations) {
  std::mt19937 rng(6);
  std::normal_distribution<double> g(0, 1);
  const int n = 150;
  Eigen::MatrixXd y(n, 3);
  for (int i = 0; i < n; ++i) {
    for (int c = 0; c < 3; ++c) y(i, c) = std::sin(i * 0.05 * (c + 1)) + 0.1 * g(rng);
  }
  for (int order : {1, 2, 3}) {
    for (double lambda : {0.5, 37.0, 1e4}) {
      const Eigen::MatrixXd z = WhittakerSmooth(y, lambda, order);
      Eigen::MatrixXd d = Eigen::MatrixXd::Identity(n, n);
      for (int k = 0; k < order; ++k) {
        Eigen::MatrixXd next(d.rows() - 1, n);
        for (int r = 0; r + 1 < d.rows(); ++r) next.row(r) = d.row(r + 1) - d.row(r);
        d = next;
      }
      const Eigen::MatrixXd a = Eigen::MatrixXd::Identity(n, n) + lambda * d.transpose() * d;
      const double residual = (a * z - y).cwiseAbs().maxCoeff();
      EXPECT_LT(residual, 1e-9 * std::max(1.0, lambda)) << "order " << order << " lambda " << lambda;
    }
  }
}

TEST(Denoise, SavitzkyGolayReproducesPolynomialsUpToItsOrder) {
  const int n = 40;
  Eigen::MatrixXd y(n, 2);
  for (int i = 0; i < n; ++i) {
    const double x = i * 0.1;
    y(i, 0) = 1 - 2 * x + 0.5 * x * x * x;
    y(i, 1) = 3 * x * x;
  }
  const Eigen::MatrixXd z = SavitzkyGolaySmooth(y, 9, 3);
  EXPECT_LT((z - y).cwiseAbs().maxCoeff(), 1e-9);
  // A short session uses the largest window that fits.
  const Eigen::MatrixXd short_z = SavitzkyGolaySmooth(y.topRows(6), 9, 3);
  EXPECT_LT((short_z - y.topRows(6)).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Denoise, ResamplingGivesAUniformRateAndKeepsLinesStraight) {
  Eigen::VectorXd t(5);
  t << 0.0, 0.013, 0.2, 0.21, 0.5;
  Eigen::MatrixXd q(5, 1);
  for (int i = 0; i < 5; ++i) q(i, 0) = 2 * t(i) + 1;
  Resample(t, q, 20.0);
  ASSERT_EQ(t.size(), 11);
  for (int k = 0; k < t.size(); ++k) {
    EXPECT_NEAR(t(k), k / 20.0, 1e-12);
    EXPECT_NEAR(q(k, 0), 2 * t(k) + 1, 0.02) << k;  // exact where interpolated, near where averaged
  }
}

TEST(Denoise, SummaryAndProcessingSayWhatChanged) {
  Session s = Logged(6.0, 500.0, 0.002, 7);
  // A 2-second rest before the motion.
  const int rest = 1000;
  Eigen::MatrixXd q(s.q.rows() + rest, 7);
  Eigen::VectorXd t(s.q.rows() + rest);
  for (int i = 0; i < rest; ++i) {
    q.row(i) = s.q.row(0);
    t(i) = i / 500.0;
  }
  q.bottomRows(s.q.rows()) = s.q;
  t.tail(s.q.rows()) = s.time_s.array() + rest / 500.0;
  s.q = q;
  s.time_s = t;
  const Trajectories out = Denoise(OneSession(s), DenoiseOptions{}, SilentReporter());
  EXPECT_EQ(out.processing["samples_in"], s.q.rows());
  EXPECT_EQ(out.processing["samples_out"], out.sessions[0].q.rows());
  EXPECT_GT(out.processing["idle_samples"].get<int>(), 600);
  EXPECT_NE(out.summary.find("samples at 25 Hz from 4,001 logged"), std::string::npos) << out.summary;
  EXPECT_NE(out.summary.find("idle"), std::string::npos);
  EXPECT_NE(out.summary.find("duplicates"), std::string::npos);
  EXPECT_EQ(out.processing["sessions"].size(), 1u);
  // Round trip through the artifact keeps the record.
  const Trajectories back = Trajectories::FromArtifact(out.ToArtifact());
  EXPECT_EQ(back.processing, out.processing);
  EXPECT_EQ(back.summary, out.summary);
}

TEST(Denoise, OptionsCheckNamesTheParameter) {
  DenoiseOptions o;
  std::string error;
  EXPECT_TRUE(o.Check(&error));
  o.savgol_window = 8;
  EXPECT_FALSE(o.Check(&error));
  EXPECT_NE(error.find("denoise.savgol_window"), std::string::npos);
  o = DenoiseOptions{};
  o.smoother = "kalman";
  EXPECT_FALSE(o.Check(&error));
  EXPECT_NE(error.find("denoise.smoother"), std::string::npos);
  EXPECT_THROW(Denoise(OneSession(Logged(1, 100, 0, 8)), o, SilentReporter()), InputError);
}

TEST(Denoise, ManySessionsGiveWhatEachGivesAlone) {
  // More sessions than one batch, with rests, glitches and duplicates, so
  // that every count is summed over sessions denoised side by side.
  Trajectories many = OneSession(Logged(2.0, 200.0, 0.003, 100));
  many.sessions.clear();
  for (unsigned seed = 0; seed < 150; ++seed) {
    Session s = Logged(1.0 + 0.02 * seed, 200.0, 0.003, 100 + seed);
    const Eigen::Index rest = 40 + seed % 50;
    Eigen::MatrixXd q(s.q.rows() + rest, 7);
    Eigen::VectorXd t(s.q.rows() + rest);
    for (Eigen::Index i = 0; i < rest; ++i) {
      q.row(i) = s.q.row(0);
      t(i) = i / 200.0;
    }
    q.bottomRows(s.q.rows()) = s.q;
    t.tail(s.q.rows()) = s.time_s.array() + rest / 200.0;
    q(rest + 10 + seed % 7, seed % 7) += 1.0;  // a glitch
    s.q = q;
    s.time_s = t;
    many.sessions.push_back(std::move(s));
  }
  const Trajectories out = Denoise(many, DenoiseOptions{}, SilentReporter());
  ASSERT_EQ(out.sessions.size(), many.sessions.size());
  long samples_in = 0, samples_out = 0, glitches = 0, idle = 0;
  for (std::size_t i = 0; i < many.sessions.size(); ++i) {
    const Trajectories alone = Denoise(OneSession(many.sessions[i]), DenoiseOptions{}, SilentReporter());
    EXPECT_EQ(out.sessions[i].q, alone.sessions[0].q) << "session " << i;
    EXPECT_EQ(out.sessions[i].time_s, alone.sessions[0].time_s) << "session " << i;
    EXPECT_EQ(out.processing["sessions"][i], alone.processing["sessions"][0]) << "session " << i;
    samples_in += alone.processing["samples_in"].get<long>();
    samples_out += alone.processing["samples_out"].get<long>();
    glitches += alone.processing["glitch_samples"].get<long>();
    idle += alone.processing["idle_samples"].get<long>();
  }
  EXPECT_EQ(out.processing["samples_in"].get<long>(), samples_in);
  EXPECT_EQ(out.processing["samples_out"].get<long>(), samples_out);
  EXPECT_EQ(out.processing["glitch_samples"].get<long>(), glitches);
  EXPECT_EQ(out.processing["idle_samples"].get<long>(), idle);
  EXPECT_GE(glitches, 150);

  // Of several sessions that cannot be resampled, the first is named.
  Trajectories bad = many;
  for (const int i : {97, 5, 130}) {
    Eigen::VectorXd& t = bad.sessions[i].time_s;
    t.tail(t.size() / 2).array() += 1e9;  // a gap in the middle of the motion
  }
  EXPECT_THAT([&] { Denoise(bad, DenoiseOptions{}, SilentReporter()); },
              ::testing::ThrowsMessage<InputError>(::testing::HasSubstr("session " + many.sessions[5].id)));
}

}  // namespace
}  // namespace demoplan
