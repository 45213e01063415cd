#include "stages/ingest/manifest.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <set>

#include <yaml-cpp/yaml.h>

#include "common/error.h"
#include "common/file_io.h"
#include "common/format.h"
#include "common/yaml_strict.h"
#include "robot/robot_model.h"
#include "stages/ingest/ingest.h"
#include "stages/ingest/input_file.h"

namespace demoplan {
namespace {

namespace fs = std::filesystem;
using ingest::FirstBinaryByte;
using ingest::ReadWholeFile;


std::string At(const std::string& file, const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  return mark.line >= 0 ? Place(file, mark.line + 1, mark.column + 1) : file;
}

std::string ScalarField(const std::string& file, const YAML::Node& parent,
                        const std::string& key, const std::string& what, bool required) {
  const YAML::Node node = parent[key];
  if (!node || node.IsNull()) {
    if (required) throw InputError(At(file, parent), what + " is missing");
    return "";
  }
  if (!node.IsScalar()) {
    throw InputError(At(file, node), what + " must be a text value, not a " +
                                         (node.IsSequence() ? "list" : "mapping"));
  }
  return node.Scalar();
}

std::string Listed(const std::vector<std::string>& items) {
  std::string out = "[";
  for (std::size_t i = 0; i < items.size(); ++i) out += (i ? ", " : "") + items[i];
  return out + "]";
}

// `skill_levels: [low, ..., high]`: the order of the skill labels.
void ReadSkillLevels(const std::string& file, const YAML::Node& root, std::vector<std::string>* levels) {
  const YAML::Node node = root["skill_levels"];
  if (!node || node.IsNull()) return;
  if (!node.IsSequence() || node.size() < 2) {
    throw InputError(At(file, node), "skill_levels must be a list of at least two skill labels, lowest first");
  }
  for (std::size_t i = 0; i < node.size(); ++i) {
    if (!node[i].IsScalar() || node[i].Scalar().empty()) {
      throw InputError(At(file, node[i]), "skill_levels[" + std::to_string(i) + "] must be a skill label");
    }
    const std::string label = node[i].Scalar();
    if (std::find(levels->begin(), levels->end(), label) != levels->end()) {
      throw InputError(At(file, node[i]), "skill level '" + label + "' is listed twice");
    }
    levels->push_back(label);
  }
}

// A session's `rating:`, a finite number; NaN when there is none.
double RatingField(const std::string& file, const YAML::Node& session, const std::string& what) {
  const std::string text = ScalarField(file, session, "rating", what + ".rating", false);
  if (text.empty()) return std::numeric_limits<double>::quiet_NaN();
  double v = 0;
  const char* begin = text.data() + (text[0] == '+' ? 1 : 0);
  const auto [end, ec] = std::from_chars(begin, text.data() + text.size(), v);
  if (ec != std::errc() || end != text.data() + text.size() || !std::isfinite(v)) {
    throw InputError(At(file, session["rating"]), what + ".rating must be a number, got '" + text + "'");
  }
  return v;
}

// The manifest's text: dataset.yaml, or one inferred from the logs of a
// folder or a single file (`m->inferred`). Sets m->path.
std::string ManifestText(const std::string& dataset, const IngestOptions& options, Manifest* m) {
  if (HasManifest(dataset)) {
    m->path = (fs::path(dataset) / "dataset.yaml").string();
    std::string text = ReadWholeFile(m->path, options, "dataset manifest");
    if (Trim(text).empty()) throw InputError(m->path, "empty file, expected a dataset manifest");
    if (const std::size_t at = FirstBinaryByte(text); at != std::string::npos) {
      throw InputError(m->path, "not a text file (binary byte at offset " + std::to_string(at) + ")");
    }
    return text;
  }
  if (fs::is_directory(dataset) || fs::is_regular_file(dataset)) {
    std::string text = InferredManifestYaml(dataset, options);
    m->path = (fs::path(DatasetFolder(dataset)) / "dataset.yaml").string() + " (inferred)";
    m->inferred = true;
    return text;
  }
  throw InputError(dataset, "dataset folder not found");
}

// channels: a list of names or {name, unit, joint}; each name and each
// joint once.
void ReadChannels(const YAML::Node& channels, Manifest* m) {
  if (!channels.IsSequence()) {
    throw InputError(At(m->path, channels), "channels must be a list of {name, unit}");
  }
  m->has_channels = true;
  std::set<std::string> seen;
  for (std::size_t i = 0; i < channels.size(); ++i) {
    const YAML::Node c = channels[i];
    const std::string what = "channels[" + std::to_string(i) + "]";
    std::string name, unit, joint;
    if (c.IsScalar()) {
      name = c.Scalar();
    } else if (c.IsMap()) {
      name = ScalarField(m->path, c, "name", what + ".name", true);
      unit = ScalarField(m->path, c, "unit", what + ".unit", false);
      joint = ScalarField(m->path, c, "joint", what + ".joint", false);
    } else {
      throw InputError(At(m->path, c), what + " must be a name or {name, unit}");
    }
    if (!seen.insert(name).second) {
      throw InputError(At(m->path, c), "channel '" + Excerpt(name) + "' is declared twice");
    }
    m->channels.push_back(name);
    m->units.push_back(unit);
    joint = joint.empty() ? name : joint;
    if (std::find(m->joints.begin(), m->joints.end(), joint) != m->joints.end()) {
      throw InputError(At(m->path, c), "joint '" + Excerpt(joint) + "' is read by two channels");
    }
    m->joints.push_back(joint);
    m->channel_places.push_back(At(m->path, c));
  }
  if (m->channels.empty()) throw InputError(At(m->path, channels), "channels is empty");
}

// robot_urdf (or robot): a file relative to the dataset folder, inside the
// folders a robot model may come from.
void ReadRobotModel(const YAML::Node& root, const std::string& dataset_dir,
                    const std::vector<std::string>& allow_read, Manifest* m) {
  for (const char* key : {"robot_urdf", "robot"}) {
    const std::string urdf = ScalarField(m->path, root, key, key, false);
    if (urdf.empty()) continue;
    fs::path p(urdf);
    if (p.is_relative()) p = fs::absolute(fs::path(dataset_dir) / p);
    p = p.lexically_normal();
    if (!fs::exists(p)) {
      throw InputError(At(m->path, root[key]),
                       "robot model '" + Excerpt(urdf) + "' not found (looked for " + p.string() + ")");
    }
    m->robot_urdf = ConfinedFile(p.string(), RobotModelRoots(dataset_dir, allow_read), "robot model",
                                 At(m->path, root[key]),
                                 "the folders a robot model may come from (add one with "
                                 "--allow-read DIR)");
  }
}

// sessions[i]: its file and metadata; the skill one of skill_levels where
// they are given, the demo an index >= 0.
Manifest::Entry SessionEntry(const YAML::Node& s, std::size_t i, const std::string& default_task,
                             const Manifest& m) {
  const std::string what = "sessions[" + std::to_string(i) + "]";
  if (!s.IsMap()) throw InputError(At(m.path, s), what + " must be a mapping with file and demonstrator");
  Manifest::Entry e;
  e.line = s.Mark().line + 1;
  e.place = At(m.path, s);
  e.what = what;
  e.file = ScalarField(m.path, s, "file", what + ".file", true);
  // HDF5 files with robomimic's operator masks name their demonstrators.
  e.demonstrator = ScalarField(m.path, s, "demonstrator", what + ".demonstrator", false);
  e.topic = ScalarField(m.path, s, "topic", what + ".topic", false);
  e.id = ScalarField(m.path, s, "id", what + ".id", false);
  e.skill = ScalarField(m.path, s, "skill", what + ".skill", false);
  e.task = ScalarField(m.path, s, "task", what + ".task", false);
  if (e.task.empty()) e.task = default_task;
  e.notes = ScalarField(m.path, s, "notes", what + ".notes", false);
  e.rating = RatingField(m.path, s, what);
  if (!e.skill.empty() && !m.skill_levels.empty() &&
      std::find(m.skill_levels.begin(), m.skill_levels.end(), e.skill) == m.skill_levels.end()) {
    throw InputError(At(m.path, s["skill"]),
                     what + ".skill '" + e.skill + "' is not one of skill_levels " + Listed(m.skill_levels));
  }
  const std::string demo = ScalarField(m.path, s, "demo", what + ".demo", false);
  if (!demo.empty()) {
    const auto [end, ec] = std::from_chars(demo.data(), demo.data() + demo.size(), e.demo);
    if (ec != std::errc() || end != demo.data() + demo.size() || e.demo < 0) {
      throw InputError(At(m.path, s["demo"]), what + ".demo must be a demo index >= 0, got '" + Excerpt(demo) + "'");
    }
  }
  return e;
}

}  // namespace

std::string SessionPath(const std::string& dataset_dir, const std::string& file,
                        const std::string& mention) {
  return ConfinedFile((fs::path(dataset_dir) / file).string(), {dataset_dir}, "session file",
                      mention, "the dataset folder");
}

Manifest ReadManifest(const std::string& dataset, const IngestOptions& options,
                      const std::vector<std::string>& allow_read) {
  Manifest m;
  const std::string text = ManifestText(dataset, options, &m);
  const std::string dataset_dir = DatasetFolder(dataset);
  const YAML::Node root = ParseYamlStrict(text, m.path);
  if (!root.IsMap()) throw InputError(m.path, "expected a mapping with name, channels and sessions");
  m.name = ScalarField(m.path, root, "name", "name", true);
  if (const YAML::Node channels = root["channels"]; channels && !channels.IsNull()) ReadChannels(channels, &m);
  ReadRobotModel(root, dataset_dir, allow_read, &m);
  const std::string default_task = ScalarField(m.path, root, "task", "task", false);
  if (const std::string topic = ScalarField(m.path, root, "topic", "topic", false); !topic.empty()) {
    m.topic = topic;
  }
  ReadSkillLevels(m.path, root, &m.skill_levels);

  const YAML::Node sessions = root["sessions"];
  if (!sessions || sessions.IsNull()) throw InputError(m.path, "no sessions: 'sessions' is missing");
  if (!sessions.IsSequence()) {
    throw InputError(At(m.path, sessions), "sessions must be a list of {file, demonstrator, ...}");
  }
  if (sessions.size() == 0) throw InputError(At(m.path, sessions), "no sessions: the list is empty");
  for (std::size_t i = 0; i < sessions.size(); ++i) {
    m.sessions.push_back(SessionEntry(sessions[i], i, default_task, m));
  }
  return m;
}

}  // namespace demoplan
