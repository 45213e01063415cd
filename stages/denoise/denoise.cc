#include "stages/denoise/denoise.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <new>
#include <cstdio>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <vector>

#include <Eigen/Dense>
#include <cholmod.h>
#include <tbb/parallel_for.h>

#include "common/error.h"
#include "common/format.h"

namespace demoplan {

namespace {

double Median(std::vector<double>& v) {
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  if (v.size() % 2 == 1) return *mid;
  const double upper = *mid;
  const double lower = *std::max_element(v.begin(), mid);
  return 0.5 * (lower + upper);
}

// Keeps the rows of (time, q) in [begin, end).
void KeepRows(Eigen::VectorXd& time_s, Eigen::MatrixXd& q, Eigen::Index begin, Eigen::Index end) {
  time_s = Eigen::VectorXd(time_s.segment(begin, end - begin));
  q = Eigen::MatrixXd(q.middleRows(begin, end - begin));
}

// Owns a cholmod_common for one solve.
class Cholmod {
 public:
  Cholmod() { cholmod_start(&common_); }
  ~Cholmod() { cholmod_finish(&common_); }
  Cholmod(const Cholmod&) = delete;
  Cholmod& operator=(const Cholmod&) = delete;
  cholmod_common* get() { return &common_; }

 private:
  cholmod_common common_;
};

// Signed binomial coefficients of the order-th difference:
// (Delta^d z)_k = sum_t c_t z_{k+t}.
std::vector<double> DifferenceCoefficients(int order) {
  std::vector<double> c{1.0};
  for (int d = 0; d < order; ++d) {
    std::vector<double> next(c.size() + 1, 0.0);
    for (std::size_t t = 0; t < c.size(); ++t) {
      next[t] -= c[t];
      next[t + 1] += c[t];
    }
    c = std::move(next);
  }
  return c;
}

}  // namespace

bool DenoiseOptions::Check(std::string* error) const {
  return DenoiseParams().Check(*this, error) &&
         OptionRule(savgol_window % 2 == 1, error,
                    "denoise.savgol_window = " + std::to_string(savgol_window) + ": must be odd") &&
         OptionBelow(error, "denoise.savgol_order", savgol_order, "denoise.savgol_window",
                     savgol_window);
}

const ParamTable<DenoiseOptions>& DenoiseParams() {
  using O = DenoiseOptions;
  static const ParamTable<O> table =
      ParamTable<O>("denoise")
          .Bool("hampel", &O::hampel, "replace glitches (Hampel filter) by the local median")
          .Int("hampel_window", &O::hampel_window, 1, 10000,
               "Hampel filter half window (samples on each side)")
          .Double("hampel_sigmas", &O::hampel_sigmas, 1e-3, 1e6,
                  "a glitch is further than this many robust deviations from the median")
          .Double("hampel_min_deviation", &O::hampel_min_deviation, 0, 1e300,
                  "and further than this from the median (channel units)")
          .Bool("trim_idle", &O::trim_idle, "shorten idle heads and tails to denoise.idle_duration_s")
          .Double("idle_speed", &O::idle_speed, 0, 1e300,
                  "idle below this speed (norm of channel velocity, units per second)")
          .Double("idle_duration_s", &O::idle_duration_s, 0, 1e300,
                  "idle heads and tails longer than this (s) are shortened to it")
          .Double("idle_speed_span_s", &O::idle_speed_span_s, 1e-6, 1e300,
                  "time span (s) over which idle speed is measured")
          .Double("resample_hz", &O::resample_hz, 0, 1e6,
                  "uniform rate after resampling (Hz); 0 keeps the logged times")
          .Int("max_samples", &O::max_samples, 2, 2e9,
               "the most samples one session may have after resampling")
          .Choice("smoother", &O::smoother, {"none", "whittaker", "savgol"},
                  "smoothing: none, Whittaker-Eilers or Savitzky-Golay")
          .Double("whittaker_lambda", &O::whittaker_lambda, 1e-12, 1e15,
                  "Whittaker-Eilers smoothness weight lambda")
          .Int("whittaker_order", &O::whittaker_order, 1, 4, "Whittaker-Eilers difference order")
          .Int("savgol_window", &O::savgol_window, 3, 10001, "Savitzky-Golay window (odd, samples)")
          .Int("savgol_order", &O::savgol_order, 0, 20, "Savitzky-Golay polynomial order")
          .Bool("drop_duplicates", &O::drop_duplicates, "drop consecutive duplicate samples")
          .Double("duplicate_tol", &O::duplicate_tol, 0, 1e300,
                  "samples within this of the previous kept one (every channel) are duplicates");
  return table;
}

int HampelFilter(Eigen::MatrixXd& q, int half_window, double sigmas, double min_deviation) {
  const Eigen::Index n = q.rows();
  const Eigen::MatrixXd original = q;
  std::vector<bool> changed(n, false);
  std::vector<double> window, deviation;
  for (Eigen::Index c = 0; c < q.cols(); ++c) {
    for (Eigen::Index i = 0; i < n; ++i) {
      const Eigen::Index lo = std::max<Eigen::Index>(0, i - half_window);
      const Eigen::Index hi = std::min<Eigen::Index>(n - 1, i + half_window);
      window.assign(original.col(c).data() + lo, original.col(c).data() + hi + 1);
      const double median = Median(window);
      deviation.resize(window.size());
      for (std::size_t t = 0; t < window.size(); ++t) deviation[t] = std::abs(original(lo + t, c) - median);
      const double scale = 1.4826 * Median(deviation);  // robust standard deviation
      const double off = std::abs(original(i, c) - median);
      if (off > sigmas * scale && off > min_deviation) {
        q(i, c) = median;
        changed[i] = true;
      }
    }
  }
  return static_cast<int>(std::count(changed.begin(), changed.end(), true));
}

IdleTrim TrimIdle(Eigen::VectorXd& time_s, Eigen::MatrixXd& q, double idle_speed,
                  double idle_duration_s, double speed_span_s) {
  const Eigen::Index n = time_s.size();
  IdleTrim trim;
  if (n < 2) return trim;
  // Speed at i over the samples half a span before and after it.
  std::vector<double> speed(n, 0.0);
  Eigen::Index a = 0, b = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    while (a + 1 <= i && time_s(a + 1) <= time_s(i) - speed_span_s / 2) ++a;
    if (b < i) b = i;
    while (b + 1 < n && time_s(b) < time_s(i) + speed_span_s / 2) ++b;
    const Eigen::Index from = std::min(a, i), to = b;
    if (to > from) speed[i] = (q.row(to) - q.row(from)).norm() / (time_s(to) - time_s(from));
  }
  Eigen::Index first_moving = 0;
  while (first_moving < n && speed[first_moving] < idle_speed) ++first_moving;
  Eigen::Index begin = 0, end = n;
  if (first_moving == n) {
    // Never moves: keep idle_duration_s of it.
    while (end > 1 && time_s(end - 1) > time_s(0) + idle_duration_s) --end;
  } else {
    Eigen::Index last_moving = n - 1;
    while (speed[last_moving] < idle_speed) --last_moving;
    if (time_s(first_moving) - time_s(0) > idle_duration_s) {
      while (begin < first_moving && time_s(begin) < time_s(first_moving) - idle_duration_s) ++begin;
    }
    if (time_s(n - 1) - time_s(last_moving) > idle_duration_s) {
      while (end - 1 > last_moving && time_s(end - 1) > time_s(last_moving) + idle_duration_s) --end;
    }
  }
  trim.head = static_cast<int>(begin);
  trim.tail = static_cast<int>(n - end);
  if (begin > 0 || end < n) KeepRows(time_s, q, begin, end);
  return trim;
}

long long ResampledCount(const Eigen::VectorXd& time_s, double rate_hz) {
  const Eigen::Index n = time_s.size();
  if (n < 2 || !(rate_hz > 0)) return n;
  const double count = std::floor((time_s(n - 1) - time_s(0)) * rate_hz + 1e-9) + 1;
  return count < 9e18 ? static_cast<long long>(count) : std::numeric_limits<long long>::max();
}

void Resample(Eigen::VectorXd& time_s, Eigen::MatrixXd& q, double rate_hz) {
  const Eigen::Index n = time_s.size();
  if (n < 2 || !(rate_hz > 0)) return;
  const double period = 1.0 / rate_hz;
  const double t0 = time_s(0);
  const auto count = static_cast<Eigen::Index>(ResampledCount(time_s, rate_hz));
  Eigen::VectorXd new_time(count);
  Eigen::MatrixXd new_q(count, q.cols());
  Eigen::Index lo = 0, hi = 0, seg = 0;  // averaging window [lo, hi); segment for interpolation
  for (Eigen::Index k = 0; k < count; ++k) {
    const double t = t0 + static_cast<double>(k) * period;
    new_time(k) = t;
    while (lo < n && time_s(lo) < t - period / 2) ++lo;
    if (hi < lo) hi = lo;
    while (hi < n && time_s(hi) < t + period / 2) ++hi;
    if (hi - lo >= 2) {
      new_q.row(k) = q.middleRows(lo, hi - lo).colwise().mean();
      continue;
    }
    while (seg + 2 < n && time_s(seg + 1) <= t) ++seg;
    const double u = std::clamp((t - time_s(seg)) / (time_s(seg + 1) - time_s(seg)), 0.0, 1.0);
    new_q.row(k) = (1 - u) * q.row(seg) + u * q.row(seg + 1);
  }
  time_s = std::move(new_time);
  q = std::move(new_q);
}

int DropDuplicates(Eigen::VectorXd& time_s, Eigen::MatrixXd& q, double tolerance) {
  const Eigen::Index n = time_s.size();
  if (n < 2) return 0;
  std::vector<Eigen::Index> keep{0};
  for (Eigen::Index i = 1; i < n; ++i) {
    if ((q.row(i) - q.row(keep.back())).cwiseAbs().maxCoeff() > tolerance) keep.push_back(i);
  }
  const int dropped = static_cast<int>(n - static_cast<Eigen::Index>(keep.size()));
  if (dropped == 0) return 0;
  Eigen::VectorXd t(keep.size());
  Eigen::MatrixXd kept(keep.size(), q.cols());
  for (std::size_t r = 0; r < keep.size(); ++r) {
    t(r) = time_s(keep[r]);
    kept.row(r) = q.row(keep[r]);
  }
  time_s = std::move(t);
  q = std::move(kept);
  return dropped;
}

Eigen::MatrixXd WhittakerSmooth(const Eigen::MatrixXd& y, double lambda, int order) {
  const Eigen::Index n = y.rows();
  if (n <= order || y.cols() == 0) return y;
  const std::vector<double> c = DifferenceCoefficients(order);
  Cholmod cm;
  cholmod_common* common = cm.get();
  // Upper triangle of A = I + lambda D'D, banded with bandwidth `order`.
  const std::size_t rows_of_d = static_cast<std::size_t>(n - order);
  const std::size_t nnz = static_cast<std::size_t>(n) + rows_of_d * c.size() * (c.size() + 1) / 2;
  // CHOLMOD returns NULL when it runs out of memory: every result is
  // checked, and what was allocated is freed on every path.
  cholmod_triplet* t = nullptr;
  cholmod_sparse* a = nullptr;
  cholmod_factor* factor = nullptr;
  cholmod_dense* rhs = nullptr;
  cholmod_dense* x = nullptr;
  struct Release {
    cholmod_common* common;
    cholmod_triplet** t;
    cholmod_sparse** a;
    cholmod_factor** factor;
    cholmod_dense** rhs;
    cholmod_dense** x;
    ~Release() {
      if (*t) cholmod_free_triplet(t, common);
      if (*a) cholmod_free_sparse(a, common);
      if (*factor) cholmod_free_factor(factor, common);
      if (*rhs) cholmod_free_dense(rhs, common);
      if (*x) cholmod_free_dense(x, common);
    }
  } release{common, &t, &a, &factor, &rhs, &x};
  t = cholmod_allocate_triplet(n, n, nnz, 1, CHOLMOD_REAL, common);
  if (t == nullptr) throw std::bad_alloc();
  auto* ti = static_cast<int*>(t->i);
  auto* tj = static_cast<int*>(t->j);
  auto* tx = static_cast<double*>(t->x);
  std::size_t k = 0;
  for (Eigen::Index i = 0; i < n; ++i, ++k) {
    ti[k] = tj[k] = static_cast<int>(i);
    tx[k] = 1.0;
  }
  for (std::size_t r = 0; r < rows_of_d; ++r) {
    for (std::size_t a_index = 0; a_index < c.size(); ++a_index) {
      for (std::size_t b = a_index; b < c.size(); ++b, ++k) {
        ti[k] = static_cast<int>(r + a_index);
        tj[k] = static_cast<int>(r + b);
        tx[k] = lambda * c[a_index] * c[b];
      }
    }
  }
  t->nnz = k;
  a = cholmod_triplet_to_sparse(t, k, common);
  if (a == nullptr) throw std::bad_alloc();
  factor = cholmod_analyze(a, common);
  if (factor == nullptr) throw std::bad_alloc();
  cholmod_factorize(a, factor, common);
  if (common->status == CHOLMOD_OUT_OF_MEMORY) throw std::bad_alloc();
  // I + lambda D'D is symmetric positive definite for every lambda > 0.
  if (common->status != CHOLMOD_OK || factor->minor != static_cast<std::size_t>(n)) {
    throw std::logic_error("CHOLMOD could not factorise the Whittaker system");
  }
  rhs = cholmod_allocate_dense(n, y.cols(), n, CHOLMOD_REAL, common);
  if (rhs == nullptr) throw std::bad_alloc();
  Eigen::Map<Eigen::MatrixXd>(static_cast<double*>(rhs->x), n, y.cols()) = y;
  x = cholmod_solve(CHOLMOD_A, factor, rhs, common);
  if (x == nullptr) throw std::bad_alloc();
  return Eigen::Map<Eigen::MatrixXd>(static_cast<double*>(x->x), n, y.cols());
}

Eigen::MatrixXd SavitzkyGolaySmooth(const Eigen::MatrixXd& y, int window, int order) {
  const Eigen::Index n = y.rows();
  if (window % 2 == 0) --window;
  window = static_cast<int>(std::min<Eigen::Index>(window, n % 2 == 1 ? n : n - 1));
  if (window <= order || window < 3) return y;
  const int half = window / 2;
  // Least-squares polynomial over offsets -half..half: coefficients = M y.
  Eigen::MatrixXd v(window, order + 1);
  for (int r = 0; r < window; ++r) {
    for (int p = 0; p <= order; ++p) v(r, p) = std::pow(static_cast<double>(r - half), p);
  }
  const Eigen::MatrixXd m = (v.transpose() * v).ldlt().solve(v.transpose());
  auto weights_at = [&](int offset) {
    Eigen::RowVectorXd e(order + 1);
    for (int p = 0; p <= order; ++p) e(p) = std::pow(static_cast<double>(offset), p);
    return Eigen::RowVectorXd(e * m);
  };
  const Eigen::RowVectorXd centre = weights_at(0);
  Eigen::MatrixXd z(n, y.cols());
  for (Eigen::Index i = half; i < n - half; ++i) z.row(i) = centre * y.middleRows(i - half, window);
  for (int i = 0; i < half; ++i) {
    z.row(i) = weights_at(i - half) * y.topRows(window);
    z.row(n - 1 - i) = weights_at(half - i) * y.bottomRows(window);
  }
  return z;
}

namespace {

// What denoising did to the samples, of one session or summed over all.
struct DenoiseCounts {
  long samples_in = 0, samples_out = 0, glitches = 0, idle = 0, duplicates = 0;
  double idle_s = 0;

  void Add(const DenoiseCounts& c) {
    samples_in += c.samples_in;
    samples_out += c.samples_out;
    glitches += c.glitches;
    idle += c.idle;
    duplicates += c.duplicates;
    idle_s += c.idle_s;
  }
};

// One session's counts, its processing record, and its failure if any
// (raised in session order afterwards).
struct SessionCounts {
  DenoiseCounts counts;
  bool short_session = false;  // too short to smooth
  nlohmann::json record;
  std::exception_ptr failure;
};

double Duration(const Eigen::VectorXd& time_s) {
  return time_s.size() ? time_s(time_s.size() - 1) - time_s(0) : 0;
}

// Checked before allocating: a gap of 10^6 s in the time stamps, or a rate
// of 1 MHz, asks for more samples than memory holds.
void CheckResampledSize(const Session& session, const DenoiseOptions& options) {
  const long long resampled = ResampledCount(session.time_s, options.resample_hz);
  if (resampled <= options.max_samples) return;
  throw InputError("session " + session.id + (session.file.empty() ? "" : " (" + session.file + ")"),
                   "resampling its " + Significant(Duration(session.time_s)) +
                       " s at denoise.resample_hz = " + Significant(options.resample_hz) + " Hz gives " +
                       WithThousands(resampled) + " samples, more than denoise.max_samples = " +
                       WithThousands(options.max_samples));
}

// The smoother the options name; `short_session` says when the session
// has too few samples for it and is left as it is.
void Smooth(const DenoiseOptions& options, Session* session, bool* short_session) {
  const Eigen::Index rows = session->q.rows();
  if (options.smoother == "whittaker") {
    if (rows <= options.whittaker_order) *short_session = true;
    session->q = WhittakerSmooth(session->q, options.whittaker_lambda, options.whittaker_order);
  } else if (options.smoother == "savgol") {
    const Eigen::Index window = std::min<Eigen::Index>(options.savgol_window, rows % 2 ? rows : rows - 1);
    if (window < 3 || window <= options.savgol_order) *short_session = true;
    session->q = SavitzkyGolaySmooth(session->q, options.savgol_window, options.savgol_order);
  }
}

// The steps in order: glitches, idle head and tail, resampling,
// smoothing, duplicates.
void DenoiseSession(const DenoiseOptions& options, Session* session, SessionCounts* out) {
  DenoiseCounts& counts = out->counts;
  nlohmann::json& record = out->record;
  record["id"] = session->id;
  record["samples_in"] = session->q.rows();
  counts.samples_in += static_cast<long>(session->q.rows());
  if (options.hampel) {
    const int replaced =
        HampelFilter(session->q, options.hampel_window, options.hampel_sigmas, options.hampel_min_deviation);
    record["glitch_samples"] = replaced;
    counts.glitches += replaced;
  }
  if (options.trim_idle) {
    const double before_s = Duration(session->time_s);
    const IdleTrim trim = TrimIdle(session->time_s, session->q, options.idle_speed, options.idle_duration_s,
                                   options.idle_speed_span_s);
    const double after_s = Duration(session->time_s);
    record["idle_head"] = trim.head;
    record["idle_tail"] = trim.tail;
    record["idle_trimmed_s"] = before_s - after_s;
    counts.idle += trim.head + trim.tail;
    counts.idle_s += before_s - after_s;
  }
  if (options.resample_hz > 0) {
    CheckResampledSize(*session, options);
    Resample(session->time_s, session->q, options.resample_hz);
    record["samples_resampled"] = session->q.rows();
  }
  Smooth(options, session, &out->short_session);
  if (options.drop_duplicates) {
    const int dropped = DropDuplicates(session->time_s, session->q, options.duplicate_tol);
    record["duplicates"] = dropped;
    counts.duplicates += dropped;
  }
  record["samples_out"] = session->q.rows();
  counts.samples_out += static_cast<long>(session->q.rows());
}

// Sessions are denoised independently, side by side, a chunk at a time;
// the first failing session in order is the one reported, whatever the
// threads' timing.
std::vector<SessionCounts> DenoiseSessions(const DenoiseOptions& options, Reporter& reporter,
                                           std::vector<Session>* sessions) {
  std::vector<SessionCounts> counts(sessions->size());
  const std::size_t chunk = 64;
  for (std::size_t begin = 0; begin < sessions->size(); begin += chunk) {
    if (reporter.Cancelled()) throw Cancelled();
    reporter.Progress(static_cast<double>(begin) / sessions->size(), "denoising " + (*sessions)[begin].id);
    const std::size_t end = std::min(sessions->size(), begin + chunk);
    tbb::parallel_for(begin, end, [&](std::size_t s) {
      try {
        DenoiseSession(options, &(*sessions)[s], &counts[s]);
      } catch (...) {
        counts[s].failure = std::current_exception();
      }
    });
    for (std::size_t s = begin; s < end; ++s) {
      if (counts[s].failure) std::rethrow_exception(counts[s].failure);
    }
  }
  return counts;
}

// What follows embeds the samples: with every channel constant (or idle)
// in every session there is nothing to embed, and that is the data's
// problem, not the pipeline's.
void CheckMotionRemains(const Trajectories& out, const DenoiseCounts& total) {
  std::size_t moving = 0;
  for (const auto& session : out.sessions) moving += session.q.rows() >= 2 ? 1 : 0;
  if (total.samples_out >= 3 && moving > 0) return;
  throw InputError(out.dataset_name.empty() ? "dataset" : "dataset " + out.dataset_name,
                   "after denoising " + WithThousands(total.samples_out) + " of " + WithThousands(total.samples_in) +
                       " samples remain: the channels are constant (or idle, or duplicates) "
                       "in every session, so there is no motion to embed");
}

nlohmann::json ProcessingRecord(const nlohmann::json& input, const DenoiseOptions& options,
                                const DenoiseCounts& total, nlohmann::json per_session) {
  nlohmann::json p = nlohmann::json::object();
  p["input"] = input;
  p["steps"] = nlohmann::json::array();
  if (options.hampel) p["steps"].push_back("hampel");
  if (options.trim_idle) p["steps"].push_back("trim_idle");
  if (options.resample_hz > 0) p["steps"].push_back("resample");
  if (options.smoother != "none") p["steps"].push_back(options.smoother);
  if (options.drop_duplicates) p["steps"].push_back("drop_duplicates");
  p["samples_in"] = total.samples_in;
  p["samples_out"] = total.samples_out;
  p["glitch_samples"] = total.glitches;
  p["idle_samples"] = total.idle;
  p["idle_trimmed_s"] = total.idle_s;
  p["duplicates"] = total.duplicates;
  p["resample_hz"] = options.resample_hz;
  p["smoother"] = options.smoother;
  p["sessions"] = std::move(per_session);
  return p;
}

// "kept 9,812 of 10,000 samples: 188 idle (1.9 s), ..."
std::string DenoiseSummary(const DenoiseOptions& options, const DenoiseCounts& total) {
  std::ostringstream summary;
  if (options.resample_hz > 0) {
    summary << WithThousands(total.samples_out) << " samples at " << Significant(options.resample_hz) << " Hz from "
            << WithThousands(total.samples_in) << " logged";
  } else {
    summary << "kept " << WithThousands(total.samples_out) << " of " << WithThousands(total.samples_in)
            << " samples";
  }
  std::vector<std::string> parts;
  if (options.trim_idle) {
    char buffer[64];
    std::snprintf(buffer, sizeof buffer, " (%.1f s)", total.idle_s);
    parts.push_back(WithThousands(total.idle) + " idle" + buffer);
  }
  if (options.drop_duplicates) parts.push_back(WithThousands(total.duplicates) + " duplicates");
  if (options.hampel) parts.push_back(WithThousands(total.glitches) + " glitches replaced");
  if (options.smoother == "whittaker") {
    parts.push_back("Whittaker smoothing (lambda " + Significant(options.whittaker_lambda) + ")");
  } else if (options.smoother == "savgol") {
    parts.push_back("Savitzky-Golay smoothing (window " + std::to_string(options.savgol_window) + ", order " +
                    std::to_string(options.savgol_order) + ")");
  }
  for (std::size_t t = 0; t < parts.size(); ++t) summary << (t == 0 ? ": " : ", ") << parts[t];
  return summary.str();
}

}  // namespace

Trajectories Denoise(const Trajectories& input, const DenoiseOptions& options, Reporter& reporter) {
  std::string error;
  if (!options.Check(&error)) throw InputError("denoise parameters", error);
  Trajectories out = input;
  std::vector<SessionCounts> counts = DenoiseSessions(options, reporter, &out.sessions);
  // Summed in session order.
  DenoiseCounts total;
  nlohmann::json per_session = nlohmann::json::array();
  std::vector<std::string> short_sessions;
  for (std::size_t s = 0; s < counts.size(); ++s) {
    total.Add(counts[s].counts);
    if (counts[s].short_session) short_sessions.push_back(out.sessions[s].id);
    per_session.push_back(std::move(counts[s].record));
  }
  CheckMotionRemains(out, total);
  if (!short_sessions.empty()) {
    reporter.Warn(std::to_string(short_sessions.size()) + " session(s) too short to smooth, left as they are (first: " +
                  short_sessions.front() + ")");
  }
  out.processing = ProcessingRecord(input.processing, options, total, std::move(per_session));
  out.summary = DenoiseSummary(options, total);
  reporter.Progress(1.0, "denoise done");
  reporter.Info(out.summary);
  return out;
}

}  // namespace demoplan
