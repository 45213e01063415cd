// HDF5 session logs in the layout robot-learning datasets use (robomimic and
// the datasets built on it): data/demo_<i>/obs/<key> arrays of samples x
// channels, and optionally mask/<level>_operator_<k> lists of the demos
// each operator gave.

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <mutex>

#include <hdf5.h>

#include "common/error.h"
#include "common/file_io.h"
#include "common/format.h"
#include "common/hdf5_file.h"
#include "stages/ingest/hdf5_isolation.h"
#include "stages/ingest/ingest.h"

namespace demoplan {

namespace {

namespace fs = std::filesystem;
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

// "a, b, c" of a group's members, cut after about 400 characters.
std::string MemberList(hid_t file, const std::string& group) {
  std::string present;
  if (!LinkExists(file, group)) return present;
  H5Handle g(H5Gopen2(file, group.c_str(), H5P_DEFAULT), H5Gclose);
  if (!g.ok()) return present;
  for (const auto& name : GroupMembers(g.get())) {
    present += (present.empty() ? "" : ", ") + Excerpt(name);
    if (present.size() > 400) {
      present += ", ...";
      break;
    }
  }
  return present;
}

// The shape of a 1-D or 2-D numeric dataset (rows, columns), checked
// against the ingest limits before anything is read.
void NumericShape(hid_t dataset, const std::string& name, const std::string& where,
                  const IngestOptions& options, hsize_t dims[2]) {
  H5Handle type(H5Dget_type(dataset), H5Tclose);
  const H5T_class_t type_class = H5Tget_class(type.get());
  if (type_class != H5T_FLOAT && type_class != H5T_INTEGER) {
    throw InputError(where, name + " is not numeric");
  }
  H5Handle space(H5Dget_space(dataset), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 1 || rank > 2) {
    throw InputError(where, name + " has " + std::to_string(rank) +
                                " dimensions, expected samples or samples x channels");
  }
  dims[0] = 0;
  dims[1] = 1;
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
}

// Reads a 1-D or 2-D numeric dataset as doubles, rows x columns.
Eigen::MatrixXd ReadHdf5Matrix(hid_t file, const std::string& name, const std::string& where,
                               const IngestOptions& options) {
  H5Handle dataset(H5Dopen2(file, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!dataset.ok()) throw InputError(where, "cannot open dataset " + name);
  hsize_t dims[2];
  NumericShape(dataset.get(), name, where, options, dims);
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

hid_t OpenSessionFile(const std::string& path) {
  RequireRegularFile(path, "session file");
  if (fs::file_size(path) == 0) throw InputError(path, "empty file, expected HDF5");
  return OpenSelfContainedHdf5(path, "session file");
}

std::string ResolveObsKey(hid_t file, const std::string& path, int demo,
                          const IngestOptions& options) {
  const std::string group = "data/demo_" + std::to_string(demo);
  const std::string obs = group + "/obs";
  if (!LinkExists(file, group)) throw InputError(path, "has no group " + group);
  if (options.hdf5_key != "auto") {
    if (LinkExists(file, obs + "/" + options.hdf5_key)) return options.hdf5_key;
    const std::string present = MemberList(file, obs);
    throw InputError(path + ":" + obs + "/" + options.hdf5_key,
                     "missing HDF5 key '" + options.hdf5_key + "' (ingest.hdf5_key)" +
                         (present.empty() ? "" : "; " + obs + " holds: " + present));
  }
  for (const auto& key : kHdf5AutoKeys) {
    if (LinkExists(file, obs + "/" + key)) return key;
  }
  std::string tried;
  for (const auto& key : kHdf5AutoKeys) tried += (tried.empty() ? "" : ", ") + key;
  const std::string present = MemberList(file, obs);
  throw InputError(path + ":" + obs,
                   "holds none of the joint-position keys ingest.hdf5_key = auto tries (" + tried +
                       ")" + (present.empty() ? "" : "; it holds: " + present) +
                       "; name the one to read with --set ingest.hdf5_key=KEY");
}

SessionLog ReadDemo(hid_t file, const std::string& path, int demo, const IngestOptions& options) {
  const std::string obs = "data/demo_" + std::to_string(demo) + "/obs";
  const std::string key = ResolveObsKey(file, path, demo, options);
  const std::string where = path + ":" + obs + "/" + key;
  SessionLog log;
  log.where = where;
  log.values = ReadHdf5Matrix(file, obs + "/" + key, where, options);
  const long n = log.values.rows();
  for (long r = 0; r < n; ++r) {
    for (long c = 0; c < log.values.cols(); ++c) {
      if (!std::isfinite(log.values(r, c))) {
        throw InputError(Place(where, r + 1, c + 1),
                         std::isnan(log.values(r, c)) ? "NaN" : "infinite value");
      }
    }
  }
  if (options.hdf5_time_key.empty()) {
    log.time_s = Eigen::VectorXd::LinSpaced(n, 0.0, (n - 1) / options.hdf5_rate_hz);
    if (n == 1) log.time_s.setZero();
    return log;
  }
  const std::string time_key = obs + "/" + options.hdf5_time_key;
  if (!LinkExists(file, time_key)) {
    throw InputError(path + ":" + time_key,
                     "missing HDF5 key '" + options.hdf5_time_key + "' (ingest.hdf5_time_key)");
  }
  const Eigen::MatrixXd t = ReadHdf5Matrix(file, time_key, path + ":" + time_key, options);
  if (t.cols() != 1 || t.rows() != n) {
    throw InputError(path + ":" + time_key, "holds " + std::to_string(t.rows()) + " x " +
                                                std::to_string(t.cols()) +
                                                " values, expected one per sample (" +
                                                std::to_string(n) + ")");
  }
  log.time_s = t.col(0);
  for (long r = 0; r < n; ++r) {
    const std::string at = Place(path + ":" + time_key, r + 1);
    if (!std::isfinite(log.time_s[r])) throw InputError(at, "time stamp is NaN or infinite");
    if (r > 0 && log.time_s[r] == log.time_s[r - 1]) throw InputError(at, "duplicate time stamp");
    if (r > 0 && log.time_s[r] < log.time_s[r - 1]) throw InputError(at, "time stamps go backwards");
  }
  return log;
}

// A 1-D dataset of strings (fixed or variable length), as h5py writes
// numpy byte strings and Python str.
std::vector<std::string> ReadStrings(hid_t file, const std::string& name, const std::string& where,
                                     std::size_t max_count) {
  H5Handle dataset(H5Dopen2(file, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!dataset.ok()) throw InputError(where, "cannot open dataset " + name);
  H5Handle type(H5Dget_type(dataset.get()), H5Tclose);
  if (H5Tget_class(type.get()) != H5T_STRING) {
    throw InputError(where, "is not a list of demo names (expected strings such as \"demo_0\")");
  }
  H5Handle space(H5Dget_space(dataset.get()), H5Sclose);
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank > 1) throw InputError(where, "has " + std::to_string(rank) + " dimensions, expected a list");
  hsize_t count = 1;
  if (rank == 1) H5Sget_simple_extent_dims(space.get(), &count, nullptr);
  if (count > max_count) {
    throw InputError(where, "lists " + WithThousands(static_cast<long long>(count)) +
                                " demos, more than the file's " +
                                WithThousands(static_cast<long long>(max_count)));
  }
  std::vector<std::string> out;
  if (count == 0) return out;
  const htri_t variable = H5Tis_variable_str(type.get());
  if (variable < 0) throw InputError(where, "has an unreadable string type");
  if (variable > 0) {
    H5Handle memtype(H5Tcopy(H5T_C_S1), H5Tclose);
    H5Tset_size(memtype.get(), H5T_VARIABLE);
    // h5py writes Python str as UTF-8; HDF5 converts no character set.
    H5Tset_cset(memtype.get(), H5Tget_cset(type.get()));
    std::vector<char*> pointers(count, nullptr);
    if (H5Dread(dataset.get(), memtype.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, pointers.data()) < 0) {
      throw InputError(where, "cannot read the list");
    }
    for (char* p : pointers) out.emplace_back(p == nullptr ? "" : p);
    H5Dvlen_reclaim(memtype.get(), space.get(), H5P_DEFAULT, pointers.data());
    return out;
  }
  const std::size_t size = H5Tget_size(type.get());
  if (size == 0 || size > 1024) {
    throw InputError(where, "holds strings of " + std::to_string(size) +
                                " bytes each, not demo names");
  }
  CheckStoredSize(dataset.get(), where);
  H5Handle memtype(H5Tcopy(H5T_C_S1), H5Tclose);
  H5Tset_size(memtype.get(), size);
  H5Tset_strpad(memtype.get(), H5T_STR_NULLPAD);
  H5Tset_cset(memtype.get(), H5Tget_cset(type.get()));
  std::vector<char> bytes(count * size);
  if (H5Dread(dataset.get(), memtype.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes.data()) < 0) {
    throw InputError(where, "cannot read the list");
  }
  for (hsize_t i = 0; i < count; ++i) {
    const char* s = bytes.data() + i * size;
    out.emplace_back(s, std::find(s, s + size, '\0') - s);
  }
  return out;
}

// "demo_12" -> 12; -1 for anything else.
int DemoIndex(const std::string& name) {
  if (name.rfind("demo_", 0) != 0 || name.size() == 5) return -1;
  int index = 0;
  const auto [end, ec] = std::from_chars(name.data() + 5, name.data() + name.size(), index);
  return ec == std::errc() && end == name.data() + name.size() && index >= 0 ? index : -1;
}

std::vector<int> DemosOf(hid_t file, const std::string& path) {
  if (!LinkExists(file, "data")) {
    throw InputError(path, "has no group 'data' (expected data/demo_<i>/obs/<key>)");
  }
  H5Handle data(H5Gopen2(file, "data", H5P_DEFAULT), H5Gclose);
  std::vector<int> demos;
  for (const auto& name : GroupMembers(data.get())) {
    if (const int index = DemoIndex(name); index >= 0) demos.push_back(index);
  }
  std::sort(demos.begin(), demos.end());
  if (demos.empty()) throw InputError(path, "group 'data' holds no demo_<i> groups");
  return demos;
}

std::map<int, Hdf5Operator> OperatorsOf(hid_t file, const std::string& path,
                                        const std::vector<int>& demos) {
  std::map<int, Hdf5Operator> operators;
  if (!LinkExists(file, "mask")) return operators;
  H5Handle mask(H5Gopen2(file, "mask", H5P_DEFAULT), H5Gclose);
  if (!mask.ok()) throw InputError(path + ":mask", "is not a group of demo lists");
  for (const auto& name : GroupMembers(mask.get())) {
    const std::size_t at = name.find("_operator_");
    if (at == std::string::npos || at == 0) continue;  // train, valid, better, 20_percent, ...
    const std::string where = path + ":mask/" + name;
    for (const std::string& entry : ReadStrings(file, "mask/" + name, where, demos.size())) {
      const int demo = DemoIndex(entry);
      if (demo < 0 || !std::binary_search(demos.begin(), demos.end(), demo)) {
        throw InputError(where, "lists '" + Excerpt(entry) + "', which is no demo of data/");
      }
      const auto [it, inserted] = operators.emplace(demo, Hdf5Operator{name, name.substr(0, at)});
      if (!inserted && it->second.name != name) {
        throw InputError(where, "lists " + entry + ", which mask/" + it->second.name +
                                    " lists too: a demo has one operator");
      }
    }
  }
  return operators;
}

int ColumnsOf(hid_t file, const std::string& path, int demo, const IngestOptions& options) {
  const std::string name =
      "data/demo_" + std::to_string(demo) + "/obs/" + ResolveObsKey(file, path, demo, options);
  H5Handle dataset(H5Dopen2(file, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!dataset.ok()) throw InputError(path + ":" + name, "cannot open dataset " + name);
  hsize_t dims[2];
  NumericShape(dataset.get(), name, path + ":" + name, options, dims);
  return static_cast<int>(dims[1]);
}

}  // namespace

Hdf5Contents ReadHdf5InProcess(const std::string& path, const Hdf5Request& request,
                               const IngestOptions& options) {
  std::lock_guard<std::recursive_mutex> lock(Hdf5Mutex());
  H5Handle file(OpenSessionFile(path), H5Fclose);
  Hdf5Contents out;
  out.demos = DemosOf(file.get(), path);
  if (request.operators) out.operators = OperatorsOf(file.get(), path, out.demos);
  if (request.columns) out.columns = ColumnsOf(file.get(), path, out.demos.front(), options);
  for (int demo : request.all_logs ? out.demos : request.logs) {
    out.logs.push_back(ReadDemo(file.get(), path, demo, options));
  }
  return out;
}

}  // namespace demoplan
