#ifndef DEMOPLAN_PIPELINE_STORE_H_
#define DEMOPLAN_PIPELINE_STORE_H_

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "schemas/artifact.h"

namespace demoplan {

// The artifacts of one workdir: <workdir>/store/<type>/<key>.h5, each with a
// <key>.h5.sha256 beside it holding the digest of the whole file. An
// artifact is trusted only when both exist and agree. The digest is written
// first, of the bytes about to be written, and the file after it, each whole
// or not at all: a run killed at any moment leaves nothing a later run
// trusts wrongly.
class Store {
 public:
  explicit Store(std::string workdir);

  const std::string& workdir() const { return workdir_; }
  std::string PathFor(const std::string& type, const std::string& key) const;

  // The artifact stored under this key, if present and intact. A present but
  // corrupt one is reported through `problem` and treated as absent.
  // Intact means: the file's digest matches its .sha256, it reads and
  // validates against its schema, its data hash to its content hash, it is
  // of the type its folder names, and the key it records is its file name
  // and is the key of the stage, parameters, inputs and files it records
  // (so a file copied over another's place is not trusted).
  bool Contains(const std::string& type, const std::string& key,
                std::string* problem = nullptr) const;
  // The same, returning the artifact it read.
  std::optional<Artifact> Load(const std::string& type, const std::string& key,
                               std::string* problem = nullptr) const;
  // Writes atomically and records the digest; sets the content hash.
  void Put(const std::string& type, const std::string& key, Artifact& artifact) const;
  // Loads and verifies (file digest, schema, content hash).
  Artifact Get(const std::string& type, const std::string& key) const;
  // The content hash recorded in a stored artifact's header.
  std::string ContentHashOf(const std::string& type, const std::string& key) const;

  struct VerifyProblem {
    std::string path;
    std::string problem;
  };
  // Re-hashes every stored artifact; `checked` counts the files looked at.
  std::vector<VerifyProblem> Verify(int* checked) const;

  // Run records (<workdir>/runs/<id>.json), newest last.
  std::vector<std::string> RunRecords() const;
  std::optional<nlohmann::json> LatestRunRecord() const;
  // One record, read and checked (exit 2 naming the file when malformed).
  nlohmann::json ReadRunRecord(const std::string& path) const;
  void WriteRunRecord(const std::string& run_id, const nlohmann::json& record) const;

 private:
  std::string workdir_;
};

// The artifact the newest run of `workdir` stored for `stage`, loaded and
// verified. Throws InputError ("run `demoplan run` first") when there is
// none. For commands that query a finished run (`plan`, `assess`).
Artifact LatestStageArtifact(const std::string& workdir, const std::string& stage);

// The cache key of a stage run: SHA-256 of canonical JSON of the stage's
// name and version, its parameters, the content hashes of its inputs and
// the files it read (path -> SHA-256; left out when there are none).
std::string CacheKeyOf(const std::string& stage, int stage_version, const nlohmann::json& params,
                       const std::vector<std::string>& input_hashes, const nlohmann::json& files);
// The key an artifact's header says it was made under, recomputed.
std::string CacheKeyOf(const ArtifactHeader& header);

}  // namespace demoplan

#endif  // DEMOPLAN_PIPELINE_STORE_H_
