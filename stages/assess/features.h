#ifndef DEMOPLAN_STAGES_ASSESS_FEATURES_H_
#define DEMOPLAN_STAGES_ASSESS_FEATURES_H_

// The kinematic skill measures of the motion-analysis literature, each on
// one denoised session: task and idle time, path length per channel group,
// smoothness (SPARC, log dimensionless jerk), sub-movements, and the
// time-normalised path the consistency measures compare.

#include <string>
#include <vector>

#include <Eigen/Core>

#include "schemas/trajectories.h"

namespace demoplan {

// Channels whose path is measured together: the joints of an arm, or the
// x, y, z of one tool tip ("left_x", "left_y", "left_z" form group "left").
struct ChannelGroup {
  std::string name;
  std::string unit;           // of path lengths and speeds
  std::vector<int> channels;  // indices into the trajectories' channels
  double to_unit = 1.0;       // channel value * to_unit is in `unit` (deg -> rad, mm -> m)
};

// Channels named <stem><sep><x|y|z> (sep one of _ . / -) with a length unit
// (or none) form one position group per stem, when a stem has at least two;
// channels in rad or deg, or with joint limits, form "joints"; the rest form
// one group per unit ("channels" when unitless). Groups are in order of
// their first channel.
std::vector<ChannelGroup> ChannelGroups(const Trajectories& trajectories);

// Speed of a group's point at every sample: |dq/dt| in the group's units
// per second, central differences (one-sided at the ends).
Eigen::VectorXd GroupSpeed(const Eigen::VectorXd& time_s, const Eigen::MatrixXd& q,
                           const ChannelGroup& group);

// A session's speed scale per group: the 95th percentile of its speed.
// The dataset's reference speed is the median of these over its sessions.
double SpeedScale(const Eigen::VectorXd& speed);

struct KinematicsOptions {
  // A sample is idle when every group moves slower than idle_fraction times
  // its reference speed. A pause is a run of idle samples inside the active
  // span lasting at least idle_min_s.
  double idle_fraction = 0.05;
  double idle_min_s = 0.2;
  // A speed peak counts as a sub-movement when it is at least this fraction
  // of the reference speed above its surroundings (prominence) and not idle.
  double peak_prominence = 0.1;
  // SPARC (Balasubramanian et al. 2015): frequency cap, amplitude threshold
  // of the adaptive cutoff, zero padding (powers of two beyond the length).
  double sparc_cutoff_hz = 10.0;
  double sparc_amplitude = 0.05;
  int sparc_padding = 4;
};

// The measures of one session.
struct SessionKinematics {
  int active_begin = 0, active_end = 0;  // the active span, samples [begin, end]
  double task_time_s = 0;                // t[end] - t[begin]
  double idle_time_s = 0;                // pauses inside the span
  int pauses = 0;
  std::vector<double> path_length;  // per group, over the active span
  double sparc = 0;                 // mean over groups; higher = smoother
  double ldlj = 0;                  // mean over groups; higher = smoother
  int submovements = 0;             // speed peaks, summed over groups
};

SessionKinematics MeasureSession(const Session& session, const std::vector<ChannelGroup>& groups,
                                 const std::vector<double>& reference_speed,
                                 const KinematicsOptions& options);

// Spectral arc length of a speed profile sampled at rate_hz
// (Balasubramanian, Melendez-Calderon, Roby-Brami & Burdet 2015): the
// magnitude spectrum of the profile zero-padded to 2^(ceil(log2 n) + padding)
// points, normalised by its maximum, over 0..cutoff_hz and there up to the
// last frequency whose amplitude reaches `amplitude`;
// SPARC = -sum sqrt((df / (f_last - f_first))^2 + (dV)^2). NaN for a profile
// without motion.
double Sparc(const Eigen::VectorXd& speed, double rate_hz, double cutoff_hz, double amplitude,
             int padding);

// Log dimensionless jerk of a velocity profile (Balasubramanian et al.
// 2015, from Hogan & Sternad 2009): -ln( (t_end - t_start)^3 / v_peak^2 *
// integral |d^2 v / dt^2|^2 dt ), v the velocity vector (samples x
// channels), v_peak the largest speed; uniform spacing dt. NaN without
// motion.
double LogDimensionlessJerk(const Eigen::MatrixXd& velocity, double dt);

// Peaks of x (local maxima, a plateau counted once at its middle) whose
// prominence is at least min_prominence and height at least min_height.
// Prominence as scipy.signal.peak_prominences defines it: the peak's height
// above the higher of the lowest points on either side before a higher
// sample (or the end).
std::vector<int> ProminentPeaks(const Eigen::VectorXd& x, double min_prominence, double min_height);

// Tremor: the median, over the logged samples of `raw` inside the active
// span begin..end of `denoised` (the same session after denoising) at which
// the denoised group moves slower than slow_speed (holding and
// positioning; all of the span's samples when fewer than a window are), of
// the group's distance from its local trend: a quartic Savitzky-Golay fit
// window_s wide (7 samples at least), which follows voluntary motion and
// leaves what is faster,
// the band denoising removes. The slow samples and the median keep brisk
// motion the trend cannot follow out of it. NaN when the span holds too
// few samples.
double TremorLevel(const Session& raw, const Session& denoised, int begin, int end, const ChannelGroup& group,
                   double slow_speed, double window_s);

// The session's samples begin..end resampled at `samples` equal fractions
// of that time (linear interpolation), in the channels of `groups`, each
// group's values times to_unit / scale[group].
Eigen::MatrixXd NormalisedPath(const Session& session, int begin, int end,
                               const std::vector<ChannelGroup>& groups,
                               const std::vector<double>& scale, int samples);

// Linear interpolation of the rows of `path` (one per time stamp) at
// `samples` equal fractions of its duration.
Eigen::MatrixXd ResampleByTime(const std::vector<double>& time_s, const Eigen::MatrixXd& path,
                               int samples);

// Coordinate-wise median of equally shaped paths.
Eigen::MatrixXd MedianPath(const std::vector<const Eigen::MatrixXd*>& paths);

// Root mean square over the rows of |a - b|.
double RmsDistance(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b);

}  // namespace demoplan

#endif  // DEMOPLAN_STAGES_ASSESS_FEATURES_H_
