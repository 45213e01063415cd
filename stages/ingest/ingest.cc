#include "stages/ingest/ingest.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <regex>
#include <set>

#include <tbb/parallel_for.h>

#include "common/error.h"
#include "common/file_io.h"
#include "common/format.h"
#include "robot/robot_model.h"
#include "stages/ingest/hdf5_isolation.h"
#include "stages/ingest/input_file.h"
#include "stages/ingest/manifest.h"

namespace demoplan {
namespace {

namespace fs = std::filesystem;

// One session as its reader returned it, with the metadata it gets.
struct ReadSession {
  SessionLog log;
  std::string id, demonstrator, skill;
  ingest::LogFormat format = ingest::LogFormat::kCsv;
};

std::string Listed(const std::vector<std::string>& items) {
  std::string out = "[";
  for (std::size_t i = 0; i < items.size(); ++i) out += (i ? ", " : "") + Excerpt(items[i]);
  return out + "]";
}

// The place of sample `r`, channel column `c` of a log, for messages.
std::string SamplePlace(const ReadSession& s, long r, int c) {
  switch (s.format) {
    case ingest::LogFormat::kCsv: return Place(s.log.where, s.log.rows[r], c + 2);
    case ingest::LogFormat::kBag:
      return Place(s.log.where, s.log.rows[r]) + " (joint " + s.log.channels[c] + ")";
    default: return Place(s.log.where, r + 1, c + 1);
  }
}

// The place of channel column `c` in a log's channel names.
std::string ChannelPlace(const ReadSession& s, int c) {
  if (s.format == ingest::LogFormat::kCsv) return Place(s.log.where, 1, c + 2);
  return s.log.where + " (joint " + s.log.channels[c] + ")";
}

// A CSV session or HDF5 file read ahead of its turn (side by side with
// others), or the error reading it gave, raised when its turn comes.
struct ReadAhead {
  std::optional<SessionLog> log;
  std::optional<Hdf5Contents> hdf5;
  std::exception_ptr error;
};

// What ingest reads of an HDF5 entry: its demo, or every demo, and the
// operator masks.
Hdf5Request Hdf5RequestOf(const Manifest::Entry& entry) {
  Hdf5Request request;
  request.operators = true;
  if (entry.demo >= 0) {
    request.logs = {entry.demo};
  } else {
    request.all_logs = true;
  }
  return request;
}

// The sessions of one manifest entry: a CSV file or a bag is one, an HDF5
// file one per demo.
std::vector<ReadSession> ReadEntry(const Manifest& manifest, const Manifest::Entry& entry,
                                   const std::string& path,
                                   const std::vector<std::string>& bag_joints,
                                   const IngestOptions& options,
                                   std::vector<std::string>* skill_levels, ReadAhead* ahead) {
  const std::string stem = entry.id.empty() ? fs::path(entry.file).stem().string() : entry.id;
  std::vector<ReadSession> out;
  const ingest::LogFormat format = ingest::FormatOf(path);
  if (format == ingest::LogFormat::kHdf5) {
    if (ahead != nullptr && ahead->error) std::rethrow_exception(ahead->error);
    Hdf5Contents contents = ahead != nullptr && ahead->hdf5
                                ? std::move(*ahead->hdf5)
                                : ReadHdf5Isolated(path, Hdf5RequestOf(entry), options);
    const std::vector<int> demos = entry.demo >= 0 ? std::vector<int>{entry.demo} : contents.demos;
    // robomimic's mask/<level>_operator_<k>: who gave each demo, and how
    // skilled the dataset's authors rated them.
    const std::map<int, Hdf5Operator>& operators = contents.operators;
    std::vector<SessionLog>& logs = contents.logs;
    for (std::size_t i = 0; i < demos.size(); ++i) {
      ReadSession s;
      s.format = format;
      s.log = std::move(logs[i]);
      s.id = entry.demo >= 0 && !entry.id.empty() ? entry.id
                                                  : stem + "/demo_" + std::to_string(demos[i]);
      s.demonstrator = entry.demonstrator;
      s.skill = entry.skill;
      if (const auto it = operators.find(demos[i]); it != operators.end()) {
        if (s.demonstrator.empty()) s.demonstrator = it->second.name;
        if (s.skill.empty()) {
          s.skill = it->second.level;
          if (skill_levels->empty()) *skill_levels = kRobomimicLevels;
          if (std::find(skill_levels->begin(), skill_levels->end(), s.skill) == skill_levels->end()) {
            throw InputError(path + ":mask/" + it->second.name,
                             "operator level '" + Excerpt(s.skill) + "' is not one of skill_levels");
          }
        }
      }
      if (s.demonstrator.empty()) {
        throw InputError(entry.place, entry.what + ".demonstrator is missing (and no "
                                      "mask/<level>_operator_<k> of " + entry.file +
                                      " lists data/demo_" + std::to_string(demos[i]) + ")");
      }
      out.push_back(std::move(s));
    }
    return out;
  }
  if (entry.demonstrator.empty()) {
    throw InputError(entry.place, entry.what + ".demonstrator is missing");
  }
  ReadSession s;
  s.format = format;
  s.id = stem;
  s.demonstrator = entry.demonstrator;
  s.skill = entry.skill;
  if (format == ingest::LogFormat::kBag) {
    s.log = ReadBagSession(path, entry.topic.empty() ? manifest.topic : entry.topic, bag_joints,
                           options);
  } else if (ahead != nullptr && ahead->error) {
    std::rethrow_exception(ahead->error);
  } else if (ahead != nullptr && ahead->log) {
    s.log = std::move(*ahead->log);
  } else {
    s.log = ReadCsvSession(path, options);
  }
  out.push_back(std::move(s));
  return out;
}

// Checks every value against the robot's joint limits.
long CheckJointLimits(const Trajectories& out, const std::vector<ReadSession>& reads,
                      const std::vector<std::vector<int>>& column_of, const IngestOptions& options,
                      Reporter& reporter) {
  long violations = 0;
  for (std::size_t si = 0; si < out.sessions.size(); ++si) {
    const Session& s = out.sessions[si];
    for (long r = 0; r < s.q.rows(); ++r) {
      for (int k = 0; k < out.channels(); ++k) {
        const double v = s.q(r, k);
        const double beyond = std::max(out.lower[k] - v, v - out.upper[k]);
        if (!(beyond > options.limit_tolerance)) continue;
        const std::string place = SamplePlace(reads[si], r, column_of[si][k]);
        const std::string message =
            out.channel_names[k] + " = " + Significant(v) + " is outside its joint limits [" +
            Significant(out.lower[k]) + ", " + Significant(out.upper[k]) + "] by " + Significant(beyond) +
            ", more than ingest.limit_tolerance = " + Significant(options.limit_tolerance);
        if (options.limit_violation == "error") {
          throw InputError(place, message + " (set ingest.limit_violation=warn to accept)");
        }
        if (violations++ == 0) reporter.Warn(place + ": " + message);
      }
    }
  }
  if (violations > 1) {
    reporter.Warn(WithThousands(violations) + " values in all lie outside the joint limits");
  }
  return violations;
}

}  // namespace

namespace {

// ingest.demonstrator_pattern is empty or a regular expression.
bool CheckRegex(const std::string& pattern, std::string* error) {
  if (pattern.empty()) return true;
  try {
    const std::regex compiled(pattern);
    return true;
  } catch (const std::regex_error& e) {
    return OptionRule(false, error, "ingest.demonstrator_pattern = " + pattern +
                                        " is not a regular expression: " + e.what());
  }
}

}  // namespace

bool IngestOptions::Check(std::string* error) const {
  return IngestParams().Check(*this, error) &&
         OptionRule(!hdf5_key.empty(), error,
                    "ingest.hdf5_key is empty: name the observation that holds the channels") &&
         CheckRegex(demonstrator_pattern, error);
}

const ParamTable<IngestOptions>& IngestParams() {
  static const ParamTable<IngestOptions> table =
      ParamTable<IngestOptions>("ingest")
          .String("hdf5_key", &IngestOptions::hdf5_key,
                  "HDF5 sessions: the observation data/demo_<i>/obs/<key> holding the channels; auto: "
                  "robot0_joint_pos, joint_pos, joint_positions, qpos, joint_states, the first "
                  "present")
          .String("hdf5_time_key", &IngestOptions::hdf5_time_key,
                  "HDF5 sessions: the observation with time stamps (s); empty: uniform at "
                  "ingest.hdf5_rate_hz")
          .Double("hdf5_rate_hz", &IngestOptions::hdf5_rate_hz, 1e-3, 1e6,
                  "HDF5 sessions without time stamps: the logging rate (Hz)")
          .Double("hdf5_read_s", &IngestOptions::hdf5_read_s, 0.05, 1e6,
                  "HDF5 sessions: how long reading one file may take (s, per 100 MB of it)")
          .Int("hdf5_read_mb", &IngestOptions::hdf5_read_mb, 64, 1 << 20,
               "HDF5 sessions: the memory the reading of one file may use (MB)")
          .String("demonstrator_pattern", &IngestOptions::demonstrator_pattern,
                  "datasets without dataset.yaml: a regular expression whose first group (or "
                  "match) in a file name is the demonstrator; empty: one per file")
          .Int("min_samples", &IngestOptions::min_samples, 2, 1e9,
               "a session with fewer samples is refused")
          .Choice("limit_violation", &IngestOptions::limit_violation, {"error", "warn"},
                  "values beyond the robot's joint limits: refuse the dataset or warn")
          .Double("limit_tolerance", &IngestOptions::limit_tolerance, 0, 1e3,
                  "how far beyond a joint limit a value may lie (channel units)")
          .Int("max_file_mb", &IngestOptions::max_file_mb, 1, 1 << 20,
               "the largest file read (manifest, session, robot model), MB")
          .Int("max_samples", &IngestOptions::max_samples, 2, 2e9,
               "the most samples one session may hold")
          .Int("max_channels", &IngestOptions::max_channels, 1, 1e6,
               "the most channels a session may have");
  return table;
}

std::vector<std::string> IngestInputFiles(const std::string& dataset_dir,
                                          const IngestOptions& options,
                                          const std::vector<std::string>& allow_read) {
  const Manifest manifest = ReadManifest(dataset_dir, options, allow_read);
  const std::string folder = DatasetFolder(dataset_dir);
  std::vector<std::string> files;
  if (!manifest.inferred) {
    files.push_back(ConfinedFile(manifest.path, {folder}, "dataset manifest", "", "the dataset folder"));
  }
  for (const auto& entry : manifest.sessions) {
    files.push_back(SessionPath(folder, entry.file, Place(manifest.path, entry.line)));
  }
  if (!manifest.robot_urdf.empty()) files.push_back(manifest.robot_urdf);
  std::sort(files.begin(), files.end());
  files.erase(std::unique(files.begin(), files.end()), files.end());
  return files;
}


namespace {

// The robot model the channels read, with its joints only (collision
// meshes are the safe-set stage's to load); every joint the manifest maps
// a channel to must be one of its joints. Empty without a model.
std::optional<RobotModel> LoadJointModel(const Manifest& manifest, const std::string& folder,
                                         const std::vector<std::string>& allow_read, const IngestOptions& options) {
  if (manifest.robot_urdf.empty()) return std::nullopt;
  RobotLoadOptions load;
  load.roots = RobotModelRoots(folder, allow_read);
  load.collision = false;
  load.max_file_bytes = ingest::MaxFileBytes(options);
  std::optional<RobotModel> robot = RobotModel::Load(manifest.robot_urdf, load);
  for (std::size_t k = 0; k < manifest.joints.size(); ++k) {
    if (robot->JointIndex(manifest.joints[k]) < 0) {
      throw InputError(manifest.channel_places[k],
                       "channel '" + Excerpt(manifest.channels[k]) + "' names no joint of robot '" +
                           robot->name() + "' (" + fs::path(manifest.robot_urdf).filename().string() +
                           "); map it with `joint: NAME`");
    }
  }
  return robot;
}

// What the dataset's channels are, as far as the manifest and the sessions
// read so far settle it.
struct DatasetChannels {
  std::vector<std::string> joints;  // the robot joint each channel reads
  bool known = false;
  std::string source;  // where they were declared or first seen
};

// The sessions read so far, in manifest order.
struct SessionsRead {
  std::vector<ReadSession> reads;
  std::vector<std::vector<int>> column_of_session;  // per session: the log's column of each channel
  std::set<std::string> ids;
  std::set<std::string> hdf5_keys;  // file and key, reported once
  long samples = 0;
};

// Reads the CSV sessions and HDF5 files of entries [begin, begin + batch)
// side by side (an HDF5 file in a child process of its own), keeping each
// one's log or error for its turn.
void ReadAheadBatch(const Manifest& manifest, const std::string& folder, const IngestOptions& options,
                    std::size_t begin, std::size_t batch, std::vector<ReadAhead>* ahead) {
  const std::size_t end = std::min(manifest.sessions.size(), begin + batch);
  tbb::parallel_for(begin, end, [&](std::size_t i) {
    const auto& entry = manifest.sessions[i];
    try {
      const std::string path = SessionPath(folder, entry.file, Place(manifest.path, entry.line));
      const ingest::LogFormat format = ingest::FormatOf(path);
      if (format == ingest::LogFormat::kCsv) (*ahead)[i].log = ReadCsvSession(path, options);
      if (format == ingest::LogFormat::kHdf5) {
        (*ahead)[i].hdf5 = ReadHdf5Isolated(path, Hdf5RequestOf(entry), options);
      }
    } catch (...) {
      (*ahead)[i].error = std::current_exception();
    }
  });
}

// Names the log's channels and, while the dataset's are not yet known,
// takes them from it. HDF5 observations carry no names: the manifest's,
// or the robot's joints in order, apply. The bag reader returns the
// joints asked for, in that order.
void SettleChannels(const Manifest& manifest, const Manifest::Entry& entry, const RobotModel* robot,
                    ReadSession* read, DatasetChannels* channels, Trajectories* out) {
  SessionLog& log = read->log;
  if (read->format == ingest::LogFormat::kHdf5) {
    if (!channels->known && robot != nullptr && log.values.cols() == robot->dof()) {
      out->channel_names = robot->joint_names();
      out->channel_units.assign(robot->dof(), "rad");
      channels->joints = out->channel_names;
      channels->known = true;
      channels->source = manifest.robot_urdf;
    }
    if (!channels->known) {
      throw InputError(manifest.path,
                       "an HDF5 session (" + entry.file + ") needs the channels declared in the manifest");
    }
    if (log.values.cols() != static_cast<long>(out->channel_names.size())) {
      throw InputError(log.where, "holds " + std::to_string(log.values.cols()) + " channels, " + channels->source +
                                      " declares " + std::to_string(out->channel_names.size()));
    }
    log.channels = out->channel_names;
  } else if (read->format == ingest::LogFormat::kBag && !channels->joints.empty()) {
    log.channels = out->channel_names.empty() ? channels->joints : out->channel_names;
  }
  if (!channels->known) {
    out->channel_names = log.channels;
    out->channel_units.assign(log.channels.size(), "");
    if (channels->joints.empty()) channels->joints = log.channels;
    channels->known = true;
    channels->source = log.where;
  }
}

// The log's column of each of the dataset's channels; a channel the
// dataset lacks, or one the log lacks, is an input error.
std::vector<int> ColumnsOfChannels(const Manifest& manifest, const ReadSession& read,
                                   const std::vector<std::string>& channel_names, const std::string& source) {
  const SessionLog& log = read.log;
  std::vector<int> column_of(channel_names.size(), -1);
  for (std::size_t c = 0; c < log.channels.size(); ++c) {
    const auto it = std::find(channel_names.begin(), channel_names.end(), log.channels[c]);
    if (it == channel_names.end()) {
      if (manifest.has_channels) {
        throw InputError(ChannelPlace(read, c),
                         "unknown channel '" + Excerpt(log.channels[c]) +
                             (manifest.inferred ? "': the inferred manifest has the first log's channels " +
                                                      Listed(channel_names)
                                                : std::string("': dataset.yaml declares no such channel")));
      }
      throw InputError(ChannelPlace(read, c), "channel sets differ between sessions: '" + Excerpt(log.channels[c]) +
                                                  "' is not in " + source);
    }
    column_of[it - channel_names.begin()] = static_cast<int>(c);
  }
  for (std::size_t k = 0; k < column_of.size(); ++k) {
    if (column_of[k] < 0) {
      throw InputError(read.format == ingest::LogFormat::kCsv ? Place(log.where, 1) : log.where,
                       "channel sets differ between sessions: this session lacks '" + channel_names[k] +
                           "', which " +
                           (manifest.has_channels ? std::string("dataset.yaml declares") : source + " has"));
    }
  }
  return column_of;
}

// The session in the dataset's channel order, time from 0.
Session MakeSession(const ReadSession& read, const Manifest::Entry& entry, const std::vector<int>& column_of) {
  const SessionLog& log = read.log;
  Session s;
  s.id = read.id;
  s.file = entry.file;
  s.demonstrator = read.demonstrator;
  s.skill = read.skill;
  s.rating = entry.rating;
  s.task = entry.task;
  s.notes = entry.notes;
  s.time_s = log.time_s.array() - log.time_s[0];
  s.q.resize(log.values.rows(), column_of.size());
  for (std::size_t k = 0; k < column_of.size(); ++k) s.q.col(k) = log.values.col(column_of[k]);
  return s;
}

// One session of the entry at `mention`: its notes and channels reported,
// mapped onto the dataset's channels, checked and added.
void AddSession(const Manifest& manifest, const Manifest::Entry& entry, const std::string& path,
                const std::string& mention, const RobotModel* robot, const IngestOptions& options,
                Reporter& reporter, ReadSession read, DatasetChannels* channels, SessionsRead* sessions,
                Trajectories* out) {
  const SessionLog& log = read.log;
  for (const auto& note : log.notes) reporter.Warn(note);
  if (read.format == ingest::LogFormat::kHdf5 && options.hdf5_key == "auto" &&
      sessions->hdf5_keys.insert(path + log.where.substr(log.where.rfind('/'))).second) {
    reporter.Info(entry.file + ": channels from " + log.where.substr(path.size() + 1) +
                  " and its like (ingest.hdf5_key = auto)");
  }
  SettleChannels(manifest, entry, robot, &read, channels, out);
  std::vector<int> column_of = ColumnsOfChannels(manifest, read, out->channel_names, channels->source);
  if (log.values.rows() < options.min_samples) {
    throw InputError(log.where, "session has " + std::to_string(log.values.rows()) +
                                    " samples, fewer than ingest.min_samples = " + std::to_string(options.min_samples));
  }
  if (!sessions->ids.insert(read.id).second) {
    throw InputError(mention, "session id '" + Excerpt(read.id) + "' is used twice");
  }
  Session s = MakeSession(read, entry, column_of);
  sessions->samples += s.q.rows();
  out->sessions.push_back(std::move(s));
  sessions->column_of_session.push_back(std::move(column_of));
  sessions->reads.push_back(std::move(read));
}

// Every session of the manifest, in its order. CSV sessions and HDF5
// files are read on every core a batch ahead of the loop, which takes
// them (and their errors) in manifest order.
SessionsRead ReadSessions(const Manifest& manifest, const std::string& folder, const RobotModel* robot,
                          const IngestOptions& options, Reporter& reporter, DatasetChannels* channels,
                          Trajectories* out) {
  // Bags name their joints: the manifest's, else the robot's in its order,
  // else the first message's.
  const std::vector<std::string> bag_joints =
      !channels->joints.empty() ? channels->joints
                                : robot != nullptr ? robot->joint_names() : std::vector<std::string>{};
  SessionsRead sessions;
  const std::size_t batch = 64;
  std::vector<ReadAhead> ahead(manifest.sessions.size());
  for (std::size_t i = 0; i < manifest.sessions.size(); ++i) {
    const auto& entry = manifest.sessions[i];
    reporter.Progress(static_cast<double>(i) / manifest.sessions.size(), "reading " + entry.file);
    if (reporter.Cancelled()) throw Cancelled();
    if (i % batch == 0) ReadAheadBatch(manifest, folder, options, i, batch, &ahead);
    const std::string mention = Place(manifest.path, entry.line);
    const std::string path = SessionPath(folder, entry.file, mention);
    for (ReadSession& read : ReadEntry(manifest, entry, path, bag_joints, options, &out->skill_levels, &ahead[i])) {
      AddSession(manifest, entry, path, mention, robot, options, reporter, std::move(read), channels, &sessions, out);
    }
  }
  return sessions;
}

// The joint limits of each channel (NaN without a robot model), and the
// values beyond them: every channel reads a joint of the robot.
long ApplyJointLimits(const RobotModel* robot, const DatasetChannels& channels, const SessionsRead& sessions,
                      const IngestOptions& options, Reporter& reporter, Trajectories* out) {
  const int count = out->channels();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  out->lower = Eigen::VectorXd::Constant(count, nan);
  out->upper = Eigen::VectorXd::Constant(count, nan);
  out->velocity_limit = Eigen::VectorXd::Constant(count, nan);
  if (robot == nullptr) return 0;
  for (int k = 0; k < count; ++k) {
    const int j = robot->JointIndex(channels.joints[k]);
    if (j < 0) {
      throw InputError(channels.source, "channel '" + Excerpt(out->channel_names[k]) + "' names no joint of robot '" +
                                            robot->name() +
                                            "'; declare the channels in dataset.yaml and map it with `joint: NAME`");
    }
    out->lower[k] = robot->lower()[j];
    out->upper[k] = robot->upper()[j];
    out->velocity_limit[k] = robot->velocity_limit()[j];
  }
  return CheckJointLimits(*out, sessions.reads, sessions.column_of_session, options, reporter);
}

// The processing record and the one-line summary.
void Summarise(const Manifest& manifest, long samples, long limit_violations, bool channels_are_joints,
               Trajectories* out) {
  const int channels = out->channels();
  std::set<std::string> demonstrators;
  for (const auto& s : out->sessions) demonstrators.insert(s.demonstrator);
  out->processing = {{"sessions", out->sessions.size()},
                     {"demonstrators", demonstrators.size()},
                     {"samples", samples},
                     {"channels", channels},
                     {"channels_are_joints", channels_are_joints},
                     {"limit_violations", limit_violations}};
  const auto counted = [](std::size_t n, const std::string& noun) {
    return Counted(static_cast<long long>(n), noun, noun + "s");
  };
  out->summary = "read " + counted(out->sessions.size(), "session") + " from " +
                 counted(demonstrators.size(), "demonstrator") + ": " + counted(samples, "sample") + " of " +
                 counted(channels, "channel") +
                 (manifest.robot_urdf.empty()
                      ? ", no robot model"
                      : ", joint limits from " + fs::path(manifest.robot_urdf).filename().string()) +
                 (limit_violations > 0 ? ", " + WithThousands(limit_violations) + " values beyond the joint limits"
                                       : "");
}

}  // namespace

Trajectories IngestDataset(const std::string& dataset_dir, const IngestOptions& options,
                           Reporter& reporter, const std::vector<std::string>& allow_read) {
  const Manifest manifest = ReadManifest(dataset_dir, options, allow_read);
  const std::string folder = DatasetFolder(dataset_dir);
  Trajectories out;
  out.dataset_name = manifest.name;
  out.channel_names = manifest.channels;
  out.channel_units = manifest.units;
  out.robot_urdf = manifest.robot_urdf;
  out.skill_levels = manifest.skill_levels;
  const std::optional<RobotModel> robot = LoadJointModel(manifest, folder, allow_read, options);
  const RobotModel* joints_of = robot ? &*robot : nullptr;
  DatasetChannels channels{manifest.joints, manifest.has_channels, manifest.path};
  const SessionsRead sessions = ReadSessions(manifest, folder, joints_of, options, reporter, &channels, &out);
  const long limit_violations = ApplyJointLimits(joints_of, channels, sessions, options, reporter, &out);
  Summarise(manifest, sessions.samples, limit_violations, robot.has_value(), &out);
  reporter.Progress(1.0, "read " + std::to_string(out.sessions.size()) + " sessions");
  return out;
}

}  // namespace demoplan
