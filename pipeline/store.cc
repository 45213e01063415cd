#include "pipeline/store.h"

#include <algorithm>
#include <filesystem>

#include "common/error.h"
#include "common/file_io.h"
#include "common/hash.h"

namespace demoplan {

namespace fs = std::filesystem;

namespace {

constexpr std::uint64_t kMaxDigestBytes = 4096;
constexpr std::uint64_t kMaxRunRecordBytes = 64u << 20;

std::string DigestPath(const std::string& artifact_path) { return artifact_path + ".sha256"; }

// Names the store makes: a type is a lower-case word, a key 64 hex digits.
// Anything else (from a run record, say) never becomes a path.
bool IsStoreType(const std::string& type) {
  return !type.empty() && type.size() <= 64 &&
         std::all_of(type.begin(), type.end(), [](char c) {
           return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_';
         });
}
bool IsStoreKey(const std::string& key) {
  return key.size() == 64 && std::all_of(key.begin(), key.end(), [](char c) {
           return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f');
         });
}

// A run record as `plan`, `assess`, `status` and `run` read it; anything
// else in runs/ is refused with the file named, never half-trusted.
void CheckRunRecord(const nlohmann::json& record, const std::string& path) {
  const auto fail = [&](const std::string& what) {
    throw InputError(path, "malformed run record: " + what +
                               " (move the file out of runs/ to continue)");
  };
  if (!record.is_object()) fail("not a JSON object");
  if (!record.contains("status") || !record.at("status").is_string()) fail("no 'status' text");
  if (record.contains("params") && !record.at("params").is_object()) fail("'params' is not an object");
  if (record.contains("dataset_fingerprint") && !record.at("dataset_fingerprint").is_string()) {
    fail("'dataset_fingerprint' is not text");
  }
  if (!record.contains("stages") || !record.at("stages").is_array()) fail("no 'stages' list");
  for (const auto& s : record.at("stages")) {
    if (!s.is_object() || !s.contains("name") || !s.at("name").is_string()) {
      fail("a stage entry without a 'name'");
    }
    const std::string name = Excerpt(s.at("name").get<std::string>());
    if (s.contains("type") && !(s.at("type").is_string() && IsStoreType(s.at("type")))) {
      fail("stage '" + name + "': 'type' is not an artifact type");
    }
    if (s.contains("key") && !s.at("key").is_null() &&
        !(s.at("key").is_string() && IsStoreKey(s.at("key")))) {
      fail("stage '" + name + "': 'key' is not a cache key");
    }
    if (s.contains("version") && !s.at("version").is_number_integer()) {
      fail("stage '" + Excerpt(s.at("name").get<std::string>()) + "': 'version' is not an integer");
    }
  }
}

}  // namespace

std::string CacheKeyOf(const std::string& stage, int stage_version, const nlohmann::json& params,
                       const std::vector<std::string>& input_hashes, const nlohmann::json& files) {
  nlohmann::json ingredients = {{"stage", stage},
                                {"stage_version", stage_version},
                                {"params", params},
                                {"inputs", input_hashes}};
  if (!files.empty()) ingredients["files"] = files;
  return Sha256Hex(CanonicalJson(ingredients));
}

std::string CacheKeyOf(const ArtifactHeader& header) {
  return CacheKeyOf(header.stage, header.stage_version, header.params, header.inputs, header.files);
}

Store::Store(std::string workdir) : workdir_(std::move(workdir)) {}

std::string Store::PathFor(const std::string& type, const std::string& key) const {
  return (fs::path(workdir_) / "store" / type / (key + ".h5")).string();
}

std::optional<Artifact> Store::Load(const std::string& type, const std::string& key,
                                    std::string* problem) const {
  const std::string path = PathFor(type, key);
  const auto untrusted = [&](const std::string& why) -> std::optional<Artifact> {
    if (problem) *problem = path + ": " + why + "; recomputing";
    return std::nullopt;
  };
  if (!IsStoreType(type) || !IsStoreKey(key)) return untrusted("not a name the store makes");
  std::error_code ec;
  const auto status = fs::symlink_status(path, ec);
  if (ec || status.type() == fs::file_type::not_found) return std::nullopt;
  if (status.type() != fs::file_type::regular) return untrusted("not a regular file");
  const std::string digest_path = DigestPath(path);
  if (!fs::exists(fs::symlink_status(digest_path, ec))) {
    // Not written by Put, which writes the digest first: not trusted.
    return untrusted("incomplete (no digest)");
  }
  try {
    const std::string recorded =
        ReadBoundedFile(digest_path, kMaxDigestBytes, "a digest's size", "digest").substr(0, 64);
    if (recorded != Sha256File(path)) return untrusted("digest mismatch (corrupt file)");
    ReadOptions options;
    options.expected_type = type;
    Artifact artifact = ReadArtifactFile(path, options);
    const ArtifactHeader& header = artifact.header();
    if (header.key.empty()) return untrusted("records no cache key (made by an older demoplan)");
    if (header.key != key) {
      return untrusted("records key " + header.key.substr(0, 12) +
                       ", not its file name's (copied or swapped?)");
    }
    if (CacheKeyOf(header) != key) {
      return untrusted("its recorded stage '" + Excerpt(header.stage) +
                       "', parameters, inputs and files do not give its key (swapped or edited?)");
    }
    return artifact;
  } catch (const InputError& e) {
    return untrusted(e.problem());
  }
}

bool Store::Contains(const std::string& type, const std::string& key, std::string* problem) const {
  return Load(type, key, problem).has_value();
}

void Store::Put(const std::string& type, const std::string& key, Artifact& artifact) const {
  const std::string path = PathFor(type, key);
  artifact.header().key = key;
  const std::string image = ArtifactFileImage(artifact, path);
  // Whatever holds the digest's place (a stale digest, an empty folder) goes.
  std::error_code ignored;
  fs::remove(DigestPath(path), ignored);
  // The digest goes first, each file whole or not at all (WriteOutputFile):
  // a crash between the two leaves a digest without its artifact, which
  // nothing reads, never an artifact without its digest. A digest that
  // outlives a failed write vouches for no file of other bytes.
  WriteOutputFile(DigestPath(path), Sha256Hex(image) + "\n");
  try {
    WriteOutputFile(path, image);
  } catch (...) {
    fs::remove(DigestPath(path), ignored);
    throw;
  }
  // Downstream stages see the same artifact whether it was just computed or
  // loaded from the store.
  artifact.set_source(path);
}

Artifact Store::Get(const std::string& type, const std::string& key) const {
  std::string problem;
  auto artifact = Load(type, key, &problem);
  if (!artifact) throw InputError(PathFor(type, key), problem.empty() ? "not in the store" : problem);
  return std::move(*artifact);
}

std::string Store::ContentHashOf(const std::string& type, const std::string& key) const {
  return ReadArtifactSummary(PathFor(type, key)).header.content_hash;
}

std::vector<Store::VerifyProblem> Store::Verify(int* checked) const {
  std::vector<VerifyProblem> problems;
  std::error_code ec;
  if (fs::exists(workdir_, ec) && !fs::is_directory(workdir_, ec)) {
    throw InputError(workdir_, "is not a folder (expected a workdir)");
  }
  const fs::path root = fs::path(workdir_) / "store";
  std::vector<fs::path> files;
  if (fs::is_directory(root, ec)) {
    for (auto it = fs::recursive_directory_iterator(root, ec);
         !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
      const std::string name = it->path().filename().string();
      if (it->path().extension() == ".h5" && name.front() != '.') files.push_back(it->path());
      if (it->is_directory() && it.depth() >= 1) it.disable_recursion_pending();
    }
  }
  std::sort(files.begin(), files.end());
  for (const auto& file : files) {
    const std::string path = file.string();
    const std::string type = file.parent_path().filename().string();
    const std::string key = file.stem().string();
    std::string problem;
    if (!Contains(type, key, &problem)) {
      std::string why = problem.empty() ? "not trusted" : problem;
      if (why.rfind(path + ": ", 0) == 0) why = why.substr(path.size() + 2);
      const std::string suffix = "; recomputing";
      if (why.size() > suffix.size() && why.compare(why.size() - suffix.size(), suffix.size(), suffix) == 0) {
        why.resize(why.size() - suffix.size());
      }
      problems.push_back({path, why});
    }
  }
  if (checked) *checked = static_cast<int>(files.size());
  return problems;
}

std::vector<std::string> Store::RunRecords() const {
  std::vector<std::string> records;
  const fs::path dir = fs::path(workdir_) / "runs";
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return records;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    if (entry.path().extension() == ".json" && entry.path().filename().string().front() != '.') {
      records.push_back(entry.path().string());
    }
  }
  std::sort(records.begin(), records.end());  // run ids start with a UTC time stamp
  return records;
}

nlohmann::json Store::ReadRunRecord(const std::string& path) const {
  const std::string text = ReadBoundedFile(path, kMaxRunRecordBytes, "a run record's 64 MB",
                                           "run record");
  nlohmann::json record;
  try {
    record = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception&) {
    throw InputError(path, "malformed run record: not JSON (move the file out of runs/ to continue)");
  }
  CheckRunRecord(record, path);
  return record;
}

std::optional<nlohmann::json> Store::LatestRunRecord() const {
  const auto records = RunRecords();
  for (auto it = records.rbegin(); it != records.rend(); ++it) {
    nlohmann::json record = ReadRunRecord(*it);
    // A failed run stored what it finished, but its record does not
    // describe a complete state of the workdir.
    if (record.at("status") == "ok") return record;
  }
  return std::nullopt;
}

void Store::WriteRunRecord(const std::string& run_id, const nlohmann::json& record) const {
  WriteOutputFile((fs::path(workdir_) / "runs" / (run_id + ".json")).string(),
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
      if (!s.contains("key") || !s.at("key").is_string() || !s.contains("type") ||
          !s.at("type").is_string()) {
        break;
      }
      return store.Get(s.at("type").get<std::string>(), s.at("key").get<std::string>());
    }
  }
  throw InputError(workdir, "the newest run did not produce stage '" + stage +
                                "'; run `demoplan run --workdir " + workdir + "`");
}

}  // namespace demoplan
