#ifndef DEMOPLAN_SCHEMAS_ARTIFACT_H_
#define DEMOPLAN_SCHEMAS_ARTIFACT_H_

#include <cstdint>
#include <map>
#include <string>
#include <variant>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

namespace demoplan {

struct SchemaSpec;  // schemas/archive.h

// The element types an artifact's datasets may have.
enum class DType { kFloat64, kFloat32, kInt64, kInt32, kUInt8, kString };
const char* DTypeName(DType dtype);            // "float64", ...
DType DTypeFromName(const std::string& name);  // throws std::invalid_argument

// One n-dimensional dataset, stored row-major (C order, as h5py shows it).
struct Array {
  using Storage = std::variant<std::vector<double>, std::vector<float>,
                               std::vector<std::int64_t>, std::vector<std::int32_t>,
                               std::vector<std::uint8_t>, std::vector<std::string>>;
  std::vector<std::int64_t> shape;
  Storage data;

  DType dtype() const;
  std::int64_t size() const;  // number of elements
};

// What the store records about how an artifact was made. Not part of the
// content hash: two runs that produce the same data have the same hash.
struct ArtifactHeader {
  std::string demoplan_version;
  std::string stage;
  int stage_version = 0;
  nlohmann::json params = nlohmann::json::object();  // canonical parameters
  std::vector<std::string> inputs;                   // content hashes of inputs
  // Files outside the store that the stage read (session logs, the robot
  // model, its meshes): absolute path -> SHA-256 of the contents.
  nlohmann::json files = nlohmann::json::object();
  // The cache key the store files it under: a hash of stage, stage_version,
  // params, inputs and files ("" for an artifact made outside any store).
  std::string key;
  std::string content_hash;
  std::string created;  // ISO 8601, UTC
};

// An immutable intermediate file in memory: a typed collection of named
// datasets plus small JSON metadata. Typed views (Trajectories, Graph, ...)
// convert to and from it; the store reads and writes it as HDF5.
class Artifact {
 public:
  Artifact() = default;
  Artifact(std::string type, int schema_version)
      : type_(std::move(type)), schema_version_(schema_version) {}

  const std::string& type() const { return type_; }
  int schema_version() const { return schema_version_; }

  ArtifactHeader& header() { return header_; }
  const ArtifactHeader& header() const { return header_; }

  // Small structured metadata (counts, messages, names); stored as the
  // `meta` attribute in canonical JSON and covered by the content hash.
  nlohmann::json& meta() { return meta_; }
  const nlohmann::json& meta() const { return meta_; }

  const std::map<std::string, Array>& arrays() const { return arrays_; }
  bool Has(const std::string& name) const { return arrays_.count(name) > 0; }
  const Array& Get(const std::string& name) const;  // throws InputError
  void Set(const std::string& name, Array array);

  // Typed puts and gets. Names may contain '/' (HDF5 groups).
  void PutMatrix(const std::string& name, const Eigen::MatrixXd& m);
  void PutMatrixF(const std::string& name, const Eigen::MatrixXf& m);
  void PutVector(const std::string& name, const Eigen::VectorXd& v);
  void PutDoubles(const std::string& name, std::vector<double> v);
  void PutInts(const std::string& name, std::vector<std::int64_t> v);
  void PutInt32s(const std::string& name, std::vector<std::int32_t> v,
                 std::vector<std::int64_t> shape = {});
  void PutBytes(const std::string& name, std::vector<std::uint8_t> v,
                std::vector<std::int64_t> shape = {});
  void PutStrings(const std::string& name, std::vector<std::string> v);

  Eigen::MatrixXd GetMatrix(const std::string& name) const;  // 2-D float64
  Eigen::MatrixXf GetMatrixF(const std::string& name) const;  // 2-D float32
  Eigen::VectorXd GetVector(const std::string& name) const;  // 1-D float64
  std::vector<double> GetDoubles(const std::string& name) const;
  std::vector<std::int64_t> GetInts(const std::string& name) const;
  std::vector<std::int32_t> GetInt32s(const std::string& name) const;
  std::vector<std::uint8_t> GetBytes(const std::string& name) const;
  std::vector<std::string> GetStrings(const std::string& name) const;

  // SHA-256 over type, version, meta and every dataset (name, dtype, shape,
  // bytes) in name order. Independent of the header.
  std::string ComputeContentHash() const;

  // Where this artifact was read from ("" when built in memory); used in
  // error messages.
  const std::string& source() const { return source_; }
  void set_source(std::string source) { source_ = std::move(source); }

 private:
  std::string type_;
  int schema_version_ = 0;
  ArtifactHeader header_;
  nlohmann::json meta_ = nlohmann::json::object();
  std::map<std::string, Array> arrays_;
  std::string source_;
};

// The bytes of `artifact` as the HDF5 file WriteArtifactFile writes to
// `path` (named in errors). Validates it and sets header().content_hash.
std::string ArtifactFileImage(Artifact& artifact, const std::string& path);

// Writes `artifact` to `path` as HDF5: to a temporary file beside it, flushed
// and fsync'ed, then renamed. Sets header().content_hash. A crash leaves no
// file at `path`.
void WriteArtifactFile(Artifact& artifact, const std::string& path);

struct ReadOptions {
  // Recompute the content hash and compare it with the stored one.
  bool verify_hash = true;
  // Refuse anything but this type ("" accepts every type).
  std::string expected_type;
};

// Reads and validates an artifact against its schema (schemas/defs). Throws
// InputError naming the file for an unreadable file, an unknown type or
// version, a dataset that is missing or of the wrong dtype or shape, or a
// content hash that does not match.
Artifact ReadArtifactFile(const std::string& path, const ReadOptions& options = {});

// Only the header and type/version, without the datasets (for `inspect`,
// `status`).
struct ArtifactSummary {
  std::string type;
  int schema_version = 0;
  ArtifactHeader header;
  nlohmann::json meta;
  struct Dataset {
    std::string name;
    std::string dtype;
    std::vector<std::int64_t> shape;
  };
  std::vector<Dataset> datasets;
};
ArtifactSummary ReadArtifactSummary(const std::string& path);

std::string DemoplanVersion();

}  // namespace demoplan

#endif  // DEMOPLAN_SCHEMAS_ARTIFACT_H_
