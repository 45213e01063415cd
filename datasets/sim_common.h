#ifndef DEMOPLAN_DATASETS_SIM_COMMON_H_
#define DEMOPLAN_DATASETS_SIM_COMMON_H_

// What the simulator's scenarios share: a random stream whose sequence is
// fixed by the standard, minimum-jerk timing, band-limited tremor, the
// sensor model and the manifest header.

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "datasets/simulator.h"

namespace demoplan::sim {

inline constexpr double kPi = 3.14159265358979323846;

// Random numbers from the raw 64-bit Mersenne Twister, whose sequence the
// C++ standard fixes; the standard distributions are implementation-defined
// and would make the datasets differ between standard libraries.
class Random {
 public:
  explicit Random(std::uint64_t seed) : engine_(seed) {}
  double Uniform() { return (engine_() >> 11) * (1.0 / 9007199254740992.0); }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  bool Chance(double p) { return Uniform() < p; }
  int Index(int n) { return std::min(n - 1, static_cast<int>(Uniform() * n)); }
  double Normal(double sd = 1.0);  // Box-Muller
  // A child stream for one demonstrator or session, so that changing the
  // number of sessions does not reshuffle the others.
  Random Child(std::uint64_t tag) { return Random(engine_() ^ (tag * 0x9E3779B97F4A7C15ULL)); }

 private:
  std::mt19937_64 engine_;
  bool has_spare_ = false;
  double spare_ = 0;
};

// Minimum-jerk progress: 0 -> 1 with zero velocity and acceleration at
// both ends (Flash & Hogan 1985).
double MinJerk(double tau);

// One session as logged, before the sensor model.
struct Log {
  std::vector<double> time_s;
  std::vector<Eigen::VectorXd> q;
};

// Sensor model: Gaussian noise (sensor_noise_rad), then the resolution
// (encoder_step_rad), both in the channels' unit; written with the decimals
// that resolve one step.
void WriteCsv(const std::string& path, const std::vector<std::string>& channels, const Log& log,
              const SimulateOptions& o, Random& rng);

// Band-limited noise (first-order low-pass of white noise) with standard
// deviation sd and time constant tau_s, one channel per column.
class Tremor {
 public:
  Tremor(int channels, double sd, double tau_s, double dt);
  Eigen::VectorXd Next(Random& rng);

 private:
  Eigen::VectorXd state_;
  double sd_, a_;
};

// The head of dataset.yaml: provenance, name, description, generator.
std::string Header(const SimulateOptions& o, const std::string& description);

// A path relative to `base`, with forward slashes.
std::string Rel(const std::string& target, const std::string& base);

}  // namespace demoplan::sim

#endif  // DEMOPLAN_DATASETS_SIM_COMMON_H_
