#include "schemas/trajectories.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "schemas/archive.h"

namespace demoplan {

int Trajectories::TotalSamples() const {
  int n = 0;
  for (const auto& s : sessions) n += static_cast<int>(s.q.rows());
  return n;
}

std::vector<int> Trajectories::SessionOffsets() const {
  std::vector<int> offsets{0};
  for (const auto& s : sessions) offsets.push_back(offsets.back() + static_cast<int>(s.q.rows()));
  return offsets;
}

std::vector<int> Trajectories::SessionOfSample() const {
  std::vector<int> of;
  of.reserve(TotalSamples());
  for (std::size_t s = 0; s < sessions.size(); ++s) of.insert(of.end(), sessions[s].q.rows(), s);
  return of;
}

Eigen::MatrixXd Trajectories::Stacked() const {
  Eigen::MatrixXd all(TotalSamples(), channels());
  int row = 0;
  for (const auto& s : sessions) {
    all.middleRows(row, s.q.rows()) = s.q;
    row += static_cast<int>(s.q.rows());
  }
  return all;
}

const char* const Trajectories::kDescription =
    "Every session of a dataset, stacked in session order, in one channel order. N samples, S "
    "sessions, C channels.";

template <class Archive>
void Trajectories::Serialize(Archive& ar) {
  ar.Data("time", Concatenated(sessions, &Session::time_s, "session_offsets"), {"N"},
          "seconds since the session's first logged sample");
  ar.Data("q", Concatenated(sessions, &Session::q, "session_offsets", channels()), {"N", "C"},
          "channel values (e.g. joint angles, rad)");
  ar.Data("session_offsets", OffsetsOf(sessions, &Session::q), {"S+1"},
          "session s holds rows offsets[s] .. offsets[s+1]-1");
  ar.Data("session_id", ColumnOf(sessions, &Session::id), {"S"}, "session identifier");
  ar.Data("session_file", ColumnOf(sessions, &Session::file), {"S"},
          "log file, relative to the dataset");
  ar.Data("session_demonstrator", ColumnOf(sessions, &Session::demonstrator), {"S"},
          "demonstrator id");
  ar.Data("session_skill", ColumnOf(sessions, &Session::skill), {"S"},
          "skill label, empty when unknown");
  ar.Data("session_task", ColumnOf(sessions, &Session::task), {"S"}, "task name");
  ar.Data("session_notes", ColumnOf(sessions, &Session::notes), {"S"}, "free-text notes");
  // Written only when some session is rated, so that unrated datasets keep
  // their content hash.
  const bool rated = std::any_of(sessions.begin(), sessions.end(),
                                 [](const Session& s) { return std::isfinite(s.rating); });
  ar.OptionalData("session_rating", ColumnOf(sessions, &Session::rating), rated, {"S"},
                  "the manifest's numeric rating of each session (NaN: unrated); absent when no "
                  "session is rated");
  ar.Data("channel_names", channel_names, {"C"}, "channel names");
  ar.Data("channel_units", channel_units, {"C"}, "channel units");
  const auto or_nan = [this](const Eigen::VectorXd& v) {
    return [this, &v]() -> Eigen::VectorXd {
      return v.size() == channels() ? v
                                    : Eigen::VectorXd::Constant(
                                          channels(), std::numeric_limits<double>::quiet_NaN());
    };
  };
  ar.Data("channel_lower", WriteAs(lower, or_nan(lower)), {"C"},
          "lower limit per channel (NaN: none)");
  ar.Data("channel_upper", WriteAs(upper, or_nan(upper)), {"C"},
          "upper limit per channel (NaN: none)");
  ar.Data("channel_velocity_limit", WriteAs(velocity_limit, or_nan(velocity_limit)), {"C"},
          "velocity limit per channel (NaN: none)");
  ar.Meta("dataset_name", dataset_name, "the manifest's name");
  ar.Meta("robot_urdf", robot_urdf, "absolute path of the robot model, empty when none");
  ar.Meta("summary", summary, "one line on what the producing stage did");
  ar.Meta("processing", processing,
          "the producing stage's counts (samples kept, dropped and why)");
  ar.OptionalMeta("skill_levels", skill_levels,
                  "optional: the manifest's skill_levels, lowest first", !skill_levels.empty());
}

SchemaSpec Trajectories::Schema() { return DescribeFields<Trajectories>(); }

Artifact Trajectories::ToArtifact() const { return WriteFields(*this); }

Trajectories Trajectories::FromArtifact(const Artifact& a) { return ReadFields<Trajectories>(a); }

}  // namespace demoplan
