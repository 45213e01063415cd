#ifndef DEMOPLAN_TESTING_RECORDED_H_
#define DEMOPLAN_TESTING_RECORDED_H_

// Demonstrations that look like recorded ones, for tests that must not rely
// on random points: smooth motions between configurations that sessions
// (and single sessions) return to, holds at the same postures, sessions
// recorded twice, and pen strokes written over one another.

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "schemas/trajectories.h"

namespace demoplan::testing {

// Minimum-jerk blend from 0 to 1.
inline double MinimumJerk(double u) {
  u = std::clamp(u, 0.0, 1.0);
  return u * u * u * (10 - 15 * u + 6 * u * u);
}

inline Trajectories EmptyTrajectories(int channels, const std::string& unit) {
  Trajectories t;
  for (int c = 0; c < channels; ++c) {
    t.channel_names.push_back("q" + std::to_string(c + 1));
    t.channel_units.push_back(unit);
  }
  return t;
}

inline Session MakeSession(const std::string& id, const std::vector<Eigen::VectorXd>& samples,
                           double rate_hz) {
  Session s;
  s.id = id;
  s.demonstrator = "d" + id;
  s.time_s.resize(static_cast<Eigen::Index>(samples.size()));
  s.q.resize(static_cast<Eigen::Index>(samples.size()), samples.empty() ? 0 : samples[0].size());
  for (std::size_t i = 0; i < samples.size(); ++i) {
    s.time_s(static_cast<Eigen::Index>(i)) = static_cast<double>(i) / rate_hz;
    s.q.row(static_cast<Eigen::Index>(i)) = samples[i].transpose();
  }
  return s;
}

// 7-joint sessions at 25 Hz that move between a few key configurations in
// varying orders, going back to ones already visited, holding still at them
// for a while (exactly still when `exact_holds`, else with a little smooth
// tremor), each at its own speed. The last session repeats the first one
// sample for sample, as a session logged twice would.
inline Trajectories RevisitingSessions(int sessions, unsigned seed, bool exact_holds = true) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  const int channels = 7, keys = 4;
  std::vector<Eigen::VectorXd> key(keys);
  for (auto& k : key) {
    k.resize(channels);
    for (int c = 0; c < channels; ++c) k[c] = 1.2 * u(rng);
  }
  Trajectories t = EmptyTrajectories(channels, "rad");
  for (int s = 0; s < sessions; ++s) {
    if (s == sessions - 1 && sessions > 1) {
      Session copy = t.sessions.front();
      copy.id = "s" + std::to_string(s);
      t.sessions.push_back(std::move(copy));
      break;
    }
    // A route through the keys that comes back to where it has been.
    std::vector<int> route{static_cast<int>(rng() % keys)};
    const int legs = 3 + static_cast<int>(rng() % 4);
    for (int l = 0; l < legs; ++l) {
      int next = static_cast<int>(rng() % keys);
      if (next == route.back()) next = (next + 1) % keys;
      route.push_back(next);
    }
    const double speed = 0.7 + 0.3 * (u(rng) + 1);  // legs of 0.7 .. 1.3 s scaled
    std::vector<Eigen::VectorXd> samples;
    Eigen::VectorXd offset(channels);
    for (int c = 0; c < channels; ++c) offset[c] = 0.01 * u(rng);
    double phase = u(rng) * 3;
    auto tremor = [&](double time) {
      Eigen::VectorXd v(channels);
      for (int c = 0; c < channels; ++c) v[c] = exact_holds ? 0.0 : 2e-3 * std::sin(5 * time + c + phase);
      return v;
    };
    double time = 0;
    for (std::size_t l = 0; l + 1 < route.size(); ++l) {
      const int hold = static_cast<int>(rng() % 30);
      for (int h = 0; h < hold; ++h, time += 0.04) samples.push_back(key[route[l]] + tremor(time));
      const int steps = static_cast<int>(25 * speed * (0.8 + 0.2 * (u(rng) + 1)));
      const Eigen::VectorXd bend = 0.15 * Eigen::VectorXd::NullaryExpr(channels, [&] { return u(rng); });
      for (int k = 0; k < steps; ++k, time += 0.04) {
        const double a = MinimumJerk(static_cast<double>(k) / steps);
        samples.push_back((1 - a) * key[route[l]] + a * key[route[l + 1]] +
                          std::sin(M_PI * a) * (bend + offset) + tremor(time));
      }
    }
    const int hold = 5 + static_cast<int>(rng() % 20);
    for (int h = 0; h < hold; ++h, time += 0.04) samples.push_back(key[route.back()] + tremor(time));
    t.sessions.push_back(MakeSession("s" + std::to_string(s), samples, 25.0));
  }
  return t;
}

// Pen-tip strokes (x, y in mm, and pen pressure) at 50 Hz: each session
// writes a few letters from {l, e, o} in a fixed box, one over another, as
// on a tablet that takes one character at a time; the same letter comes
// back within a session and across sessions, by writers of different size,
// slant and speed.
inline Trajectories StrokeSessions(int sessions, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  Trajectories t = EmptyTrajectories(3, "mm");
  t.channel_names = {"x", "y", "pressure"};
  t.channel_units = {"mm", "mm", "1"};
  const char* const words[] = {"lel", "eol", "oleo", "leo", "ool"};
  for (int s = 0; s < sessions; ++s) {
    const std::string word = words[rng() % 5];
    const double size = 8 + 2 * u(rng), slant = 0.25 * u(rng), speed = 1 + 0.3 * u(rng);
    std::vector<Eigen::VectorXd> samples;
    for (char letter : word) {
      const int steps = static_cast<int>(50 * speed * (letter == 'e' ? 0.8 : 1.0));
      for (int k = 0; k < steps; ++k) {
        const double a = 2 * M_PI * MinimumJerk(static_cast<double>(k) / steps);
        double x = 0, y = 0;
        if (letter == 'o') {
          x = std::sin(a) * 0.5;
          y = 0.5 - 0.5 * std::cos(a);
        } else if (letter == 'l') {
          x = 0.3 * std::sin(a);
          y = 1.5 * (1 - std::cos(a)) / 2;
        } else {
          x = 0.45 * std::sin(a + 0.6);
          y = 0.35 * (1 - std::cos(a)) + 0.1 * a / (2 * M_PI);
        }
        Eigen::VectorXd p(3);
        p << size * (x + slant * y), size * y, 0.6 + 0.3 * std::sin(a / 2);
        samples.push_back(p);
      }
    }
    t.sessions.push_back(MakeSession("w" + std::to_string(s), samples, 50.0));
  }
  return t;
}

}  // namespace demoplan::testing

#endif  // DEMOPLAN_TESTING_RECORDED_H_
