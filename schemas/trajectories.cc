#include "schemas/trajectories.h"

#include <cmath>

#include "schemas/error.h"
#include "schemas/schema.h"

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

Artifact Trajectories::ToArtifact() const {
  Artifact a(kType, CurrentSchemaVersion(kType));
  const int n = TotalSamples();
  Eigen::VectorXd time(n);
  int row = 0;
  std::vector<std::string> ids, files, demonstrators, skills, tasks, notes;
  std::vector<double> ratings;
  bool rated = false;
  for (const auto& s : sessions) {
    ratings.push_back(s.rating);
    rated = rated || std::isfinite(s.rating);
    time.segment(row, s.time_s.size()) = s.time_s;
    row += static_cast<int>(s.time_s.size());
    ids.push_back(s.id);
    files.push_back(s.file);
    demonstrators.push_back(s.demonstrator);
    skills.push_back(s.skill);
    tasks.push_back(s.task);
    notes.push_back(s.notes);
  }
  a.PutVector("time", time);
  a.PutMatrix("q", Stacked());
  const auto offsets = SessionOffsets();
  a.PutInts("session_offsets", std::vector<std::int64_t>(offsets.begin(), offsets.end()));
  a.PutStrings("session_id", ids);
  a.PutStrings("session_file", files);
  a.PutStrings("session_demonstrator", demonstrators);
  a.PutStrings("session_skill", skills);
  a.PutStrings("session_task", tasks);
  a.PutStrings("session_notes", notes);
  // Written only when some session is rated, so that unrated datasets keep
  // their content hash.
  if (rated) a.PutDoubles("session_rating", ratings);
  a.PutStrings("channel_names", channel_names);
  a.PutStrings("channel_units", channel_units);
  const auto or_nan = [this](const Eigen::VectorXd& v) {
    return v.size() == channels() ? v
                                  : Eigen::VectorXd::Constant(
                                        channels(), std::numeric_limits<double>::quiet_NaN());
  };
  a.PutVector("channel_lower", or_nan(lower));
  a.PutVector("channel_upper", or_nan(upper));
  a.PutVector("channel_velocity_limit", or_nan(velocity_limit));
  a.meta()["dataset_name"] = dataset_name;
  a.meta()["robot_urdf"] = robot_urdf;
  a.meta()["summary"] = summary;
  a.meta()["processing"] = processing;
  if (!skill_levels.empty()) a.meta()["skill_levels"] = skill_levels;
  return a;
}

Trajectories Trajectories::FromArtifact(const Artifact& a) {
  if (a.type() != kType) {
    throw InputError(a.source(), "is a '" + a.type() + "' artifact, expected 'trajectories'");
  }
  Trajectories t;
  t.dataset_name = a.meta().value("dataset_name", "");
  t.robot_urdf = a.meta().value("robot_urdf", "");
  t.summary = a.meta().value("summary", "");
  t.processing = a.meta().value("processing", nlohmann::json::object());
  t.skill_levels = a.meta().value("skill_levels", std::vector<std::string>{});
  t.channel_names = a.GetStrings("channel_names");
  t.channel_units = a.GetStrings("channel_units");
  t.lower = a.GetVector("channel_lower");
  t.upper = a.GetVector("channel_upper");
  t.velocity_limit = a.GetVector("channel_velocity_limit");
  const Eigen::VectorXd time = a.GetVector("time");
  const Eigen::MatrixXd q = a.GetMatrix("q");
  const auto offsets = a.GetInts("session_offsets");
  const auto ids = a.GetStrings("session_id");
  const auto files = a.GetStrings("session_file");
  const auto demonstrators = a.GetStrings("session_demonstrator");
  const auto skills = a.GetStrings("session_skill");
  const auto tasks = a.GetStrings("session_task");
  const auto notes = a.GetStrings("session_notes");
  const auto ratings = a.Has("session_rating") ? a.GetDoubles("session_rating") : std::vector<double>{};
  if (offsets.empty() || offsets.front() != 0 || offsets.back() != q.rows()) {
    throw InputError(a.source(), "session_offsets do not cover the samples");
  }
  for (std::size_t s = 0; s + 1 < offsets.size(); ++s) {
    if (offsets[s + 1] < offsets[s]) {
      throw InputError(a.source(), "session_offsets are not increasing");
    }
    Session session;
    session.id = ids[s];
    session.file = files[s];
    session.demonstrator = demonstrators[s];
    session.skill = skills[s];
    session.task = tasks[s];
    session.notes = notes[s];
    if (!ratings.empty()) session.rating = ratings[s];
    const auto begin = offsets[s], count = offsets[s + 1] - offsets[s];
    session.time_s = time.segment(begin, count);
    session.q = q.middleRows(begin, count);
    t.sessions.push_back(std::move(session));
  }
  return t;
}

}  // namespace demoplan
