// The manifest of a dataset that has none: a folder of session logs, or one
// HDF5 file or bag. One session per file or HDF5 demo; the demonstrator
// from the file name (ingest.demonstrator_pattern) or robomimic's operator
// masks; the channels from the first log's header.

#include <algorithm>
#include <filesystem>
#include <map>
#include <regex>
#include <set>

#include <yaml-cpp/yaml.h>

#include "common/error.h"
#include "common/file_io.h"
#include "stages/ingest/hdf5_isolation.h"
#include "stages/ingest/ingest.h"
#include "stages/ingest/input_file.h"
#include "stages/ingest/manifest.h"

namespace demoplan {
namespace {

namespace fs = std::filesystem;

// The session logs of a folder, by path relative to it, sorted; hidden
// files and folders are skipped.
std::vector<std::string> SessionFiles(const std::string& folder) {
  std::vector<std::string> files;
  for (auto it = fs::recursive_directory_iterator(folder); it != fs::recursive_directory_iterator();
       ++it) {
    const std::string name = it->path().filename().string();
    if (!name.empty() && name[0] == '.') {
      if (it->is_directory()) it.disable_recursion_pending();
      continue;
    }
    if (it->is_regular_file() && ingest::HasSessionExtension(name)) {
      files.push_back(fs::relative(it->path(), folder).generic_string());
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

// The demonstrator of a file: ingest.demonstrator_pattern's first group (or
// whole match) in the file's name, or the name's stem.
std::string DemonstratorOf(const std::string& file, const IngestOptions& options) {
  const std::string stem = fs::path(file).stem().string();
  if (options.demonstrator_pattern.empty()) return stem;
  const std::regex pattern(options.demonstrator_pattern);
  std::smatch match;
  const std::string name = fs::path(file).filename().string();
  if (!std::regex_search(name, match, pattern)) {
    throw InputError(file, "the file name does not match ingest.demonstrator_pattern = " +
                               Excerpt(options.demonstrator_pattern));
  }
  const std::string who = match.size() > 1 && match[1].matched ? match[1].str() : match[0].str();
  if (who.empty()) {
    throw InputError(file, "ingest.demonstrator_pattern = " + Excerpt(options.demonstrator_pattern) +
                               " matches an empty demonstrator in the file name");
  }
  return who;
}

// The channel names of the first log.
std::vector<std::string> Channels(const std::string& path, const IngestOptions& options,
                                  ingest::LogFormat format) {
  switch (format) {
    case ingest::LogFormat::kBag: return BagJointNames(path, "/joint_states", options);
    case ingest::LogFormat::kHdf5: {
      // HDF5 observations are unnamed: q1 .. qN.
      Hdf5Request request;
      request.columns = true;
      const int columns = ReadHdf5Isolated(path, request, options).columns;
      std::vector<std::string> names;
      for (int k = 1; k <= columns; ++k) names.push_back("q" + std::to_string(k));
      return names;
    }
    default: return CsvChannels(path, options);
  }
}

}  // namespace

std::string DatasetFolder(const std::string& dataset) {
  if (fs::is_regular_file(dataset)) {
    const fs::path parent = fs::absolute(dataset).parent_path();
    return parent.lexically_normal().string();
  }
  return dataset;
}

bool HasManifest(const std::string& dataset) {
  return fs::is_directory(dataset) && fs::exists(fs::path(dataset) / "dataset.yaml");
}

std::string InferredManifestYaml(const std::string& dataset, const IngestOptions& options) {
  if (!fs::exists(dataset)) throw InputError(dataset, "dataset folder not found");
  const std::string folder = DatasetFolder(dataset);
  std::vector<std::string> files;
  if (fs::is_regular_file(dataset)) {
    files.push_back(fs::path(dataset).filename().string());
  } else if (fs::is_directory(dataset)) {
    files = SessionFiles(dataset);
  } else {
    throw InputError(dataset, "is neither a dataset folder nor a session file");
  }
  if (files.empty()) {
    throw InputError(dataset, "has no dataset.yaml and no session logs (.csv, .tsv, .h5, .hdf5, "
                              ".hdf, .bag) to infer one from");
  }
  const std::string first = (fs::path(folder) / files.front()).string();
  const std::vector<std::string> channels = Channels(first, options, ingest::FormatOf(first));

  YAML::Emitter out;
  out << YAML::BeginMap;
  out << YAML::Key << "name" << YAML::Value
      << fs::path(fs::absolute(dataset).lexically_normal()).filename().replace_extension().string();
  out << YAML::Key << "channels" << YAML::Value << YAML::Flow << channels;
  std::set<std::string> levels;
  YAML::Node sessions(YAML::NodeType::Sequence);
  for (const auto& file : files) {
    const std::string path = (fs::path(folder) / file).string();
    if (ingest::FormatOf(path) != ingest::LogFormat::kHdf5) {
      YAML::Node s;
      s["file"] = file;
      s["demonstrator"] = DemonstratorOf(path, options);
      sessions.push_back(s);
      continue;
    }
    Hdf5Request request;
    request.operators = true;
    const Hdf5Contents contents = ReadHdf5Isolated(path, request, options);
    const std::map<int, Hdf5Operator>& operators = contents.operators;
    for (int demo : contents.demos) {
      YAML::Node s;
      s["file"] = file;
      s["demo"] = demo;
      if (const auto it = operators.find(demo); it != operators.end()) {
        s["demonstrator"] = it->second.name;
        s["skill"] = it->second.level;
        levels.insert(it->second.level);
      } else {
        s["demonstrator"] = DemonstratorOf(path, options);
      }
      sessions.push_back(s);
    }
  }
  if (!levels.empty()) out << YAML::Key << "skill_levels" << YAML::Value << YAML::Flow << kRobomimicLevels;
  out << YAML::Key << "sessions" << YAML::Value << YAML::BeginSeq;
  for (const auto& s : sessions) out << YAML::Flow << s;
  out << YAML::EndSeq << YAML::EndMap;
  return std::string("# Inferred by demoplan from ") + fs::path(dataset).filename().string() +
         ": one session per file or HDF5 demo. Edit and keep as dataset.yaml.\n" + out.c_str() +
         "\n";
}

}  // namespace demoplan
