#include "stages/ingest/ingest.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <set>
#include <sstream>

#include <hdf5.h>
#include <yaml-cpp/yaml.h>

#include "schemas/error.h"
#include "schemas/file_io.h"
#include "schemas/format.h"
#include "schemas/hdf5_file.h"
#include "schemas/yaml_strict.h"
#include "stages/robot/robot_model.h"

namespace demoplan {
namespace {

namespace fs = std::filesystem;

std::string Number(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

std::string Trim(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && (s[b] == ' ' || s[b] == '\t' || s[b] == '\r')) ++b;
  while (e > b && (s[e - 1] == ' ' || s[e - 1] == '\t' || s[e - 1] == '\r')) --e;
  return s.substr(b, e - b);
}

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> fields;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    fields.push_back(Trim(line.substr(start, comma - start)));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return fields;
}

// Bytes that a text file does not hold: NUL and control characters other
// than tab, newline, carriage return and form feed. Returns the offset of
// the first one, or npos.
std::size_t FirstBinaryByte(const std::string& bytes) {
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(bytes[i]);
    if (c < 0x20 && c != '\t' && c != '\n' && c != '\r' && c != '\f') return i;
  }
  return std::string::npos;
}

bool LooksLikeHdf5(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char signature[8] = {};
  in.read(signature, 8);
  return in.gcount() == 8 && std::string(signature, 8) == std::string("\x89HDF\r\n\x1a\n", 8);
}

std::string ReadWholeFile(const std::string& path, const IngestOptions& options,
                          const std::string& what) {
  const auto max_bytes = static_cast<std::uint64_t>(options.max_file_mb) << 20;
  return ReadBoundedFile(path, max_bytes,
                         "ingest.max_file_mb = " + std::to_string(options.max_file_mb), what);
}

bool HasHdf5Signature(const std::string& bytes) {
  return bytes.compare(0, 8, std::string("\x89HDF\r\n\x1a\n", 8)) == 0;
}

// A session file named by the manifest, resolved and confined to the
// dataset folder (after following symbolic links).
std::string SessionPath(const std::string& dataset_dir, const std::string& file,
                        const std::string& mention) {
  return ConfinedFile((fs::path(dataset_dir) / file).string(), {dataset_dir}, "session file",
                      mention, "the dataset folder");
}

// --- HDF5 ----------------------------------------------------------------

using H5Handle = Hdf5Handle;

std::vector<std::string> GroupMembers(hid_t group) {
  std::vector<std::string> names;
  H5Literate(
      group, H5_INDEX_NAME, H5_ITER_INC, nullptr,
      [](hid_t, const char* name, const H5L_info_t*, void* data) -> herr_t {
        static_cast<std::vector<std::string>*>(data)->push_back(name);
        return 0;
      },
      &names);
  return names;
}

bool LinkExists(hid_t file, const std::string& path) {
  // Check every prefix: H5Lexists fails on a missing intermediate group.
  std::size_t at = 0;
  while (true) {
    at = path.find('/', at + 1);
    const std::string prefix = path.substr(0, at);
    if (H5Lexists(file, prefix.c_str(), H5P_DEFAULT) <= 0) return false;
    if (at == std::string::npos) return true;
  }
}

// Reads a 1-D or 2-D numeric dataset as doubles, rows x columns.
Eigen::MatrixXd ReadHdf5Matrix(hid_t file, const std::string& name, const std::string& where,
                               const IngestOptions& options) {
  H5Handle dataset(H5Dopen2(file, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!dataset.ok()) throw InputError(where, "cannot open dataset " + name);
  H5Handle type(H5Dget_type(dataset.get()), H5Tclose);
  const H5T_class_t type_class = H5Tget_class(type.get());
  if (type_class != H5T_FLOAT && type_class != H5T_INTEGER) {
    throw InputError(where, name + " is not numeric");
  }
  H5Handle space(H5Dget_space(dataset.get()), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 1 || rank > 2) {
    throw InputError(where, name + " has " + std::to_string(rank) +
                                " dimensions, expected samples or samples x channels");
  }
  hsize_t dims[2] = {0, 1};
  H5Sget_simple_extent_dims(space.get(), dims, nullptr);
  // The declared shape is checked before anything is allocated: a few
  // bytes of header can declare 10^9 samples.
  if (dims[0] > static_cast<hsize_t>(options.max_samples)) {
    throw InputError(where, name + " declares " + WithThousands(static_cast<long long>(dims[0])) +
                                " samples, more than ingest.max_samples = " +
                                WithThousands(options.max_samples));
  }
  if (dims[1] > static_cast<hsize_t>(options.max_channels)) {
    throw InputError(where, name + " declares " + WithThousands(static_cast<long long>(dims[1])) +
                                " channels, more than ingest.max_channels = " +
                                WithThousands(options.max_channels));
  }
  CheckStoredSize(dataset.get(), where + " (" + name + ")");
  std::vector<double> values(dims[0] * dims[1]);
  if (!values.empty() && H5Dread(dataset.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT,
                                 values.data()) < 0) {
    throw InputError(where, "cannot read dataset " + name);
  }
  Eigen::MatrixXd m(dims[0], dims[1]);
  for (hsize_t r = 0; r < dims[0]; ++r) {
    for (hsize_t c = 0; c < dims[1]; ++c) m(r, c) = values[r * dims[1] + c];
  }
  return m;
}

// --- the manifest --------------------------------------------------------

struct Manifest {
  std::string path;  // dataset.yaml
  std::string name;
  std::vector<std::string> channels, units;
  bool has_channels = false;
  std::string robot_urdf;  // absolute, "" when none
  std::vector<std::string> skill_levels;  // lowest first; empty when none
  struct Entry {
    std::string file, id, demonstrator, skill, task, notes;
    double rating = std::numeric_limits<double>::quiet_NaN();
    int demo = -1;  // HDF5: one demo; -1 all of the file's demos
    long line = 0;
  };
  std::vector<Entry> sessions;
};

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

Manifest ReadManifest(const std::string& dataset_dir, const IngestOptions& options,
                      const std::vector<std::string>& allow_read) {
  Manifest m;
  m.path = (fs::path(dataset_dir) / "dataset.yaml").string();
  if (!fs::is_directory(dataset_dir)) throw InputError(dataset_dir, "dataset folder not found");
  const std::string text = ReadWholeFile(m.path, options, "dataset manifest");
  if (Trim(text).empty()) throw InputError(m.path, "empty file, expected a dataset manifest");
  if (const std::size_t at = FirstBinaryByte(text); at != std::string::npos) {
    throw InputError(m.path, "not a text file (binary byte at offset " + std::to_string(at) + ")");
  }
  const YAML::Node root = ParseYamlStrict(text, m.path);
  if (!root.IsMap()) throw InputError(m.path, "expected a mapping with name, channels and sessions");
  m.name = ScalarField(m.path, root, "name", "name", true);

  if (const YAML::Node channels = root["channels"]; channels && !channels.IsNull()) {
    if (!channels.IsSequence()) {
      throw InputError(At(m.path, channels), "channels must be a list of {name, unit}");
    }
    m.has_channels = true;
    std::set<std::string> seen;
    for (std::size_t i = 0; i < channels.size(); ++i) {
      const YAML::Node c = channels[i];
      const std::string what = "channels[" + std::to_string(i) + "]";
      std::string name, unit;
      if (c.IsScalar()) {
        name = c.Scalar();
      } else if (c.IsMap()) {
        name = ScalarField(m.path, c, "name", what + ".name", true);
        unit = ScalarField(m.path, c, "unit", what + ".unit", false);
      } else {
        throw InputError(At(m.path, c), what + " must be a name or {name, unit}");
      }
      if (!seen.insert(name).second) {
        throw InputError(At(m.path, c), "channel '" + Excerpt(name) + "' is declared twice");
      }
      m.channels.push_back(name);
      m.units.push_back(unit);
    }
    if (m.channels.empty()) throw InputError(At(m.path, channels), "channels is empty");
  }

  for (const char* key : {"robot_urdf", "robot"}) {
    const std::string urdf = ScalarField(m.path, root, key, key, false);
    if (urdf.empty()) continue;
    fs::path p(urdf);
    if (p.is_relative()) p = fs::absolute(fs::path(dataset_dir) / p);
    p = p.lexically_normal();
    if (!fs::exists(p)) {
      throw InputError(At(m.path, root[key]), "robot model '" + Excerpt(urdf) +
                                                  "' not found (looked for " + p.string() + ")");
    }
    m.robot_urdf = ConfinedFile(p.string(), RobotModelRoots(dataset_dir, allow_read),
                                "robot model", At(m.path, root[key]),
                                "the folders a robot model may come from (add one with "
                                "--allow-read DIR)");
  }
  const std::string default_task = ScalarField(m.path, root, "task", "task", false);
  ReadSkillLevels(m.path, root, &m.skill_levels);

  const YAML::Node sessions = root["sessions"];
  if (!sessions || sessions.IsNull()) throw InputError(m.path, "no sessions: 'sessions' is missing");
  if (!sessions.IsSequence()) {
    throw InputError(At(m.path, sessions), "sessions must be a list of {file, demonstrator, ...}");
  }
  if (sessions.size() == 0) throw InputError(At(m.path, sessions), "no sessions: the list is empty");
  for (std::size_t i = 0; i < sessions.size(); ++i) {
    const YAML::Node s = sessions[i];
    const std::string what = "sessions[" + std::to_string(i) + "]";
    if (!s.IsMap()) throw InputError(At(m.path, s), what + " must be a mapping with file and demonstrator");
    Manifest::Entry e;
    e.line = s.Mark().line + 1;
    e.file = ScalarField(m.path, s, "file", what + ".file", true);
    e.demonstrator = ScalarField(m.path, s, "demonstrator", what + ".demonstrator", true);
    e.id = ScalarField(m.path, s, "id", what + ".id", false);
    e.skill = ScalarField(m.path, s, "skill", what + ".skill", false);
    e.task = ScalarField(m.path, s, "task", what + ".task", false);
    if (e.task.empty()) e.task = default_task;
    e.notes = ScalarField(m.path, s, "notes", what + ".notes", false);
    e.rating = RatingField(m.path, s, what);
    if (!e.skill.empty() && !m.skill_levels.empty() &&
        std::find(m.skill_levels.begin(), m.skill_levels.end(), e.skill) == m.skill_levels.end()) {
      throw InputError(At(m.path, s["skill"]), what + ".skill '" + e.skill +
                                                   "' is not one of skill_levels " +
                                                   Listed(m.skill_levels));
    }
    const std::string demo = ScalarField(m.path, s, "demo", what + ".demo", false);
    if (!demo.empty()) {
      const auto [end, ec] = std::from_chars(demo.data(), demo.data() + demo.size(), e.demo);
      if (ec != std::errc() || end != demo.data() + demo.size() || e.demo < 0) {
        throw InputError(At(m.path, s["demo"]),
                         what + ".demo must be a demo index >= 0, got '" + Excerpt(demo) + "'");
      }
    }
    m.sessions.push_back(std::move(e));
  }
  return m;
}

}  // namespace

bool IngestOptions::Check(std::string* error) const {
  if (hdf5_key.empty()) {
    *error = "ingest.hdf5_key is empty: name the observation that holds the channels";
    return false;
  }
  if (limit_violation != "error" && limit_violation != "warn") {
    *error = "ingest.limit_violation = " + limit_violation + ": must be error or warn";
    return false;
  }
  return true;
}

const ParamTable<IngestOptions>& IngestParams() {
  static const ParamTable<IngestOptions> table =
      ParamTable<IngestOptions>("ingest")
          .String("hdf5_key", &IngestOptions::hdf5_key,
                  "HDF5 sessions: the observation data/demo_<i>/obs/<key> holding the channels")
          .String("hdf5_time_key", &IngestOptions::hdf5_time_key,
                  "HDF5 sessions: the observation with time stamps (s); empty: uniform at "
                  "ingest.hdf5_rate_hz")
          .Double("hdf5_rate_hz", &IngestOptions::hdf5_rate_hz, 1e-3, 1e6,
                  "HDF5 sessions without time stamps: the logging rate (Hz)")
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

SessionLog ReadCsvSession(const std::string& path, const IngestOptions& options) {
  const std::string text = ReadWholeFile(path, options, "session file");
  if (text.empty()) throw InputError(path, "empty file, expected a CSV header and samples");
  if (HasHdf5Signature(text)) {
    throw InputError(path, "not a text file: it is HDF5 (name it .h5 or .hdf5)");
  }
  if (const std::size_t at = FirstBinaryByte(text); at != std::string::npos) {
    const long row = 1 + std::count(text.begin(), text.begin() + at, '\n');
    throw InputError(Place(path, row), "not a text file (binary byte 0x" +
                                           [&] {
                                             char hex[3];
                                             std::snprintf(hex, 3, "%02X",
                                                           static_cast<unsigned char>(text[at]));
                                             return std::string(hex);
                                           }() +
                                           " at offset " + std::to_string(at) + ")");
  }
  SessionLog log;
  std::vector<double> values;
  std::istringstream in(text);
  std::string line;
  long row = 0;
  std::size_t columns = 0;
  double previous_time = 0;
  long samples = 0;
  std::vector<double> times;
  while (std::getline(in, line)) {
    ++row;
    const std::string trimmed = Trim(line);
    if (trimmed.empty() || trimmed[0] == '#') continue;
    std::vector<std::string> fields = SplitCsv(line);
    if (columns == 0) {
      // The header.
      std::string first = fields[0];
      std::transform(first.begin(), first.end(), first.begin(), ::tolower);
      if (first != "time" && first != "time_s" && first != "t") {
        throw InputError(Place(path, row, 1),
                         "the header's first column must be 'time' (seconds), got '" +
                             Excerpt(fields[0]) + "'");
      }
      if (fields.size() < 2) {
        throw InputError(Place(path, row), "the header names no channel after 'time'");
      }
      if (fields.size() - 1 > static_cast<std::size_t>(options.max_channels)) {
        throw InputError(Place(path, row), "the header names " +
                                               WithThousands(static_cast<long long>(fields.size() - 1)) +
                                               " channels, more than ingest.max_channels = " +
                                               WithThousands(options.max_channels));
      }
      std::set<std::string> seen;
      for (std::size_t c = 1; c < fields.size(); ++c) {
        if (fields[c].empty()) throw InputError(Place(path, row, c + 1), "empty channel name");
        if (!seen.insert(fields[c]).second) {
          throw InputError(Place(path, row, c + 1), "channel '" + Excerpt(fields[c]) + "' appears twice");
        }
        log.channels.push_back(fields[c]);
      }
      columns = fields.size();
      continue;
    }
    if (samples >= options.max_samples) {
      throw InputError(Place(path, row), "the session holds more than ingest.max_samples = " +
                                             WithThousands(options.max_samples) + " samples");
    }
    if (fields.size() != columns) {
      throw InputError(Place(path, row, std::min(fields.size(), columns) + 1),
                       "row has " + std::to_string(fields.size()) + " columns, the header " +
                           std::to_string(columns));
    }
    for (std::size_t c = 0; c < columns; ++c) {
      const std::string& f = fields[c];
      double v = 0;
      const auto [end, ec] = std::from_chars(f.data(), f.data() + f.size(), v);
      if (f.empty() || ec != std::errc() || end != f.data() + f.size()) {
        if (ec == std::errc::result_out_of_range) {
          throw InputError(Place(path, row, c + 1), "value '" + Excerpt(f) + "' is out of range");
        }
        throw InputError(Place(path, row, c + 1),
                         f.empty() ? "empty value, expected a number"
                                   : "'" + Excerpt(f) + "' is not a number");
      }
      if (!std::isfinite(v)) {
        throw InputError(Place(path, row, c + 1),
                         std::string(std::isnan(v) ? "NaN" : "infinite value") +
                             " in column '" + (c == 0 ? "time" : log.channels[c - 1]) + "'");
      }
      if (c == 0) {
        if (samples > 0 && v == previous_time) {
          throw InputError(Place(path, row, 1),
                           "duplicate time stamp " + Excerpt(f) + " (the previous row has the same)");
        }
        if (samples > 0 && v < previous_time) {
          throw InputError(Place(path, row, 1), "time stamps go backwards: " + Excerpt(f) + " after " +
                                                    Number(previous_time));
        }
        previous_time = v;
        times.push_back(v);
        log.rows.push_back(row);
      } else {
        values.push_back(v);
      }
    }
    ++samples;
  }
  if (columns == 0) throw InputError(path, "no header row: the file holds only blank lines or comments");
  const int channels = static_cast<int>(columns) - 1;
  log.time_s = Eigen::Map<Eigen::VectorXd>(times.data(), times.size());
  log.values = Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      values.data(), samples, channels);
  return log;
}

std::vector<int> Hdf5Demos(const std::string& path) {
  std::lock_guard<std::recursive_mutex> lock(Hdf5Mutex());
  RequireRegularFile(path, "session file");
  if (fs::file_size(path) == 0) throw InputError(path, "empty file, expected HDF5");
  H5Handle file(OpenSelfContainedHdf5(path, "session file"), H5Fclose);
  if (!LinkExists(file.get(), "data")) {
    throw InputError(path, "has no group 'data' (expected data/demo_<i>/obs/<key>)");
  }
  H5Handle data(H5Gopen2(file.get(), "data", H5P_DEFAULT), H5Gclose);
  std::vector<int> demos;
  for (const auto& name : GroupMembers(data.get())) {
    if (name.rfind("demo_", 0) != 0) continue;
    int index = 0;
    const auto [end, ec] = std::from_chars(name.data() + 5, name.data() + name.size(), index);
    if (ec == std::errc() && end == name.data() + name.size()) demos.push_back(index);
  }
  std::sort(demos.begin(), demos.end());
  if (demos.empty()) throw InputError(path, "group 'data' holds no demo_<i> groups");
  return demos;
}

SessionLog ReadHdf5Session(const std::string& path, int demo, const IngestOptions& options) {
  std::lock_guard<std::recursive_mutex> lock(Hdf5Mutex());
  RequireRegularFile(path, "session file");
  if (fs::file_size(path) == 0) throw InputError(path, "empty file, expected HDF5");
  H5Handle file(OpenSelfContainedHdf5(path, "session file"), H5Fclose);
  const std::string group = "data/demo_" + std::to_string(demo);
  const std::string obs = group + "/obs";
  const std::string key = obs + "/" + options.hdf5_key;
  if (!LinkExists(file.get(), group)) throw InputError(path, "has no group " + group);
  if (!LinkExists(file.get(), key)) {
    std::string present;
    if (LinkExists(file.get(), obs)) {
      H5Handle g(H5Gopen2(file.get(), obs.c_str(), H5P_DEFAULT), H5Gclose);
      for (const auto& name : GroupMembers(g.get())) {
        present += (present.empty() ? "" : ", ") + Excerpt(name);
        if (present.size() > 400) {
          present += ", ...";
          break;
        }
      }
    }
    throw InputError(path + ":" + key,
                     "missing HDF5 key '" + options.hdf5_key + "' (ingest.hdf5_key)" +
                         (present.empty() ? "" : "; " + obs + " holds: " + present));
  }
  SessionLog log;
  log.values = ReadHdf5Matrix(file.get(), key, path + ":" + key, options);
  const long n = log.values.rows();
  for (long r = 0; r < n; ++r) {
    for (long c = 0; c < log.values.cols(); ++c) {
      if (!std::isfinite(log.values(r, c))) {
        throw InputError(Place(path + ":" + key, r + 1, c + 1),
                         std::isnan(log.values(r, c)) ? "NaN" : "infinite value");
      }
    }
  }
  if (options.hdf5_time_key.empty()) {
    log.time_s = Eigen::VectorXd::LinSpaced(n, 0.0, (n - 1) / options.hdf5_rate_hz);
    if (n == 1) log.time_s.setZero();
  } else {
    const std::string time_key = obs + "/" + options.hdf5_time_key;
    if (!LinkExists(file.get(), time_key)) {
      throw InputError(path + ":" + time_key,
                       "missing HDF5 key '" + options.hdf5_time_key + "' (ingest.hdf5_time_key)");
    }
    const Eigen::MatrixXd t = ReadHdf5Matrix(file.get(), time_key, path + ":" + time_key, options);
    if (t.cols() != 1 || t.rows() != n) {
      throw InputError(path + ":" + time_key, "holds " + std::to_string(t.rows()) + " x " +
                                                  std::to_string(t.cols()) +
                                                  " values, expected one per sample (" +
                                                  std::to_string(n) + ")");
    }
    log.time_s = t.col(0);
    for (long r = 0; r < n; ++r) {
      const std::string where = Place(path + ":" + time_key, r + 1);
      if (!std::isfinite(log.time_s[r])) throw InputError(where, "time stamp is NaN or infinite");
      if (r > 0 && log.time_s[r] == log.time_s[r - 1]) throw InputError(where, "duplicate time stamp");
      if (r > 0 && log.time_s[r] < log.time_s[r - 1]) throw InputError(where, "time stamps go backwards");
    }
  }
  return log;
}

std::vector<std::string> IngestInputFiles(const std::string& dataset_dir,
                                          const IngestOptions& options,
                                          const std::vector<std::string>& allow_read) {
  const Manifest manifest = ReadManifest(dataset_dir, options, allow_read);
  std::vector<std::string> files = {ConfinedFile(manifest.path, {dataset_dir}, "dataset manifest",
                                                 "", "the dataset folder")};
  for (const auto& entry : manifest.sessions) {
    files.push_back(SessionPath(dataset_dir, entry.file, Place(manifest.path, entry.line)));
  }
  if (!manifest.robot_urdf.empty()) files.push_back(manifest.robot_urdf);
  std::sort(files.begin(), files.end());
  files.erase(std::unique(files.begin(), files.end()), files.end());
  return files;
}

Trajectories IngestDataset(const std::string& dataset_dir, const IngestOptions& options,
                           Reporter& reporter, const std::vector<std::string>& allow_read) {
  const Manifest manifest = ReadManifest(dataset_dir, options, allow_read);
  Trajectories out;
  out.dataset_name = manifest.name;
  out.channel_names = manifest.channels;
  out.channel_units = manifest.units;
  bool channels_known = manifest.has_channels;
  std::string channel_source = manifest.path;

  // Where each session's samples came from, for messages about them.
  struct Origin {
    std::string where;
    bool hdf5 = false;
    std::vector<long> rows;
    std::vector<int> column_of;
  };
  std::vector<Origin> origins;
  std::set<std::string> ids;
  std::size_t done = 0;
  long samples = 0;
  for (const auto& entry : manifest.sessions) {
    reporter.Progress(static_cast<double>(done++) / manifest.sessions.size(),
                      "reading " + entry.file);
    if (reporter.Cancelled()) throw Cancelled();
    const std::string mention = Place(manifest.path, entry.line);
    const std::string path = SessionPath(dataset_dir, entry.file, mention);
    const std::string ext = fs::path(path).extension().string();
    const bool hdf5 = ext == ".h5" || ext == ".hdf5" || ext == ".hdf" ||
                      (ext != ".csv" && ext != ".txt" && LooksLikeHdf5(path));
    struct Read {
      SessionLog log;
      std::string id;
      int demo = -1;
    };
    std::vector<Read> logs;
    const std::string stem = entry.id.empty() ? fs::path(entry.file).stem().string() : entry.id;
    if (hdf5) {
      const std::vector<int> demos =
          entry.demo >= 0 ? std::vector<int>{entry.demo} : Hdf5Demos(path);
      for (int demo : demos) {
        SessionLog log = ReadHdf5Session(path, demo, options);
        // HDF5 observations carry no channel names: the manifest's apply.
        if (!channels_known) {
          throw InputError(manifest.path, "an HDF5 session (" + entry.file +
                                              ") needs the channels declared in the manifest");
        }
        if (log.values.cols() != static_cast<long>(out.channel_names.size())) {
          throw InputError(path + ":data/demo_" + std::to_string(demo) + "/obs/" + options.hdf5_key,
                           "holds " + std::to_string(log.values.cols()) +
                               " channels, the manifest declares " +
                               std::to_string(out.channel_names.size()));
        }
        log.channels = out.channel_names;
        const std::string id = entry.demo >= 0 && !entry.id.empty()
                                   ? entry.id
                                   : stem + "/demo_" + std::to_string(demo);
        logs.push_back({std::move(log), id, demo});
      }
    } else {
      logs.push_back({ReadCsvSession(path, options), stem, -1});
    }

    for (auto& [log, id, demo] : logs) {
      const std::string where =
          hdf5 ? path + ":data/demo_" + std::to_string(demo) + "/obs/" + options.hdf5_key : path;
      if (!channels_known) {
        out.channel_names = log.channels;
        out.channel_units.assign(log.channels.size(), "");
        channels_known = true;
        channel_source = path;
      }
      // Map the log's columns onto the dataset's channel order.
      std::vector<int> column_of(out.channel_names.size(), -1);
      for (std::size_t c = 0; c < log.channels.size(); ++c) {
        const auto it = std::find(out.channel_names.begin(), out.channel_names.end(),
                                  log.channels[c]);
        if (it == out.channel_names.end()) {
          if (manifest.has_channels) {
            throw InputError(Place(path, 1, c + 2),
                             "unknown channel '" + Excerpt(log.channels[c]) +
                                 "': dataset.yaml declares no such channel");
          }
          throw InputError(Place(path, 1, c + 2),
                           "channel sets differ between sessions: '" + Excerpt(log.channels[c]) +
                               "' is not in " + channel_source);
        }
        column_of[it - out.channel_names.begin()] = static_cast<int>(c);
      }
      for (std::size_t k = 0; k < column_of.size(); ++k) {
        if (column_of[k] < 0) {
          throw InputError(Place(path, 1),
                           "channel sets differ between sessions: this session lacks '" +
                               out.channel_names[k] + "', which " +
                               (manifest.has_channels ? std::string("dataset.yaml declares")
                                                      : channel_source + " has"));
        }
      }
      if (log.values.rows() < options.min_samples) {
        throw InputError(where, "session has " + std::to_string(log.values.rows()) +
                                    " samples, fewer than ingest.min_samples = " +
                                    std::to_string(options.min_samples));
      }
      if (!ids.insert(id).second) {
        throw InputError(mention, "session id '" + Excerpt(id) + "' is used twice");
      }
      Session s;
      s.id = id;
      s.file = entry.file;
      s.demonstrator = entry.demonstrator;
      s.skill = entry.skill;
      s.rating = entry.rating;
      s.task = entry.task;
      s.notes = entry.notes;
      s.time_s = log.time_s.array() - log.time_s[0];
      s.q.resize(log.values.rows(), out.channel_names.size());
      for (std::size_t k = 0; k < column_of.size(); ++k) s.q.col(k) = log.values.col(column_of[k]);
      samples += s.q.rows();
      out.sessions.push_back(std::move(s));
      origins.push_back({where, hdf5, log.rows, column_of});
    }
  }

  // Joint limits, where the channels are the robot's joints.
  const int channels = out.channels();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  out.lower = Eigen::VectorXd::Constant(channels, nan);
  out.upper = Eigen::VectorXd::Constant(channels, nan);
  out.velocity_limit = Eigen::VectorXd::Constant(channels, nan);
  out.robot_urdf = manifest.robot_urdf;
  out.skill_levels = manifest.skill_levels;
  long limit_violations = 0;
  bool channels_are_joints = false;
  if (!manifest.robot_urdf.empty()) {
    // Only the joints are needed here: collision meshes are the safe-set
    // stage's to load.
    RobotLoadOptions load;
    load.roots = RobotModelRoots(dataset_dir, allow_read);
    load.collision = false;
    load.max_file_bytes = static_cast<std::uint64_t>(options.max_file_mb) << 20;
    const RobotModel robot = RobotModel::Load(manifest.robot_urdf, load);
    channels_are_joints = true;
    for (int k = 0; k < channels; ++k) {
      const int j = robot.JointIndex(out.channel_names[k]);
      if (j < 0) {
        channels_are_joints = false;
        break;
      }
      out.lower[k] = robot.lower()[j];
      out.upper[k] = robot.upper()[j];
      out.velocity_limit[k] = robot.velocity_limit()[j];
    }
    if (!channels_are_joints) {
      out.lower.setConstant(nan);
      out.upper.setConstant(nan);
      out.velocity_limit.setConstant(nan);
      reporter.Warn("the channels are not all joints of robot '" + robot.name() +
                    "': no joint limits apply");
    } else {
      for (std::size_t si = 0; si < out.sessions.size(); ++si) {
        const Session& s = out.sessions[si];
        const Origin& origin = origins[si];
        for (long r = 0; r < s.q.rows(); ++r) {
          for (int k = 0; k < channels; ++k) {
            const double v = s.q(r, k);
            const double beyond = std::max(out.lower[k] - v, v - out.upper[k]);
            if (!(beyond > options.limit_tolerance)) continue;
            const std::string place =
                origin.hdf5 ? Place(origin.where, r + 1, k + 1)
                            : Place(origin.where, origin.rows[r], origin.column_of[k] + 2);
            const std::string message =
                out.channel_names[k] + " = " + Number(v) + " is outside its joint limits [" +
                Number(out.lower[k]) + ", " + Number(out.upper[k]) + "] by " + Number(beyond) +
                ", more than ingest.limit_tolerance = " + Number(options.limit_tolerance);
            if (options.limit_violation == "error") {
              throw InputError(place, message + " (set ingest.limit_violation=warn to accept)");
            }
            if (limit_violations++ == 0) reporter.Warn(place + ": " + message);
          }
        }
      }
      if (limit_violations > 1) {
        reporter.Warn(WithThousands(limit_violations) + " values in all lie outside the joint limits");
      }
    }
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
                     : (channels_are_joints ? ", joint limits from " : ", robot model ") +
                           fs::path(manifest.robot_urdf).filename().string()) +
                (limit_violations > 0
                     ? ", " + WithThousands(limit_violations) + " values beyond the joint limits"
                     : "");
  reporter.Progress(1.0, "read " + std::to_string(out.sessions.size()) + " sessions");
  return out;
}

}  // namespace demoplan
