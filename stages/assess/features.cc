#include "stages/assess/features.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <complex>
#include <limits>
#include <map>

#include <unsupported/Eigen/FFT>

#include "stages/assess/statistics.h"
#include "stages/denoise/denoise.h"

namespace demoplan {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = 3.14159265358979323846;

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// Metres per unit of a length unit; 0 when the unit is no length.
double LengthFactor(const std::string& unit) {
  static const std::map<std::string, double> factors{
      {"", 1.0}, {"m", 1.0}, {"cm", 0.01}, {"mm", 0.001}, {"um", 1e-6}, {"µm", 1e-6}};
  const auto it = factors.find(Lower(unit));
  return it == factors.end() ? 0.0 : it->second;
}

// Radians per unit of an angle unit; 0 when the unit is no angle.
double AngleFactor(const std::string& unit) {
  const std::string u = Lower(unit);
  if (u == "rad" || u == "radian" || u == "radians") return 1.0;
  if (u == "deg" || u == "degree" || u == "degrees") return kPi / 180.0;
  return 0.0;
}

// "left_x" -> "left"; "" when the name does not end in a separated x, y or z.
std::string PositionStem(const std::string& name) {
  if (name.size() < 3) return "";
  const char axis = static_cast<char>(std::tolower(static_cast<unsigned char>(name.back())));
  const char sep = name[name.size() - 2];
  if ((axis != 'x' && axis != 'y' && axis != 'z') ||
      (sep != '_' && sep != '.' && sep != '/' && sep != '-')) {
    return "";
  }
  return name.substr(0, name.size() - 2);
}

}  // namespace

std::vector<ChannelGroup> ChannelGroups(const Trajectories& t) {
  const int channels = t.channels();
  std::map<std::string, int> stem_count;
  for (int c = 0; c < channels; ++c) {
    const std::string unit = c < static_cast<int>(t.channel_units.size()) ? t.channel_units[c] : "";
    const std::string stem = PositionStem(t.channel_names[c]);
    if (!stem.empty() && LengthFactor(unit) > 0) ++stem_count[stem];
  }
  std::vector<ChannelGroup> groups;
  std::map<std::string, int> index;
  for (int c = 0; c < channels; ++c) {
    const std::string unit = c < static_cast<int>(t.channel_units.size()) ? t.channel_units[c] : "";
    const std::string stem = PositionStem(t.channel_names[c]);
    const bool limited = c < t.lower.size() && std::isfinite(t.lower[c]) && std::isfinite(t.upper[c]);
    ChannelGroup g;
    double factor = 1.0;
    if (!stem.empty() && LengthFactor(unit) > 0 && stem_count[stem] >= 2) {
      g = ChannelGroup{stem, std::string("m"), {}, 1.0};
      factor = LengthFactor(unit);
    } else if (AngleFactor(unit) > 0 || limited) {
      g = ChannelGroup{std::string("joints"), std::string("rad"), {}, 1.0};
      factor = AngleFactor(unit) > 0 ? AngleFactor(unit) : 1.0;
    } else {
      g = ChannelGroup{unit.empty() ? std::string("channels") : "channels [" + unit + "]", unit, {}, 1.0};
    }
    auto it = index.find(g.name);
    if (it == index.end()) {
      it = index.emplace(g.name, static_cast<int>(groups.size())).first;
      g.to_unit = factor;
      groups.push_back(g);
    }
    ChannelGroup& group = groups[it->second];
    group.channels.push_back(c);
    // One factor per group: a group mixing deg and rad (or mm and m) takes
    // the first channel's; the mixed channels are rare enough to be named.
    if (factor != group.to_unit) group.unit += " (mixed units)";
  }
  return groups;
}

Eigen::VectorXd GroupSpeed(const Eigen::VectorXd& time_s, const Eigen::MatrixXd& q,
                           const ChannelGroup& group) {
  const Eigen::Index n = q.rows();
  Eigen::VectorXd speed = Eigen::VectorXd::Zero(n);
  if (n < 2) return speed;
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Index a = std::max<Eigen::Index>(0, i - 1), b = std::min(n - 1, i + 1);
    const double dt = time_s[b] - time_s[a];
    if (!(dt > 0)) continue;
    double d2 = 0;
    for (int c : group.channels) d2 += std::pow(q(b, c) - q(a, c), 2);
    speed[i] = group.to_unit * std::sqrt(d2) / dt;
  }
  return speed;
}

double SpeedScale(const Eigen::VectorXd& speed) {
  if (speed.size() == 0) return 0.0;
  std::vector<double> v(speed.data(), speed.data() + speed.size());
  const std::size_t k = static_cast<std::size_t>(std::floor(0.95 * (v.size() - 1)));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

double Sparc(const Eigen::VectorXd& speed, double rate_hz, double cutoff_hz, double amplitude,
             int padding) {
  const int n = static_cast<int>(speed.size());
  if (n < 2 || !(speed.cwiseAbs().maxCoeff() > 0)) return kNaN;
  const int nfft = 1 << (static_cast<int>(std::ceil(std::log2(static_cast<double>(n)))) + padding);
  std::vector<double> padded(nfft, 0.0);
  for (int i = 0; i < n; ++i) padded[i] = speed[i];
  Eigen::FFT<double> fft;
  std::vector<std::complex<double>> spectrum;
  fft.fwd(spectrum, padded);
  const double df = rate_hz / nfft;
  // Frequencies 0..cutoff; the magnitude normalised by its maximum (the
  // zero-frequency term for a non-negative profile).
  std::vector<double> magnitude;
  for (int k = 0; k < nfft && k * df <= cutoff_hz; ++k) magnitude.push_back(std::abs(spectrum[k]));
  double peak = 0;
  for (int k = 0; k < nfft; ++k) peak = std::max(peak, std::abs(spectrum[k]));
  for (double& m : magnitude) m /= peak;
  int first = -1, last = -1;
  for (int k = 0; k < static_cast<int>(magnitude.size()); ++k) {
    if (magnitude[k] >= amplitude) {
      if (first < 0) first = k;
      last = k;
    }
  }
  if (first < 0 || last == first) return 0.0;
  const double span = (last - first) * df;
  double length = 0;
  for (int k = first + 1; k <= last; ++k) {
    length += std::hypot(df / span, magnitude[k] - magnitude[k - 1]);
  }
  return -length;
}

double LogDimensionlessJerk(const Eigen::MatrixXd& velocity, double dt) {
  const Eigen::Index n = velocity.rows();
  if (n < 3 || !(dt > 0)) return kNaN;
  const double peak = velocity.rowwise().norm().maxCoeff();
  if (!(peak > 0)) return kNaN;
  // Jerk as the second difference of the velocity, the end samples taking
  // their neighbours'; the integral by the trapezoidal rule.
  std::vector<double> jerk2(n);
  for (Eigen::Index i = 1; i + 1 < n; ++i) {
    jerk2[i] = ((velocity.row(i + 1) - 2 * velocity.row(i) + velocity.row(i - 1)) / (dt * dt)).squaredNorm();
  }
  jerk2[0] = jerk2[1];
  jerk2[n - 1] = jerk2[n - 2];
  double integral = 0;
  for (Eigen::Index i = 0; i + 1 < n; ++i) integral += 0.5 * (jerk2[i] + jerk2[i + 1]) * dt;
  const double duration = (n - 1) * dt;
  const double dimensionless = std::pow(duration, 3) / (peak * peak) * integral;
  return dimensionless > 0 ? -std::log(dimensionless) : kNaN;
}

std::vector<int> ProminentPeaks(const Eigen::VectorXd& x, double min_prominence, double min_height) {
  const int n = static_cast<int>(x.size());
  std::vector<int> peaks;
  for (int i = 1; i + 1 < n;) {
    if (!(x[i] > x[i - 1])) {
      ++i;
      continue;
    }
    // A rise: find the end of a plateau at this height.
    int j = i;
    while (j + 1 < n && x[j + 1] == x[i]) ++j;
    if (j + 1 < n && x[j + 1] < x[i]) {
      const int peak = (i + j) / 2;
      double left = x[peak], right = x[peak];
      for (int k = peak; k >= 0 && x[k] <= x[peak]; --k) left = std::min(left, x[k]);
      for (int k = peak; k < n && x[k] <= x[peak]; ++k) right = std::min(right, x[k]);
      const double prominence = x[peak] - std::max(left, right);
      if (prominence >= min_prominence && x[peak] >= min_height) peaks.push_back(peak);
    }
    i = j + 1;
  }
  return peaks;
}

namespace {

// Per sample: whether some channel group moves at least the idle fraction
// of its reference speed.
std::vector<bool> ActiveSamples(const std::vector<Eigen::VectorXd>& speed, const std::vector<double>& reference_speed,
                                double idle_fraction, int n) {
  std::vector<bool> active(n, false);
  for (int i = 0; i < n; ++i) {
    for (std::size_t g = 0; g < speed.size(); ++g) {
      if (speed[g][i] >= idle_fraction * reference_speed[g] && speed[g][i] > 0) active[i] = true;
    }
  }
  return active;
}

// Pauses: runs of idle samples inside the active span [begin, end] that
// last at least idle_min_s (a sample counting dt).
void MeasurePauses(const Eigen::VectorXd& time_s, const std::vector<bool>& active, int begin, int end, double dt,
                   double idle_min_s, SessionKinematics* k) {
  for (int i = begin; i <= end;) {
    if (active[i]) {
      ++i;
      continue;
    }
    int j = i;
    while (j + 1 <= end && !active[j + 1]) ++j;
    const double length = time_s[j] - time_s[i] + dt;
    if (length >= idle_min_s) {
      k->idle_time_s += length;
      ++k->pauses;
    }
    i = j + 1;
  }
}

// The group's path length over [begin, end], in its units.
double GroupPathLength(const Session& session, const ChannelGroup& group, int begin, int end) {
  double length = 0;
  for (int i = begin + 1; i <= end; ++i) {
    double d2 = 0;
    for (int c : group.channels) d2 += std::pow(session.q(i, c) - session.q(i - 1, c), 2);
    length += std::sqrt(d2);
  }
  return group.to_unit * length;
}

// The group's samples of the span in its units, resampled at the mean
// interval when the log is not uniform: the smoothness measures need
// uniform samples.
Eigen::MatrixXd UniformSpan(const Session& session, const ChannelGroup& group, int begin, int span, bool uniform) {
  Eigen::MatrixXd q_span(span, group.channels.size());
  for (std::size_t c = 0; c < group.channels.size(); ++c) {
    q_span.col(c) = session.q.col(group.channels[c]).segment(begin, span) * group.to_unit;
  }
  if (uniform) return q_span;
  const Eigen::VectorXd t_span = session.time_s.segment(begin, span);
  std::vector<double> t(t_span.data(), t_span.data() + span);
  return ResampleByTime(t, q_span, span);
}

// Velocity by central differences (one-sided at the ends).
Eigen::MatrixXd CentralVelocity(const Eigen::MatrixXd& q, double dt) {
  const int span = static_cast<int>(q.rows());
  Eigen::MatrixXd velocity(span, q.cols());
  for (int i = 0; i < span; ++i) {
    const int a = std::max(0, i - 1), b = std::min(span - 1, i + 1);
    velocity.row(i) = (q.row(b) - q.row(a)) / ((b - a) * dt);
  }
  return velocity;
}

}  // namespace

SessionKinematics MeasureSession(const Session& session, const std::vector<ChannelGroup>& groups,
                                 const std::vector<double>& reference_speed,
                                 const KinematicsOptions& options) {
  SessionKinematics k;
  const int n = static_cast<int>(session.q.rows());
  const int g_count = static_cast<int>(groups.size());
  std::vector<Eigen::VectorXd> speed;
  for (const auto& g : groups) speed.push_back(GroupSpeed(session.time_s, session.q, g));
  const std::vector<bool> active = ActiveSamples(speed, reference_speed, options.idle_fraction, n);
  int begin = 0, end = n - 1;
  while (begin < n && !active[begin]) ++begin;
  while (end >= 0 && !active[end]) --end;
  if (begin > end) {
    // No motion at all: the whole session, nothing measured.
    k.active_begin = 0;
    k.active_end = std::max(0, n - 1);
    k.path_length.assign(g_count, 0.0);
    k.sparc = k.ldlj = kNaN;
    return k;
  }
  k.active_begin = begin;
  k.active_end = end;
  k.task_time_s = session.time_s[end] - session.time_s[begin];
  const double dt = (end > begin) ? k.task_time_s / (end - begin) : 0.0;
  MeasurePauses(session.time_s, active, begin, end, dt, options.idle_min_s, &k);
  // Per group: path length, smoothness, sub-movements.
  double sparc_sum = 0, ldlj_sum = 0;
  int sparc_count = 0, ldlj_count = 0;
  const int span = end - begin + 1;
  bool uniform = true;
  for (int i = begin + 1; i <= end; ++i) {
    const double step = session.time_s[i] - session.time_s[i - 1];
    if (std::abs(step - dt) > 1e-6 * std::max(dt, 1e-12)) uniform = false;
  }
  for (int g = 0; g < g_count; ++g) {
    k.path_length.push_back(GroupPathLength(session, groups[g], begin, end));
    if (span < 3 || !(dt > 0)) continue;
    const Eigen::MatrixXd velocity = CentralVelocity(UniformSpan(session, groups[g], begin, span, uniform), dt);
    const Eigen::VectorXd v = velocity.rowwise().norm();
    const double s = Sparc(v, 1.0 / dt, options.sparc_cutoff_hz, options.sparc_amplitude,
                           options.sparc_padding);
    if (std::isfinite(s)) sparc_sum += s, ++sparc_count;
    const double j = LogDimensionlessJerk(velocity, dt);
    if (std::isfinite(j)) ldlj_sum += j, ++ldlj_count;
    // The span lies between rests: a stroke that begins or ends it rises
    // from, and falls to, zero speed.
    Eigen::VectorXd rested = Eigen::VectorXd::Zero(span + 2);
    rested.segment(1, span) = v;
    k.submovements += static_cast<int>(
        ProminentPeaks(rested, options.peak_prominence * reference_speed[g],
                       options.idle_fraction * reference_speed[g])
            .size());
  }
  k.sparc = sparc_count > 0 ? sparc_sum / sparc_count : kNaN;
  k.ldlj = ldlj_count > 0 ? ldlj_sum / ldlj_count : kNaN;
  return k;
}

double TremorLevel(const Session& raw, const Session& denoised, int begin, int end, const ChannelGroup& group,
                   double slow_speed, double window_s) {
  const Eigen::Index n = raw.time_s.size();
  if (n < 5 || end < begin) return kNaN;
  const double dt = (raw.time_s[n - 1] - raw.time_s[0]) / static_cast<double>(n - 1);
  if (!(dt > 0)) return kNaN;
  // A quartic fit smooths over 7 samples or more.
  const int window = std::max(7, static_cast<int>(std::lround(window_s / dt)) | 1);
  const double t_begin = denoised.time_s[begin], t_end = denoised.time_s[end];
  Eigen::Index first = 0, last = n - 1;
  while (first < n && raw.time_s[first] < t_begin) ++first;
  while (last >= 0 && raw.time_s[last] > t_end) --last;
  if (last - first + 1 < window) return kNaN;
  // The span and half a window either side, so that the trend at its ends
  // rests on samples around them.
  const Eigen::Index from = std::max<Eigen::Index>(0, first - window / 2);
  const Eigen::Index to = std::min<Eigen::Index>(n - 1, last + window / 2);
  Eigen::MatrixXd q(to - from + 1, group.channels.size());
  for (std::size_t c = 0; c < group.channels.size(); ++c) {
    q.col(c) = raw.q.col(group.channels[c]).segment(from, to - from + 1) * group.to_unit;
  }
  const Eigen::MatrixXd trend = SavitzkyGolaySmooth(q, window, 4);
  // Holding and positioning: the samples at which the denoised group moves
  // slower than slow_speed.
  const Eigen::VectorXd speed = GroupSpeed(denoised.time_s, denoised.q, group);
  std::vector<double> slow, all;
  Eigen::Index j = begin;
  for (Eigen::Index i = first; i <= last; ++i) {
    while (j < end && std::abs(denoised.time_s[j + 1] - raw.time_s[i]) <= std::abs(denoised.time_s[j] - raw.time_s[i])) ++j;
    const double d = (q.row(i - from) - trend.row(i - from)).norm();
    all.push_back(d);
    if (speed[j] < slow_speed) slow.push_back(d);
  }
  return Median(static_cast<int>(slow.size()) >= window ? slow : all);
}

Eigen::MatrixXd ResampleByTime(const std::vector<double>& time, const Eigen::MatrixXd& path, int samples) {
  Eigen::MatrixXd out(samples, path.cols());
  const std::size_t n = time.size();
  const double t0 = time.front(), t1 = time.back();
  const double span = t1 > t0 ? t1 - t0 : 1.0;
  std::size_t j = 0;
  for (int k = 0; k < samples; ++k) {
    const double u = t0 + span * k / std::max(1.0, samples - 1.0);
    while (j + 2 < n && time[j + 1] < u) ++j;
    const std::size_t next = std::min(j + 1, n - 1);
    const double a = time[j], b = time[next];
    const double f = b > a ? std::clamp((u - a) / (b - a), 0.0, 1.0) : 0.0;
    out.row(k) = (1 - f) * path.row(j) + f * path.row(next);
  }
  return out;
}

Eigen::MatrixXd NormalisedPath(const Session& session, int begin, int end,
                               const std::vector<ChannelGroup>& groups,
                               const std::vector<double>& scale, int samples) {
  int width = 0;
  for (const auto& g : groups) width += static_cast<int>(g.channels.size());
  const int span = end - begin + 1;
  Eigen::MatrixXd path(span, width);
  int column = 0;
  for (std::size_t g = 0; g < groups.size(); ++g) {
    const double factor = scale[g] > 0 ? groups[g].to_unit / scale[g] : 0.0;
    for (int c : groups[g].channels) path.col(column++) = session.q.col(c).segment(begin, span) * factor;
  }
  std::vector<double> time(session.time_s.data() + begin, session.time_s.data() + end + 1);
  return ResampleByTime(time, path, samples);
}

Eigen::MatrixXd MedianPath(const std::vector<const Eigen::MatrixXd*>& paths) {
  const Eigen::MatrixXd& first = *paths.front();
  Eigen::MatrixXd median(first.rows(), first.cols());
  std::vector<double> v(paths.size());
  for (Eigen::Index r = 0; r < first.rows(); ++r) {
    for (Eigen::Index c = 0; c < first.cols(); ++c) {
      for (std::size_t p = 0; p < paths.size(); ++p) v[p] = (*paths[p])(r, c);
      median(r, c) = Median(v);
    }
  }
  return median;
}

double RmsDistance(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return std::sqrt((a - b).rowwise().squaredNorm().mean());
}

}  // namespace demoplan
