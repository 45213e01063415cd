#ifndef DEMOPLAN_STAGES_DENOISE_DENOISE_H_
#define DEMOPLAN_STAGES_DENOISE_DENOISE_H_

#include <string>

#include <Eigen/Core>

#include "common/params.h"
#include "common/reporter.h"
#include "schemas/trajectories.h"

namespace demoplan {

constexpr int kDenoiseStageVersion = 1;

// The steps run in this order, each on every session: glitch rejection,
// idle trimming, resampling, smoothing, duplicate removal.
struct DenoiseOptions {
  // Hampel filter: a sample further than hampel_sigmas robust standard
  // deviations (1.4826 MAD) and further than hampel_min_deviation from the
  // median of its +-hampel_window samples is replaced by that median, per
  // channel. The floor keeps encoder steps in slow, quantised motion (where
  // the MAD is 0) from counting as glitches.
  bool hampel = true;
  int hampel_window = 10;
  double hampel_sigmas = 3.0;
  double hampel_min_deviation = 0.005;

  // An idle head (tail) - speed below idle_speed for longer than
  // idle_duration_s - is shortened to idle_duration_s. Speed: norm of the
  // channel velocity (channel units per second) over idle_speed_span_s.
  bool trim_idle = true;
  double idle_speed = 0.02;
  double idle_duration_s = 0.5;
  double idle_speed_span_s = 0.1;

  // Uniform rate after resampling (Hz); 0 keeps the logged times. When
  // downsampling, each new sample is the mean of the logged samples within
  // half a period of it (anti-aliasing); otherwise linear interpolation.
  double resample_hz = 25.0;
  // The most samples one session may have after resampling; more is
  // refused before anything is allocated (smoothing 10^6 samples takes
  // seconds, 5x10^6 minutes).
  int max_samples = 1000000;

  // "none", "whittaker" (Whittaker-Eilers penalised least squares:
  // (I + lambda D'D) z = y with D the order-th difference matrix) or
  // "savgol" (Savitzky-Golay, window samples, polynomial order).
  std::string smoother = "whittaker";
  double whittaker_lambda = 50.0;
  int whittaker_order = 2;
  int savgol_window = 9;
  int savgol_order = 3;

  // Drop a sample whose every channel is within duplicate_tol of the
  // previous kept sample.
  bool drop_duplicates = true;
  double duplicate_tol = 1e-9;

  bool Check(std::string* error) const;
};

const ParamTable<DenoiseOptions>& DenoiseParams();

// The denoise stage: every step on every session, the counts in
// `processing` and a one-line `summary`.
Trajectories Denoise(const Trajectories& input, const DenoiseOptions& options, Reporter& reporter);

// The steps, each on one session's samples (rows of q, times in time_s),
// each returning what it changed.
int HampelFilter(Eigen::MatrixXd& q, int half_window, double sigmas, double min_deviation);  // samples changed
struct IdleTrim {
  int head = 0;  // samples removed at the start
  int tail = 0;  // samples removed at the end
};
IdleTrim TrimIdle(Eigen::VectorXd& time_s, Eigen::MatrixXd& q, double idle_speed,
                  double idle_duration_s, double speed_span_s);
void Resample(Eigen::VectorXd& time_s, Eigen::MatrixXd& q, double rate_hz);
// How many samples Resample makes.
long long ResampledCount(const Eigen::VectorXd& time_s, double rate_hz);
int DropDuplicates(Eigen::VectorXd& time_s, Eigen::MatrixXd& q, double tolerance);

// Whittaker-Eilers smoothing of every column of y, solved with CHOLMOD.
Eigen::MatrixXd WhittakerSmooth(const Eigen::MatrixXd& y, double lambda, int order);
// Savitzky-Golay smoothing of every column of y; the first and last
// window/2 samples take the polynomial fitted to the first (last) window.
// A session shorter than the window uses the largest odd window that fits
// (no smoothing when that is not above the order).
Eigen::MatrixXd SavitzkyGolaySmooth(const Eigen::MatrixXd& y, int window, int order);

}  // namespace demoplan

#endif  // DEMOPLAN_STAGES_DENOISE_DENOISE_H_
