#include "schemas/artifact.h"

#include <fcntl.h>
#include <hdf5.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <mutex>
#include <stdexcept>

#include "common/error.h"
#include "common/file_io.h"
#include "common/hash.h"
#include "common/hdf5_file.h"
#include "common/time.h"
#include "schemas/schema.h"

namespace demoplan {
namespace {

namespace fs = std::filesystem;

using Handle = Hdf5Handle;

hid_t NativeType(DType dtype) {
  switch (dtype) {
    case DType::kFloat64: return H5T_NATIVE_DOUBLE;
    case DType::kFloat32: return H5T_NATIVE_FLOAT;
    case DType::kInt64: return H5T_NATIVE_INT64;
    case DType::kInt32: return H5T_NATIVE_INT32;
    case DType::kUInt8: return H5T_NATIVE_UINT8;
    case DType::kString: break;
  }
  return -1;
}

hid_t FileType(DType dtype) {
  switch (dtype) {
    case DType::kFloat64: return H5T_IEEE_F64LE;
    case DType::kFloat32: return H5T_IEEE_F32LE;
    case DType::kInt64: return H5T_STD_I64LE;
    case DType::kInt32: return H5T_STD_I32LE;
    case DType::kUInt8: return H5T_STD_U8LE;
    case DType::kString: break;
  }
  return -1;
}

hid_t MakeStringType() {
  hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, H5T_VARIABLE);
  H5Tset_cset(type, H5T_CSET_UTF8);
  return type;
}

void WriteStringAttribute(hid_t object, const char* name, const std::string& value) {
  Handle type(MakeStringType(), H5Tclose);
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle attribute(H5Acreate2(object, name, type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT),
                   H5Aclose);
  const char* data = value.c_str();
  if (!attribute.ok() || H5Awrite(attribute.get(), type.get(), &data) < 0) {
    throw std::runtime_error(std::string("HDF5: cannot write attribute ") + name);
  }
}

void WriteIntAttribute(hid_t object, const char* name, std::int64_t value) {
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle attribute(
      H5Acreate2(object, name, H5T_STD_I64LE, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!attribute.ok() || H5Awrite(attribute.get(), H5T_NATIVE_INT64, &value) < 0) {
    throw std::runtime_error(std::string("HDF5: cannot write attribute ") + name);
  }
}

bool HasAttribute(hid_t object, const char* name) { return H5Aexists(object, name) > 0; }

std::string ReadStringAttribute(hid_t object, const char* name, const std::string& path) {
  if (!HasAttribute(object, name)) {
    throw InputError(path, std::string("not a demoplan artifact: attribute '") + name +
                               "' is missing");
  }
  Handle attribute(H5Aopen(object, name, H5P_DEFAULT), H5Aclose);
  Handle file_type(H5Aget_type(attribute.get()), H5Tclose);
  if (H5Tget_class(file_type.get()) != H5T_STRING) {
    throw InputError(path, std::string("attribute '") + name + "' is not a string");
  }
  if (H5Tis_variable_str(file_type.get()) > 0) {
    Handle type(MakeStringType(), H5Tclose);
    char* data = nullptr;
    if (H5Aread(attribute.get(), type.get(), &data) < 0 || data == nullptr) {
      throw InputError(path, std::string("attribute '") + name + "' cannot be read");
    }
    std::string value(data);
    H5free_memory(data);
    return value;
  }
  const std::size_t size = H5Tget_size(file_type.get());
  std::string value(size, '\0');
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(type.get(), size);
  if (H5Aread(attribute.get(), type.get(), value.data()) < 0) {
    throw InputError(path, std::string("attribute '") + name + "' cannot be read");
  }
  value.resize(std::strlen(value.c_str()));
  return value;
}

std::int64_t ReadIntAttribute(hid_t object, const char* name, const std::string& path) {
  if (!HasAttribute(object, name)) {
    throw InputError(path, std::string("not a demoplan artifact: attribute '") + name +
                               "' is missing");
  }
  Handle attribute(H5Aopen(object, name, H5P_DEFAULT), H5Aclose);
  std::int64_t value = 0;
  if (H5Aread(attribute.get(), H5T_NATIVE_INT64, &value) < 0) {
    throw InputError(path, std::string("attribute '") + name + "' is not an integer");
  }
  return value;
}

nlohmann::json ParseJsonAttribute(const std::string& text, const char* name,
                                  const std::string& path) {
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception&) {
    throw InputError(path, std::string("attribute '") + name + "' is not valid JSON");
  }
}

void WriteDataset(hid_t file, const std::string& name, const Array& array) {
  std::vector<hsize_t> dims(array.shape.begin(), array.shape.end());
  Handle space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose);
  Handle lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose);
  H5Pset_create_intermediate_group(lcpl.get(), 1);
  const DType dtype = array.dtype();
  if (dtype == DType::kString) {
    Handle type(MakeStringType(), H5Tclose);
    Handle dataset(H5Dcreate2(file, name.c_str(), type.get(), space.get(), lcpl.get(),
                              H5P_DEFAULT, H5P_DEFAULT),
                   H5Dclose);
    const auto& strings = std::get<std::vector<std::string>>(array.data);
    std::vector<const char*> pointers;
    pointers.reserve(strings.size());
    for (const auto& s : strings) pointers.push_back(s.c_str());
    if (!dataset.ok() ||
        (!pointers.empty() &&
         H5Dwrite(dataset.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, pointers.data()) < 0)) {
      throw std::runtime_error("HDF5: cannot write dataset " + name);
    }
    return;
  }
  Handle dataset(H5Dcreate2(file, name.c_str(), FileType(dtype), space.get(), lcpl.get(),
                            H5P_DEFAULT, H5P_DEFAULT),
                 H5Dclose);
  if (!dataset.ok()) throw std::runtime_error("HDF5: cannot create dataset " + name);
  const void* data = std::visit([](const auto& v) -> const void* { return v.data(); }, array.data);
  if (array.size() > 0 &&
      H5Dwrite(dataset.get(), NativeType(dtype), H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0) {
    throw std::runtime_error("HDF5: cannot write dataset " + name);
  }
}

template <typename T>
Array::Storage ReadNumeric(hid_t dataset, hid_t native, std::uint64_t count) {
  std::vector<T> values(static_cast<std::size_t>(count));
  if (count > 0 && H5Dread(dataset, native, H5S_ALL, H5S_ALL, H5P_DEFAULT, values.data()) < 0) {
    throw std::runtime_error("read failed");
  }
  return values;
}

DType DatasetDType(hid_t type, const std::string& path, const std::string& name) {
  const H5T_class_t cls = H5Tget_class(type);
  const std::size_t size = H5Tget_size(type);
  if (cls == H5T_FLOAT && size == 8) return DType::kFloat64;
  if (cls == H5T_FLOAT && size == 4) return DType::kFloat32;
  if (cls == H5T_INTEGER && size == 8) return DType::kInt64;
  if (cls == H5T_INTEGER && size == 4) return DType::kInt32;
  if (cls == H5T_INTEGER && size == 1) return DType::kUInt8;
  if (cls == H5T_STRING) return DType::kString;
  throw InputError(path, "dataset '" + name + "' has an element type demoplan does not use");
}

struct VisitState {
  std::vector<std::string> names;
};

herr_t CollectDatasets(hid_t, const char* name, const H5O_info_t* info, void* data) {
  if (info->type == H5O_TYPE_DATASET) static_cast<VisitState*>(data)->names.emplace_back(name);
  return 0;
}

std::vector<std::string> DatasetNames(hid_t file, const std::string& path) {
  VisitState state;
  if (H5Ovisit(file, H5_INDEX_NAME, H5_ITER_INC, CollectDatasets, &state) < 0) {
    throw InputError(path, "corrupt HDF5 file: its groups cannot be listed");
  }
  return state.names;
}

std::vector<std::int64_t> DatasetShape(hid_t dataset) {
  Handle space(H5Dget_space(dataset), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  std::vector<hsize_t> dims(rank > 0 ? rank : 0);
  if (rank > 0) H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr);
  return std::vector<std::int64_t>(dims.begin(), dims.end());
}

Array ReadDataset(hid_t file, const std::string& name, const std::string& path) {
  Handle dataset(H5Dopen2(file, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!dataset.ok()) throw InputError(path, "dataset '" + name + "' cannot be opened");
  Handle type(H5Dget_type(dataset.get()), H5Tclose);
  Array array;
  array.shape = DatasetShape(dataset.get());
  // The declared shape is checked against the bytes the file holds before
  // anything is allocated: a few bytes of header can declare 10^12 values.
  // demoplan writes contiguous, uncompressed datasets, so every element
  // has its bytes in the file (a variable-length string at least one).
  std::uint64_t count = 1;
  for (auto d : array.shape) {
    if (d < 0 || __builtin_mul_overflow(count, static_cast<std::uint64_t>(d), &count)) {
      throw InputError(path, "dataset '" + name + "' declares an impossible shape");
    }
  }
  const std::uint64_t element_bytes =
      H5Tget_class(type.get()) == H5T_STRING ? 1 : std::max<std::size_t>(1, H5Tget_size(type.get()));
  std::uint64_t declared = 0;
  if (__builtin_mul_overflow(count, element_bytes, &declared) ||
      declared > H5Dget_storage_size(dataset.get())) {
    throw InputError(path, "dataset '" + name + "' declares " + std::to_string(count) +
                               " values but the file holds " +
                               std::to_string(H5Dget_storage_size(dataset.get())) +
                               " bytes of them (corrupt file?)");
  }
  try {
    switch (DatasetDType(type.get(), path, name)) {
      case DType::kFloat64:
        array.data = ReadNumeric<double>(dataset.get(), H5T_NATIVE_DOUBLE, count);
        break;
      case DType::kFloat32:
        array.data = ReadNumeric<float>(dataset.get(), H5T_NATIVE_FLOAT, count);
        break;
      case DType::kInt64:
        array.data = ReadNumeric<std::int64_t>(dataset.get(), H5T_NATIVE_INT64, count);
        break;
      case DType::kInt32:
        array.data = ReadNumeric<std::int32_t>(dataset.get(), H5T_NATIVE_INT32, count);
        break;
      case DType::kUInt8:
        array.data = ReadNumeric<std::uint8_t>(dataset.get(), H5T_NATIVE_UINT8, count);
        break;
      case DType::kString: {
        if (H5Tis_variable_str(type.get()) <= 0) {
          throw InputError(path, "dataset '" + name + "' holds fixed-length strings; "
                                 "demoplan writes variable-length UTF-8 strings");
        }
        Handle memtype(MakeStringType(), H5Tclose);
        std::vector<char*> pointers(static_cast<std::size_t>(count), nullptr);
        if (count > 0 && H5Dread(dataset.get(), memtype.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT,
                                 pointers.data()) < 0) {
          throw std::runtime_error("read failed");
        }
        std::vector<std::string> strings;
        strings.reserve(pointers.size());
        for (char* p : pointers) {
          strings.emplace_back(p ? p : "");
          if (p) H5free_memory(p);
        }
        array.data = std::move(strings);
        break;
      }
    }
  } catch (const std::runtime_error& e) {
    if (dynamic_cast<const InputError*>(&e)) throw;
    throw InputError(path, "dataset '" + name + "' cannot be read (corrupt file?)");
  }
  return array;
}

template <typename T>
const std::vector<T>& CheckedNumeric(const Array& array, const std::string& name, const std::string& where,
                                     const char* expected) {
  if (const auto* v = std::get_if<std::vector<T>>(&array.data)) return *v;
  throw InputError(where, "dataset '" + name + "' is " + DTypeName(array.dtype()) + ", expected " +
                              expected);
}

}  // namespace

const char* DTypeName(DType dtype) {
  switch (dtype) {
    case DType::kFloat64: return "float64";
    case DType::kFloat32: return "float32";
    case DType::kInt64: return "int64";
    case DType::kInt32: return "int32";
    case DType::kUInt8: return "uint8";
    case DType::kString: return "string";
  }
  return "?";
}

DType DTypeFromName(const std::string& name) {
  for (DType d : {DType::kFloat64, DType::kFloat32, DType::kInt64, DType::kInt32, DType::kUInt8,
                  DType::kString}) {
    if (name == DTypeName(d)) return d;
  }
  throw std::invalid_argument("unknown dtype '" + name + "'");
}

DType Array::dtype() const { return static_cast<DType>(data.index()); }

std::int64_t Array::size() const {
  return std::visit([](const auto& v) { return static_cast<std::int64_t>(v.size()); }, data);
}

std::string DemoplanVersion() { return DEMOPLAN_VERSION; }

const Array& Artifact::Get(const std::string& name) const {
  auto it = arrays_.find(name);
  if (it == arrays_.end()) {
    throw InputError(source_.empty() ? type_ : source_,
                     "dataset '" + name + "' is missing from this " + type_ + " artifact");
  }
  return it->second;
}

void Artifact::Set(const std::string& name, Array array) {
  std::int64_t count = 1;
  for (auto d : array.shape) count *= d;
  if (count != array.size()) {
    throw std::logic_error("Artifact::Set(" + name + "): shape does not match the element count");
  }
  arrays_[name] = std::move(array);
}

namespace {

// A matrix's entries in row-major order (the datasets' order), in one copy.
template <class Scalar>
Array RowMajorArray(const Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic>& m) {
  std::vector<Scalar> values(static_cast<std::size_t>(m.size()));
  Eigen::Map<Eigen::Matrix<Scalar, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(values.data(), m.rows(),
                                                                                     m.cols()) = m;
  return Array{{m.rows(), m.cols()}, std::move(values)};
}

}  // namespace

void Artifact::PutMatrix(const std::string& name, const Eigen::MatrixXd& m) { Set(name, RowMajorArray(m)); }

void Artifact::PutMatrixF(const std::string& name, const Eigen::MatrixXf& m) { Set(name, RowMajorArray(m)); }

void Artifact::PutVector(const std::string& name, const Eigen::VectorXd& v) {
  Set(name, Array{{v.size()}, std::vector<double>(v.data(), v.data() + v.size())});
}

void Artifact::PutDoubles(const std::string& name, std::vector<double> v) {
  const auto n = static_cast<std::int64_t>(v.size());
  Set(name, Array{{n}, std::move(v)});
}

void Artifact::PutInts(const std::string& name, std::vector<std::int64_t> v) {
  const auto n = static_cast<std::int64_t>(v.size());
  Set(name, Array{{n}, std::move(v)});
}

void Artifact::PutInt32s(const std::string& name, std::vector<std::int32_t> v,
                         std::vector<std::int64_t> shape) {
  if (shape.empty()) shape = {static_cast<std::int64_t>(v.size())};
  Set(name, Array{std::move(shape), std::move(v)});
}

void Artifact::PutBytes(const std::string& name, std::vector<std::uint8_t> v,
                        std::vector<std::int64_t> shape) {
  if (shape.empty()) shape = {static_cast<std::int64_t>(v.size())};
  Set(name, Array{std::move(shape), std::move(v)});
}

void Artifact::PutStrings(const std::string& name, std::vector<std::string> v) {
  const auto n = static_cast<std::int64_t>(v.size());
  Set(name, Array{{n}, std::move(v)});
}

Eigen::MatrixXd Artifact::GetMatrix(const std::string& name) const {
  const Array& a = Get(name);
  const std::string where = source_.empty() ? type_ : source_;
  if (a.shape.size() != 2) throw InputError(where, "dataset '" + name + "' is not 2-D");
  const auto& values = CheckedNumeric<double>(a, name, where, "float64");
  return Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      values.data(), a.shape[0], a.shape[1]);
}

Eigen::MatrixXf Artifact::GetMatrixF(const std::string& name) const {
  const Array& a = Get(name);
  const std::string where = source_.empty() ? type_ : source_;
  if (a.shape.size() != 2) throw InputError(where, "dataset '" + name + "' is not 2-D");
  const auto& values = CheckedNumeric<float>(a, name, where, "float32");
  return Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      values.data(), a.shape[0], a.shape[1]);
}

Eigen::VectorXd Artifact::GetVector(const std::string& name) const {
  auto values = GetDoubles(name);
  return Eigen::Map<const Eigen::VectorXd>(values.data(), static_cast<Eigen::Index>(values.size()));
}

std::vector<double> Artifact::GetDoubles(const std::string& name) const {
  return CheckedNumeric<double>(Get(name), name, source_.empty() ? type_ : source_, "float64");
}

std::vector<std::int64_t> Artifact::GetInts(const std::string& name) const {
  return CheckedNumeric<std::int64_t>(Get(name), name, source_.empty() ? type_ : source_, "int64");
}

std::vector<std::int32_t> Artifact::GetInt32s(const std::string& name) const {
  return CheckedNumeric<std::int32_t>(Get(name), name, source_.empty() ? type_ : source_, "int32");
}

std::vector<std::uint8_t> Artifact::GetBytes(const std::string& name) const {
  return CheckedNumeric<std::uint8_t>(Get(name), name, source_.empty() ? type_ : source_, "uint8");
}

std::vector<std::string> Artifact::GetStrings(const std::string& name) const {
  return CheckedNumeric<std::string>(Get(name), name, source_.empty() ? type_ : source_, "string");
}

std::string Artifact::ComputeContentHash() const {
  Sha256 sha;
  sha.UpdateField("demoplan-artifact");
  sha.UpdateField(type_);
  sha.UpdateU64(static_cast<std::uint64_t>(schema_version_));
  sha.UpdateField(CanonicalJson(meta_));
  for (const auto& [name, array] : arrays_) {
    sha.UpdateField(name);
    sha.UpdateField(DTypeName(array.dtype()));
    sha.UpdateU64(array.shape.size());
    for (auto d : array.shape) sha.UpdateU64(static_cast<std::uint64_t>(d));
    std::visit(
        [&sha](const auto& values) {
          using T = typename std::decay_t<decltype(values)>::value_type;
          if constexpr (std::is_same_v<T, std::string>) {
            for (const auto& s : values) sha.UpdateField(s);
          } else {
            sha.Update(values.data(), values.size() * sizeof(T));
          }
        },
        array.data);
  }
  return sha.HexDigest();
}

namespace {

// About the bytes an artifact's arrays take in its file.
std::size_t ArrayBytes(const Artifact& artifact) {
  std::size_t bytes = 0;
  for (const auto& [name, array] : artifact.arrays()) {
    std::visit(
        [&](const auto& values) {
          using T = typename std::decay_t<decltype(values)>::value_type;
          if constexpr (std::is_same_v<T, std::string>) {
            for (const auto& v : values) bytes += v.size() + 48;  // with HDF5's heap record
          } else {
            bytes += values.size() * sizeof(T);
          }
        },
        array.data);
  }
  return bytes;
}

}  // namespace

std::string ArtifactFileImage(Artifact& artifact, const std::string& path) {
  ValidateArtifact(artifact, path);
  ArtifactHeader& header = artifact.header();
  header.content_hash = artifact.ComputeContentHash();
  if (header.demoplan_version.empty()) header.demoplan_version = DemoplanVersion();
  if (header.created.empty()) header.created = IsoTimestamp();

  CheckOutputFile(path);
  // The file is built in memory (HDF5's core driver, no backing store) and
  // written by WriteOutputFile: a full disk then fails one write call of
  // ours, cleanly, instead of an HDF5 flush that leaves the library holding
  // a half-closed file (which crashed at exit).
  std::string image;
  {
    std::lock_guard<std::recursive_mutex> lock(Hdf5Mutex());
    SilenceHdf5();
    Handle fapl(H5Pcreate(H5P_FILE_ACCESS), H5Pclose);
    // The image grows by this much at a time: by the arrays' size, so that
    // a large artifact is not copied over and over as it grows.
    const std::size_t bytes = ArrayBytes(artifact);
    H5Pset_fapl_core(fapl.get(), std::max<std::size_t>(std::size_t{1} << 20, bytes + bytes / 16 + (1 << 16)), 0);
    H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_STRONG);
    const hid_t file = H5Fcreate(TemporaryPathFor(path).c_str(), H5F_ACC_EXCL, H5P_DEFAULT, fapl.get());
    if (file < 0) throw std::runtime_error("HDF5: cannot create an in-memory file for " + path);
    bool written = false;
    try {
      const hid_t root = file;
      WriteStringAttribute(root, "schema", artifact.type());
      WriteIntAttribute(root, "schema_version", artifact.schema_version());
      WriteStringAttribute(root, "demoplan_version", header.demoplan_version);
      WriteStringAttribute(root, "stage", header.stage);
      WriteIntAttribute(root, "stage_version", header.stage_version);
      WriteStringAttribute(root, "params", CanonicalJson(header.params));
      WriteStringAttribute(root, "inputs", CanonicalJson(nlohmann::json(header.inputs)));
      WriteStringAttribute(root, "files", CanonicalJson(header.files));
      WriteStringAttribute(root, "key", header.key);
      WriteStringAttribute(root, "content_hash", header.content_hash);
      WriteStringAttribute(root, "created", header.created);
      WriteStringAttribute(root, "meta", CanonicalJson(artifact.meta()));
      for (const auto& [name, array] : artifact.arrays()) WriteDataset(root, name, array);
      if (H5Fflush(root, H5F_SCOPE_GLOBAL) >= 0) {
        const ssize_t size = H5Fget_file_image(root, nullptr, 0);
        if (size > 0) {
          image.resize(static_cast<std::size_t>(size));
          written = H5Fget_file_image(root, image.data(), image.size()) == size;
        }
      }
    } catch (...) {
      H5Fclose(file);
      throw;
    }
    H5Fclose(file);
    if (!written) throw std::runtime_error("HDF5: cannot build the file image of " + path);
  }
  return image;
}

void WriteArtifactFile(Artifact& artifact, const std::string& path) {
  WriteOutputFile(path, ArtifactFileImage(artifact, path));
}

namespace {

std::string ReadOptionalStringAttribute(hid_t object, const char* name, const std::string& path,
                                        const std::string& absent) {
  return HasAttribute(object, name) ? ReadStringAttribute(object, name, path) : absent;
}

ArtifactHeader ReadHeader(hid_t root, const std::string& path) {
  ArtifactHeader header;
  header.demoplan_version = ReadStringAttribute(root, "demoplan_version", path);
  header.stage = ReadStringAttribute(root, "stage", path);
  header.stage_version = static_cast<int>(ReadIntAttribute(root, "stage_version", path));
  header.params = ParseJsonAttribute(ReadStringAttribute(root, "params", path), "params", path);
  const auto inputs =
      ParseJsonAttribute(ReadStringAttribute(root, "inputs", path), "inputs", path);
  if (!inputs.is_array()) throw InputError(path, "attribute 'inputs' is not a JSON list");
  for (const auto& i : inputs) {
    if (!i.is_string()) throw InputError(path, "attribute 'inputs' is not a list of keys");
    header.inputs.push_back(i.get<std::string>());
  }
  // Artifacts written before `files` and `key` were recorded have neither.
  header.files = ParseJsonAttribute(ReadOptionalStringAttribute(root, "files", path, "{}"), "files",
                                    path);
  if (!header.files.is_object()) throw InputError(path, "attribute 'files' is not a JSON object");
  header.key = ReadOptionalStringAttribute(root, "key", path, "");
  header.content_hash = ReadStringAttribute(root, "content_hash", path);
  header.created = ReadStringAttribute(root, "created", path);
  return header;
}

hid_t OpenForReading(const std::string& path) { return OpenSelfContainedHdf5(path, "artifact"); }


}  // namespace

Artifact ReadArtifactFile(const std::string& path, const ReadOptions& options) {
  Artifact artifact;
  {
    std::lock_guard<std::recursive_mutex> lock(Hdf5Mutex());
    Handle file(OpenForReading(path), H5Fclose);
    const hid_t root = file.get();
    const std::string type = ReadStringAttribute(root, "schema", path);
    const int version = static_cast<int>(ReadIntAttribute(root, "schema_version", path));
    CheckSchemaKnown(type, version, path);
    if (!options.expected_type.empty() && type != options.expected_type) {
      throw InputError(path, "is a '" + type + "' artifact, expected '" + options.expected_type +
                                 "'");
    }
    artifact = Artifact(type, version);
    artifact.set_source(path);
    artifact.header() = ReadHeader(root, path);
    artifact.meta() = ParseJsonAttribute(ReadStringAttribute(root, "meta", path), "meta", path);
    for (const auto& name : DatasetNames(root, path)) {
      artifact.Set(name, ReadDataset(root, name, path));
    }
  }
  ValidateArtifact(artifact, path);
  if (options.verify_hash) {
    const std::string actual = artifact.ComputeContentHash();
    if (actual != artifact.header().content_hash) {
      throw InputError(path, "content hash mismatch: the file says " +
                                 artifact.header().content_hash.substr(0, 12) +
                                 ", its data hash to " + actual.substr(0, 12) +
                                 " (the file is corrupt; delete it and re-run)");
    }
  }
  return artifact;
}

ArtifactSummary ReadArtifactSummary(const std::string& path) {
  std::lock_guard<std::recursive_mutex> lock(Hdf5Mutex());
  Handle file(OpenForReading(path), H5Fclose);
  const hid_t root = file.get();
  ArtifactSummary summary;
  summary.type = ReadStringAttribute(root, "schema", path);
  summary.schema_version = static_cast<int>(ReadIntAttribute(root, "schema_version", path));
  summary.header = ReadHeader(root, path);
  summary.meta = ParseJsonAttribute(ReadStringAttribute(root, "meta", path), "meta", path);
  for (const auto& name : DatasetNames(root, path)) {
    Handle dataset(H5Dopen2(root, name.c_str(), H5P_DEFAULT), H5Dclose);
    Handle type(H5Dget_type(dataset.get()), H5Tclose);
    summary.datasets.push_back(
        {name, DTypeName(DatasetDType(type.get(), path, name)), DatasetShape(dataset.get())});
  }
  return summary;
}

}  // namespace demoplan
