#include "pipeline/store.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>

#include "schemas/error.h"
#include "schemas/hash.h"

namespace demoplan {

namespace fs = std::filesystem;

namespace {

std::string ReadSmallFile(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

std::string DigestPath(const std::string& artifact_path) { return artifact_path + ".sha256"; }

}  // namespace

void WriteFileAtomically(const std::string& path, const std::string& text) {
  const fs::path target(path);
  if (target.has_parent_path()) fs::create_directories(target.parent_path());
  const fs::path temporary =
      target.parent_path() / ("." + target.filename().string() + ".tmp-" + std::to_string(::getpid()));
  {
    const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0) throw InputError(temporary.string(), "cannot be created");
    std::size_t written = 0;
    while (written < text.size()) {
      const ssize_t n = ::write(fd, text.data() + written, text.size() - written);
      if (n <= 0) {
        ::close(fd);
        fs::remove(temporary);
        throw InputError(temporary.string(), "write failed (disk full?)");
      }
      written += static_cast<std::size_t>(n);
    }
    ::fsync(fd);
    ::close(fd);
  }
  fs::rename(temporary, target);
}

Store::Store(std::string workdir) : workdir_(std::move(workdir)) {}

std::string Store::PathFor(const std::string& type, const std::string& key) const {
  return (fs::path(workdir_) / "store" / type / (key + ".h5")).string();
}

bool Store::Contains(const std::string& type, const std::string& key, std::string* problem) const {
  const std::string path = PathFor(type, key);
  if (!fs::exists(path)) return false;
  const std::string digest_path = DigestPath(path);
  if (!fs::exists(digest_path)) {
    // The writer died between the artifact and its digest: not trusted.
    if (problem) *problem = path + ": incomplete (no digest); recomputing";
    return false;
  }
  const std::string recorded = ReadSmallFile(digest_path).substr(0, 64);
  const std::string actual = Sha256File(path);
  if (recorded != actual) {
    if (problem) *problem = path + ": digest mismatch (corrupt file); recomputing";
    return false;
  }
  return true;
}

void Store::Put(const std::string& type, const std::string& key, Artifact& artifact) const {
  const std::string path = PathFor(type, key);
  // A stale digest must never vouch for the new file.
  std::error_code ignored;
  fs::remove(DigestPath(path), ignored);
  WriteArtifactFile(artifact, path);
  WriteFileAtomically(DigestPath(path), Sha256File(path) + "\n");
  // Downstream stages see the same artifact whether it was just computed or
  // loaded from the store.
  artifact.set_source(path);
}

Artifact Store::Get(const std::string& type, const std::string& key) const {
  const std::string path = PathFor(type, key);
  std::string problem;
  if (!Contains(type, key, &problem)) {
    throw InputError(path, problem.empty() ? "not in the store" : problem);
  }
  ReadOptions options;
  options.expected_type = type;
  return ReadArtifactFile(path, options);
}

std::string Store::ContentHashOf(const std::string& type, const std::string& key) const {
  return ReadArtifactSummary(PathFor(type, key)).header.content_hash;
}

std::vector<Store::VerifyProblem> Store::Verify(int* checked) const {
  std::vector<VerifyProblem> problems;
  int count = 0;
  const fs::path root = fs::path(workdir_) / "store";
  if (!fs::exists(root)) {
    if (checked) *checked = 0;
    return problems;
  }
  std::vector<fs::path> files;
  for (const auto& entry : fs::recursive_directory_iterator(root)) {
    if (entry.is_regular_file() && entry.path().extension() == ".h5" &&
        entry.path().filename().string().front() != '.') {
      files.push_back(entry.path());
    }
  }
  std::sort(files.begin(), files.end());
  for (const auto& file : files) {
    ++count;
    const std::string path = file.string();
    const std::string type = file.parent_path().filename().string();
    const std::string key = file.stem().string();
    std::string problem;
    if (!Contains(type, key, &problem)) {
      problems.push_back({path, problem.empty() ? "not trusted" : problem});
      continue;
    }
    try {
      ReadOptions options;
      options.expected_type = type;
      ReadArtifactFile(path, options);
    } catch (const InputError& e) {
      problems.push_back({path, e.problem()});
    }
  }
  if (checked) *checked = count;
  return problems;
}

std::vector<std::string> Store::RunRecords() const {
  std::vector<std::string> records;
  const fs::path dir = fs::path(workdir_) / "runs";
  if (!fs::exists(dir)) return records;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() == ".json" && entry.path().filename().string().front() != '.') {
      records.push_back(entry.path().string());
    }
  }
  std::sort(records.begin(), records.end());  // run ids start with a UTC time stamp
  return records;
}

std::optional<nlohmann::json> Store::LatestRunRecord() const {
  const auto records = RunRecords();
  for (auto it = records.rbegin(); it != records.rend(); ++it) {
    try {
      auto record = nlohmann::json::parse(ReadSmallFile(*it));
      // A failed run stored what it finished, but its record does not
      // describe a complete state of the workdir.
      if (record.value("status", "") == "ok") return record;
    } catch (const nlohmann::json::exception&) {
      continue;  // a record cut short is ignored
    }
  }
  return std::nullopt;
}

void Store::WriteRunRecord(const std::string& run_id, const nlohmann::json& record) const {
  WriteFileAtomically((fs::path(workdir_) / "runs" / (run_id + ".json")).string(),
                      record.dump(2) + "\n");
}

Artifact LatestStageArtifact(const std::string& workdir, const std::string& stage) {
  Store store(workdir);
  const auto record = store.LatestRunRecord();
  if (!record) {
    throw InputError(workdir, "no run recorded in this workdir; run `demoplan run --workdir " +
                                  workdir + "` first");
  }
  for (const auto& s : record->at("stages")) {
    if (s.at("name") == stage) {
      if (!s.contains("key") || s.at("key").is_null()) break;
      return store.Get(s.at("type").get<std::string>(), s.at("key").get<std::string>());
    }
  }
  throw InputError(workdir, "the newest run did not produce stage '" + stage +
                                "'; run `demoplan run --workdir " + workdir + "`");
}

}  // namespace demoplan
