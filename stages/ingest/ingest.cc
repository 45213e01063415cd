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
#include "stages/ingest/hdf5_isolation.h"
#include "stages/ingest/input_file.h"
#include "stages/ingest/manifest.h"
#include "robot/robot_model.h"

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

// The sessions of one manifest entry: a CSV file or a bag is one, an HDF5
// file one per demo.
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
  // The robot joint each channel reads.
  std::vector<std::string> joints = manifest.joints;

  std::optional<RobotModel> robot;
  if (!manifest.robot_urdf.empty()) {
    // Only the joints are needed here: collision meshes are the safe-set
    // stage's to load.
    RobotLoadOptions load;
    load.roots = RobotModelRoots(folder, allow_read);
    load.collision = false;
    load.max_file_bytes = ingest::MaxFileBytes(options);
    robot = RobotModel::Load(manifest.robot_urdf, load);
    for (std::size_t k = 0; k < joints.size(); ++k) {
      if (robot->JointIndex(joints[k]) < 0) {
        throw InputError(manifest.channel_places[k],
                         "channel '" + Excerpt(manifest.channels[k]) + "' names no joint of robot '" +
                             robot->name() + "' (" + fs::path(manifest.robot_urdf).filename().string() +
                             "); map it with `joint: NAME`");
      }
    }
  }
  // Bags name their joints: the manifest's, else the robot's in its order,
  // else the first message's.
  const std::vector<std::string> bag_joints =
      !joints.empty() ? joints : robot ? robot->joint_names() : std::vector<std::string>{};
  bool channels_known = manifest.has_channels;
  std::string channel_source = manifest.path;

  std::vector<ReadSession> reads;
  std::vector<std::vector<int>> column_of_session;
  std::set<std::string> ids;
  std::set<std::string> hdf5_keys;  // file and key, reported once
  std::size_t done = 0;
  long samples = 0;
  // CSV sessions and HDF5 files are read on every core (an HDF5 file in a
  // child process of its own), a batch ahead of the loop below, which takes
  // them (and their errors) in manifest order as before.
  const std::size_t batch = 64;
  std::vector<ReadAhead> ahead(manifest.sessions.size());
  const auto read_ahead = [&](std::size_t begin) {
    const std::size_t end = std::min(manifest.sessions.size(), begin + batch);
    tbb::parallel_for(begin, end, [&](std::size_t i) {
      const auto& entry = manifest.sessions[i];
      try {
        const std::string path = SessionPath(folder, entry.file, Place(manifest.path, entry.line));
        const ingest::LogFormat format = ingest::FormatOf(path);
        if (format == ingest::LogFormat::kCsv) ahead[i].log = ReadCsvSession(path, options);
        if (format == ingest::LogFormat::kHdf5) {
          ahead[i].hdf5 = ReadHdf5Isolated(path, Hdf5RequestOf(entry), options);
        }
      } catch (...) {
        ahead[i].error = std::current_exception();
      }
    });
  };
  for (std::size_t i = 0; i < manifest.sessions.size(); ++i) {
    const auto& entry = manifest.sessions[i];
    reporter.Progress(static_cast<double>(done++) / manifest.sessions.size(),
                      "reading " + entry.file);
    if (reporter.Cancelled()) throw Cancelled();
    if (i % batch == 0) read_ahead(i);
    const std::string mention = Place(manifest.path, entry.line);
    const std::string path = SessionPath(folder, entry.file, mention);
    for (ReadSession& read :
         ReadEntry(manifest, entry, path, bag_joints, options, &out.skill_levels, &ahead[i])) {
      SessionLog& log = read.log;
      for (const auto& note : log.notes) reporter.Warn(note);
      if (read.format == ingest::LogFormat::kHdf5 && options.hdf5_key == "auto" &&
          hdf5_keys.insert(path + log.where.substr(log.where.rfind('/'))).second) {
        reporter.Info(entry.file + ": channels from " + log.where.substr(path.size() + 1) +
                      " and its like (ingest.hdf5_key = auto)");
      }
      if (read.format == ingest::LogFormat::kHdf5) {
        // HDF5 observations carry no channel names: the manifest's, or the
        // robot's joints in order, apply.
        if (!channels_known && robot && log.values.cols() == robot->dof()) {
          out.channel_names = robot->joint_names();
          out.channel_units.assign(robot->dof(), "rad");
          joints = out.channel_names;
          channels_known = true;
          channel_source = manifest.robot_urdf;
        }
        if (!channels_known) {
          throw InputError(manifest.path, "an HDF5 session (" + entry.file +
                                              ") needs the channels declared in the manifest");
        }
        if (log.values.cols() != static_cast<long>(out.channel_names.size())) {
          throw InputError(log.where, "holds " + std::to_string(log.values.cols()) +
                                          " channels, " + channel_source + " declares " +
                                          std::to_string(out.channel_names.size()));
        }
        log.channels = out.channel_names;
      } else if (read.format == ingest::LogFormat::kBag && !joints.empty()) {
        // The bag reader returns the joints asked for, in that order.
        log.channels = out.channel_names.empty() ? joints : out.channel_names;
      }
      if (!channels_known) {
        out.channel_names = log.channels;
        out.channel_units.assign(log.channels.size(), "");
        if (joints.empty()) joints = log.channels;
        channels_known = true;
        channel_source = log.where;
      }
      // Map the log's columns onto the dataset's channel order.
      std::vector<int> column_of(out.channel_names.size(), -1);
      for (std::size_t c = 0; c < log.channels.size(); ++c) {
        const auto it = std::find(out.channel_names.begin(), out.channel_names.end(),
                                  log.channels[c]);
        if (it == out.channel_names.end()) {
          if (manifest.has_channels) {
            throw InputError(ChannelPlace(read, c),
                             "unknown channel '" + Excerpt(log.channels[c]) +
                                 (manifest.inferred
                                      ? "': the inferred manifest has the first log's channels " +
                                            Listed(out.channel_names)
                                      : std::string("': dataset.yaml declares no such channel")));
          }
          throw InputError(ChannelPlace(read, c),
                           "channel sets differ between sessions: '" + Excerpt(log.channels[c]) +
                               "' is not in " + channel_source);
        }
        column_of[it - out.channel_names.begin()] = static_cast<int>(c);
      }
      for (std::size_t k = 0; k < column_of.size(); ++k) {
        if (column_of[k] < 0) {
          throw InputError(read.format == ingest::LogFormat::kCsv ? Place(log.where, 1) : log.where,
                           "channel sets differ between sessions: this session lacks '" +
                               out.channel_names[k] + "', which " +
                               (manifest.has_channels ? std::string("dataset.yaml declares")
                                                      : channel_source + " has"));
        }
      }
      if (log.values.rows() < options.min_samples) {
        throw InputError(log.where, "session has " + std::to_string(log.values.rows()) +
                                        " samples, fewer than ingest.min_samples = " +
                                        std::to_string(options.min_samples));
      }
      if (!ids.insert(read.id).second) {
        throw InputError(mention, "session id '" + Excerpt(read.id) + "' is used twice");
      }
      Session s;
      s.id = read.id;
      s.file = entry.file;
      s.demonstrator = read.demonstrator;
      s.skill = read.skill;
      s.rating = entry.rating;
      s.task = entry.task;
      s.notes = entry.notes;
      s.time_s = log.time_s.array() - log.time_s[0];
      s.q.resize(log.values.rows(), out.channel_names.size());
      for (std::size_t k = 0; k < column_of.size(); ++k) s.q.col(k) = log.values.col(column_of[k]);
      samples += s.q.rows();
      out.sessions.push_back(std::move(s));
      column_of_session.push_back(std::move(column_of));
      reads.push_back(std::move(read));
    }
  }

  // Joint limits: every channel reads a joint of the robot.
  const int channels = out.channels();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  out.lower = Eigen::VectorXd::Constant(channels, nan);
  out.upper = Eigen::VectorXd::Constant(channels, nan);
  out.velocity_limit = Eigen::VectorXd::Constant(channels, nan);
  long limit_violations = 0;
  bool channels_are_joints = false;
  if (robot) {
    channels_are_joints = true;
    for (int k = 0; k < channels; ++k) {
      const int j = robot->JointIndex(joints[k]);
      if (j < 0) {
        throw InputError(channel_source, "channel '" + Excerpt(out.channel_names[k]) +
                                             "' names no joint of robot '" + robot->name() +
                                             "'; declare the channels in dataset.yaml and map it "
                                             "with `joint: NAME`");
      }
      out.lower[k] = robot->lower()[j];
      out.upper[k] = robot->upper()[j];
      out.velocity_limit[k] = robot->velocity_limit()[j];
    }
    limit_violations = CheckJointLimits(out, reads, column_of_session, options, reporter);
  }
  std::set<std::string> demonstrators;
  for (const auto& s : out.sessions) demonstrators.insert(s.demonstrator);
  out.processing = {{"sessions", out.sessions.size()},
                    {"demonstrators", demonstrators.size()},
                    {"samples", samples},
                    {"channels", channels},
                    {"channels_are_joints", channels_are_joints},
                    {"limit_violations", limit_violations}};
  const auto counted = [](std::size_t n, const std::string& noun) {
    return Counted(static_cast<long long>(n), noun, noun + "s");
  };
  out.summary = "read " + counted(out.sessions.size(), "session") + " from " +
                counted(demonstrators.size(), "demonstrator") + ": " + counted(samples, "sample") +
                " of " + counted(channels, "channel") +
                (manifest.robot_urdf.empty()
                     ? ", no robot model"
                     : ", joint limits from " + fs::path(manifest.robot_urdf).filename().string()) +
                (limit_violations > 0
                     ? ", " + WithThousands(limit_violations) + " values beyond the joint limits"
                     : "");
  reporter.Progress(1.0, "read " + std::to_string(out.sessions.size()) + " sessions");
  return out;
}

}  // namespace demoplan
