#include "stages/assess/features.h"

#include <algorithm>
#include <cmath>
#include <random>

#include <gtest/gtest.h>

namespace demoplan {
namespace {

Trajectories Channels(const std::vector<std::string>& names, const std::vector<std::string>& units) {
  Trajectories t;
  t.channel_names = names;
  t.channel_units = units;
  t.lower = t.upper = t.velocity_limit = Eigen::VectorXd::Constant(names.size(), std::nan(""));
  return t;
}

TEST(ChannelGroups, JointsToolTipsAndTheRest) {
  const auto joints = ChannelGroups(Channels({"j1", "j2", "j3"}, {"rad", "rad", "deg"}));
  ASSERT_EQ(joints.size(), 1u);
  EXPECT_EQ(joints[0].name, "joints");
  EXPECT_EQ(joints[0].channels, (std::vector<int>{0, 1, 2}));
  EXPECT_NE(joints[0].unit.find("mixed"), std::string::npos);  // deg and rad in one group is named

  const auto tips = ChannelGroups(
      Channels({"left_x", "left_y", "left_z", "right.x", "right.y", "right.z", "grip"}, {"m", "m", "m", "mm", "mm", "mm", ""}));
  ASSERT_EQ(tips.size(), 3u);
  EXPECT_EQ(tips[0].name, "left");
  EXPECT_EQ(tips[0].unit, "m");
  EXPECT_EQ(tips[1].name, "right");
  EXPECT_DOUBLE_EQ(tips[1].to_unit, 0.001);  // mm -> m
  EXPECT_EQ(tips[1].channels, (std::vector<int>{3, 4, 5}));
  EXPECT_EQ(tips[2].name, "channels");

  // A lone "_x" is no position; channels with joint limits are joints.
  Trajectories t = Channels({"slider_x", "a"}, {"m", ""});
  t.lower[1] = -1;
  t.upper[1] = 1;
  const auto mixed = ChannelGroups(t);
  ASSERT_EQ(mixed.size(), 2u);
  EXPECT_EQ(mixed[0].name, "channels [m]");
  EXPECT_EQ(mixed[1].name, "joints");
}

// Minimum-jerk progress 0 -> 1.
double MinJerk(double tau) { return tau * tau * tau * (10 - 15 * tau + 6 * tau * tau); }

// A session at 25 Hz, two channels in rad: 1 s still, a minimum-jerk stroke
// of 1 along a over 2 s, 0.6 s still, a stroke of 0.5 along b over 1 s,
// 1 s still. Both strokes peak at 1.875 * 0.5 = 0.9375 rad/s.
Session TwoStrokes() {
  Session s;
  const double dt = 0.04;
  const int n = static_cast<int>(std::lround(5.6 / dt)) + 1;
  s.id = "two-strokes";
  s.time_s.resize(n);
  s.q.resize(n, 2);
  for (int i = 0; i < n; ++i) {
    const double t = i * dt;
    s.time_s[i] = t;
    s.q(i, 0) = MinJerk(std::clamp((t - 1.0) / 2.0, 0.0, 1.0));
    s.q(i, 1) = 0.5 * MinJerk(std::clamp((t - 3.6) / 1.0, 0.0, 1.0));
  }
  return s;
}

TEST(MeasureSession, TaskTimeIdleTimeAndPathLengthOfAKnownMotion) {
  const Session s = TwoStrokes();
  const auto groups = ChannelGroups(Channels({"a", "b"}, {"rad", "rad"}));
  KinematicsOptions options;
  options.idle_fraction = 0.1;
  options.idle_min_s = 0.2;
  const double reference = 0.9375;
  const SessionKinematics k = MeasureSession(s, groups, {reference}, options);
  // A stroke is idle while 30 tau^2 (1 - tau)^2 / 1.875 < 0.1 of its peak:
  // tau < tau0 and tau > 1 - tau0.
  const double tau0 = 0.5 - std::sqrt(0.25 - std::sqrt(0.1 * 1.875 / 30));
  const double begin = 1.0 + 2.0 * tau0, end = 4.6 - 1.0 * tau0;
  EXPECT_NEAR(k.task_time_s, end - begin, 0.09);  // within about two samples
  EXPECT_EQ(k.pauses, 1);
  EXPECT_NEAR(k.idle_time_s, (3.6 + tau0) - (3.0 - 2.0 * tau0), 0.09);
  ASSERT_EQ(k.path_length.size(), 1u);
  // 1 along a and 0.5 along b, less the little of each stroke outside the span.
  EXPECT_NEAR(k.path_length[0], 1.5, 2 * MinJerk(tau0) + 0.01);
  EXPECT_EQ(k.submovements, 2);
  EXPECT_TRUE(std::isfinite(k.sparc));
  EXPECT_LT(k.sparc, 0.0);
}

TEST(MeasureSession, AMotionlessSessionHasNoActiveTime) {
  Session s;
  s.time_s = Eigen::VectorXd::LinSpaced(50, 0, 2);
  s.q = Eigen::MatrixXd::Zero(50, 2);
  const auto groups = ChannelGroups(Channels({"a", "b"}, {"rad", "rad"}));
  const SessionKinematics k = MeasureSession(s, groups, {0.5}, KinematicsOptions{});
  EXPECT_EQ(k.task_time_s, 0.0);
  EXPECT_EQ(k.submovements, 0);
  EXPECT_TRUE(std::isnan(k.sparc));
}

// The velocity of a minimum-jerk reach of amplitude a over t seconds, n samples.
Eigen::MatrixXd MinJerkVelocity(double a, double t, int n) {
  Eigen::MatrixXd v(n, 1);
  for (int i = 0; i < n; ++i) {
    const double tau = static_cast<double>(i) / (n - 1);
    v(i, 0) = a / t * 30 * tau * tau * (1 - tau) * (1 - tau);
  }
  return v;
}

TEST(LogDimensionlessJerk, MinimumJerkReachHasItsClosedFormAndNoUnits) {
  // Velocity-based dimensionless jerk of a minimum-jerk reach:
  // T^3 / v_peak^2 * integral (d2v/dt2)^2 dt = 720 / 1.875^2 = 204.8.
  const double expected = -std::log(720.0 / (1.875 * 1.875));
  const int n = 4001;
  EXPECT_NEAR(LogDimensionlessJerk(MinJerkVelocity(1.0, 1.0, n), 1.0 / (n - 1)), expected, 1e-3);
  // Dimensionless: the amplitude and the duration do not change it.
  EXPECT_NEAR(LogDimensionlessJerk(MinJerkVelocity(0.02, 3.0, n), 3.0 / (n - 1)), expected, 1e-3);
  // A jittery reach is less smooth.
  Eigen::MatrixXd jittery = MinJerkVelocity(1.0, 1.0, n);
  for (int i = 0; i < n; ++i) jittery(i, 0) += 0.01 * std::sin(200.0 * i / n);
  EXPECT_LT(LogDimensionlessJerk(jittery, 1.0 / (n - 1)), expected - 0.5);
}

TEST(Sparc, SmootherProfilesScoreNearerZero) {
  const int n = 100;
  const Eigen::VectorXd one = MinJerkVelocity(1.0, 2.0, n).col(0);
  Eigen::VectorXd two(n);
  for (int i = 0; i < n; ++i) two[i] = one[(2 * i) % n];  // two sub-movements
  const double fs = 50.0;
  EXPECT_GT(Sparc(one, fs, 10, 0.05, 4), Sparc(two, fs, 10, 0.05, 4));
  // Independent of the amplitude (the spectrum is normalised).
  EXPECT_NEAR(Sparc(one, fs, 10, 0.05, 4), Sparc(Eigen::VectorXd(3.0 * one), fs, 10, 0.05, 4), 1e-12);
  EXPECT_TRUE(std::isnan(Sparc(Eigen::VectorXd::Zero(n), fs, 10, 0.05, 4)));
}

TEST(TremorLevel, FollowsTheNoiseAndNotTheSlowMotion) {
  // A slow reach logged at 100 Hz, clean, with white noise, and with three
  // times that noise.
  std::mt19937 rng(7);
  std::normal_distribution<double> normal(0.0, 1.0);
  Session clean;
  const int n = 400;
  clean.time_s = Eigen::VectorXd::LinSpaced(n, 0, (n - 1) * 0.01);
  clean.q.resize(n, 1);
  Eigen::MatrixXd noise(n, 1);
  for (int i = 0; i < n; ++i) {
    const double tau = static_cast<double>(i) / (n - 1);
    clean.q(i, 0) = 100 * tau * tau * tau * (10 - 15 * tau + 6 * tau * tau);
    noise(i, 0) = normal(rng);
  }
  Session noisy = clean, noisier = clean;
  noisy.q += noise;
  noisier.q += 3 * noise;
  const auto groups = ChannelGroups(Channels({"a"}, {"rad"}));
  // No slow samples required: a speed limit above every speed.
  const double quiet = TremorLevel(clean, clean, 0, n - 1, groups[0], 1e9, 0.1);
  const double level1 = TremorLevel(noisy, clean, 0, n - 1, groups[0], 1e9, 0.1);
  const double level3 = TremorLevel(noisier, clean, 0, n - 1, groups[0], 1e9, 0.1);
  EXPECT_LT(quiet, 1e-6 * level1);  // the trend follows the reach
  EXPECT_NEAR(level3 / level1, 3.0, 1e-6);
  // White noise of unit deviation: most of it is faster than the trend.
  EXPECT_GT(level1, 0.4);
  EXPECT_LT(level1, 1.2);
  // Only the slow samples: the reach's middle is left out, and with it any
  // noise there.
  Session burst = clean;
  for (int i = 80; i < 320; ++i) burst.q(i, 0) += 10 * noise(i, 0);
  const double peak_speed = 100 * 1.875 / ((n - 1) * 0.01);
  EXPECT_GT(TremorLevel(burst, clean, 0, n - 1, groups[0], 1e9, 0.1), 1.0);
  EXPECT_LT(TremorLevel(burst, clean, 0, n - 1, groups[0], 0.2 * peak_speed, 0.1), 1e-6);
}

TEST(ProminentPeaks, PlateausAndShoulders) {
  Eigen::VectorXd x(11);
  x << 0, 2, 2, 2, 1, 1.5, 1, 3, 0, 0.2, 0;
  // Plateau 1..3 peaks at its middle (2); the shoulder at 5 rises 0.5; the
  // peak at 7 rises 3; the bump at 9 0.2.
  EXPECT_EQ(ProminentPeaks(x, 0.4, 0.0), (std::vector<int>{2, 5, 7}));
  EXPECT_EQ(ProminentPeaks(x, 0.6, 0.0), (std::vector<int>{2, 7}));
  EXPECT_EQ(ProminentPeaks(x, 0.1, 2.5), (std::vector<int>{7}));
}

TEST(MedianPath, IsCoordinateWiseAndRmsDistanceIsItsScale) {
  Eigen::MatrixXd a(2, 2), b(2, 2), c(2, 2);
  a << 0, 0, 1, 1;
  b << 2, 0, 1, 3;
  c << 1, 5, 1, 2;
  const Eigen::MatrixXd m = MedianPath({&a, &b, &c});
  EXPECT_EQ(m(0, 0), 1);
  EXPECT_EQ(m(0, 1), 0);
  EXPECT_EQ(m(1, 1), 2);
  EXPECT_NEAR(RmsDistance(a, b), std::sqrt((4 + 4) / 2.0), 1e-12);
}

}  // namespace
}  // namespace demoplan
