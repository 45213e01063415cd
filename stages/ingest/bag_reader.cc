// ROS 1 bags of sensor_msgs/JointState, read through rosbag_storage
// (bag_file.cc). Joints are matched by name; a session's time is the
// messages' header stamps, or the bag's receive times where the stamps are
// absent or do not increase.

#include <algorithm>
#include <cmath>
#include <set>

#include "common/error.h"
#include "common/file_io.h"
#include "common/format.h"
#include "stages/ingest/bag_file.h"
#include "stages/ingest/ingest.h"
#include "stages/ingest/input_file.h"

namespace demoplan {
namespace {

constexpr const char* kJointState = "sensor_msgs/JointState";

std::string TopicList(const std::vector<BagTopic>& topics) {
  std::string out;
  for (const auto& t : topics) {
    out += (out.empty() ? "" : ", ") + Excerpt(t.name) + " (" + Excerpt(t.type) + ", " +
           Counted(t.messages, "message", "messages") + ")";
    if (out.size() > 400) return out + ", ...";
  }
  return out;
}

std::string Names(const std::set<std::string>& names) {
  std::string out;
  for (const auto& n : names) {
    out += (out.empty() ? "" : ", ") + Excerpt(n);
    if (out.size() > 300) return out + ", ...";
  }
  return out;
}

// The bag's topic, checked to carry JointState messages.
void CheckTopic(const std::string& path, const std::string& topic, const IngestOptions& options) {
  const std::vector<BagTopic> topics = BagTopics(path, options);
  if (topics.empty()) throw InputError(path, "the bag holds no messages");
  const auto it = std::find_if(topics.begin(), topics.end(),
                               [&](const BagTopic& t) { return t.name == topic; });
  if (it == topics.end()) {
    throw InputError(path, "has no topic " + Excerpt(topic) + " (the manifest's `topic:`); it holds " +
                               TopicList(topics));
  }
  if (it->type != kJointState) {
    throw InputError(path + ":" + topic, "carries " + Excerpt(it->type) + " messages, expected " +
                                             kJointState);
  }
  if (it->messages == 0) throw InputError(path + ":" + topic, "holds no messages");
}

}  // namespace

std::vector<BagTopic> BagTopics(const std::string& path, const IngestOptions& options) {
  ingest::CheckSessionFileSize(path, options);
  std::vector<BagTopic> out;
  for (auto& t : ingest::ListBagTopics(path, ingest::MaxFileBytes(options))) {
    out.push_back({std::move(t.name), std::move(t.type), t.messages});
  }
  return out;
}

std::vector<std::string> BagJointNames(const std::string& path, const std::string& topic,
                                       const IngestOptions& options) {
  CheckTopic(path, topic, options);
  std::vector<std::string> names;
  ingest::ForEachJointState(path, topic, ingest::MaxFileBytes(options), options.max_channels,
                            [&](const ingest::JointStateMessage& m) {
                              names = m.name;
                              return names.empty();  // the first that names any joint
                            });
  if (names.empty()) throw InputError(path + ":" + topic, "no message names any joint");
  return names;
}

namespace {

// The samples of a session's messages so far, and what was left out.
struct BagSamples {
  std::vector<double> values, stamps, receives;  // values row-major, one row per message
  std::set<std::string> dropped;                 // joints the dataset does not use
  long skipped = 0;                              // messages of none of its joints
};

// A message names each joint once, with one position each.
void CheckJointNames(const ingest::JointStateMessage& m, const std::string& at) {
  if (m.position.size() != m.name.size()) {
    throw InputError(at, "names " + std::to_string(m.name.size()) + " joints and holds " +
                             std::to_string(m.position.size()) + " positions");
  }
  std::set<std::string> seen;
  for (const auto& n : m.name) {
    if (!seen.insert(n).second) throw InputError(at, "names joint '" + Excerpt(n) + "' twice");
  }
}

// Adds a message's positions of the session's channels (the first message
// that names any joint sets them when the dataset does not). A message of
// none of them is another device's on the same topic (a gripper's) and is
// skipped; one that lacks some of them is an input error.
void AddMessage(const ingest::JointStateMessage& m, const std::string& where, bool joints_given,
                const IngestOptions& options, SessionLog* log, BagSamples* samples) {
  const std::string at = Place(where, m.number);
  CheckJointNames(m, at);
  if (log->channels.empty()) {
    if (m.name.empty()) {
      ++samples->skipped;
      return;
    }
    log->channels = m.name;
  }
  std::vector<int> index(log->channels.size(), -1);
  std::size_t found = 0;
  std::vector<std::string> extra;
  for (std::size_t i = 0; i < m.name.size(); ++i) {
    const auto it = std::find(log->channels.begin(), log->channels.end(), m.name[i]);
    if (it == log->channels.end()) {
      extra.push_back(m.name[i]);
    } else {
      index[it - log->channels.begin()] = static_cast<int>(i);
      ++found;
    }
  }
  if (found == 0) {
    ++samples->skipped;
    return;
  }
  samples->dropped.insert(extra.begin(), extra.end());
  for (std::size_t k = 0; k < index.size(); ++k) {
    if (index[k] < 0) {
      throw InputError(at, "lacks joint '" + Excerpt(log->channels[k]) + "', which " +
                               (joints_given ? "the dataset's channels name" : "the first message names"));
    }
  }
  if (static_cast<long>(samples->stamps.size()) >= options.max_samples) {
    throw InputError(at, "the session holds more than ingest.max_samples = " + WithThousands(options.max_samples) +
                             " samples");
  }
  for (std::size_t k = 0; k < index.size(); ++k) {
    const double v = m.position[index[k]];
    if (!std::isfinite(v)) {
      throw InputError(at, std::string(std::isnan(v) ? "NaN" : "infinite") + " position of joint '" +
                               Excerpt(log->channels[k]) + "'");
    }
    samples->values.push_back(v);
  }
  samples->stamps.push_back(m.stamp_s);
  samples->receives.push_back(m.receive_s);
  log->rows.push_back(m.number);
}

// Why the header stamps cannot order the samples ("" when they can): a
// missing stamp, or one that does not increase.
std::string HeaderStampProblem(const std::vector<double>& stamps, const std::vector<long>& rows) {
  for (std::size_t i = 0; i < stamps.size(); ++i) {
    if (stamps[i] <= 0) return "message " + std::to_string(rows[i]) + " has no header stamp";
    if (i > 0 && stamps[i] <= stamps[i - 1]) {
      return "header stamps do not increase at message " + std::to_string(rows[i]);
    }
  }
  return "";
}

// Header stamps are the time the sensor read the joints; the receive time
// adds the transport's jitter, so it is only the fallback, and it must
// increase.
const std::vector<double>& SampleTimes(const BagSamples& samples, const std::string& where, SessionLog* log) {
  const std::string fallback = HeaderStampProblem(samples.stamps, log->rows);
  if (fallback.empty()) return samples.stamps;
  const std::vector<double>& receives = samples.receives;
  for (std::size_t i = 1; i < receives.size(); ++i) {
    if (receives[i] <= receives[i - 1]) {
      throw InputError(Place(where, log->rows[i]), fallback +
                                                       ", and the bag's receive time repeats here too: no time "
                                                       "stamp orders the samples");
    }
  }
  log->notes.push_back(where + ": " + fallback + "; the session uses the bag's receive times");
  return receives;
}

}  // namespace

SessionLog ReadBagSession(const std::string& path, const std::string& topic,
                          const std::vector<std::string>& joints, const IngestOptions& options) {
  CheckTopic(path, topic, options);
  const std::string where = path + ":" + topic;
  SessionLog log;
  log.where = where;
  log.channels = joints;
  const bool joints_given = !joints.empty();
  BagSamples samples;
  ingest::ForEachJointState(path, topic, ingest::MaxFileBytes(options), options.max_channels,
                            [&](const ingest::JointStateMessage& m) {
                              AddMessage(m, where, joints_given, options, &log, &samples);
                              return true;
                            });
  if (samples.stamps.empty()) {
    throw InputError(where, "no message holds the joints " + Names({log.channels.begin(), log.channels.end()}));
  }
  const std::size_t n = samples.stamps.size();
  const std::vector<double>& times = SampleTimes(samples, where, &log);
  if (!samples.dropped.empty()) {
    log.notes.push_back(where + ": dropped " +
                        Counted(static_cast<long long>(samples.dropped.size()), "joint", "joints") +
                        " the dataset does not use: " + Names(samples.dropped));
  }
  if (samples.skipped > 0) {
    log.notes.push_back(where + ": skipped " + Counted(samples.skipped, "message", "messages") +
                        " holding none of the dataset's joints");
  }
  log.time_s = Eigen::Map<const Eigen::VectorXd>(times.data(), n);
  log.values = Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      samples.values.data(), n, log.channels.size());
  return log;
}

}  // namespace demoplan
