#include "common/hdf5_file.h"

#include <fstream>
#include <vector>

#include "common/error.h"
#include "common/file_io.h"

namespace demoplan {

std::recursive_mutex& Hdf5Mutex() {
  static std::recursive_mutex mutex;
  return mutex;
}

void SilenceHdf5() {
  // A thread-safe HDF5 (Debian's is) keeps one error stack per thread, and
  // each prints by default.
  thread_local bool silenced = false;
  if (!silenced) {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    silenced = true;
  }
}

namespace {

bool HasHdf5Signature(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  char signature[8] = {};
  in.read(signature, 8);
  return in.gcount() == 8 && std::string(signature, 8) == std::string("\x89HDF\r\n\x1a\n", 8);
}

struct Finding {
  std::string problem;
};

herr_t CheckLink(hid_t group, const char* name, const H5L_info_t* info, void* data) {
  auto* finding = static_cast<Finding*>(data);
  if (info->type == H5L_TYPE_EXTERNAL) {
    finding->problem = "'" + Excerpt(name) + "' is an external link to another file";
    return 1;
  }
  if (info->type != H5L_TYPE_HARD && info->type != H5L_TYPE_SOFT) {
    finding->problem = "'" + Excerpt(name) + "' is a user-defined link";
    return 1;
  }
  if (info->type != H5L_TYPE_HARD) return 0;
  H5O_info_t object{};
  if (H5Oget_info_by_name(group, name, &object, H5P_DEFAULT) < 0) {
    finding->problem = "'" + Excerpt(name) + "' cannot be opened (corrupt file?)";
    return 1;
  }
  if (object.type != H5O_TYPE_DATASET) return 0;
  Hdf5Handle dataset(H5Dopen2(group, name, H5P_DEFAULT), H5Dclose);
  if (!dataset.ok()) {
    finding->problem = "dataset '" + Excerpt(name) + "' cannot be opened (corrupt file?)";
    return 1;
  }
  Hdf5Handle plist(H5Dget_create_plist(dataset.get()), H5Pclose);
  if (!plist.ok()) {
    finding->problem = "dataset '" + Excerpt(name) + "' has an unreadable layout";
    return 1;
  }
  const H5D_layout_t layout = H5Pget_layout(plist.get());
  if (layout == H5D_VIRTUAL) {
    finding->problem = "dataset '" + Excerpt(name) + "' is a virtual dataset (it maps other files)";
    return 1;
  }
  if (layout < 0) {
    finding->problem = "dataset '" + Excerpt(name) + "' has an unknown layout";
    return 1;
  }
  if (H5Pget_external_count(plist.get()) != 0) {
    finding->problem = "dataset '" + Excerpt(name) + "' keeps its data in external files";
    return 1;
  }
  return 0;
}

}  // namespace

hid_t OpenSelfContainedHdf5(const std::string& path, const std::string& what) {
  RequireRegularFile(path, what);
  SilenceHdf5();
  if (!HasHdf5Signature(path)) throw InputError(path, what + " is not an HDF5 file");
  // External links are refused by the visit below before anything is read
  // through one (H5Lvisit lists links without following them).
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file < 0) throw InputError(path, what + " cannot be opened as HDF5 (corrupt file?)");
  Finding finding;
  const herr_t visited = H5Lvisit(file, H5_INDEX_NAME, H5_ITER_INC, CheckLink, &finding);
  if (!finding.problem.empty() || visited < 0) {
    H5Fclose(file);
    throw InputError(path, finding.problem.empty()
                               ? what + ": its groups cannot be listed (corrupt file?)"
                               : what + " refused: " + finding.problem +
                                     "; demoplan reads only data stored inside the file");
  }
  return file;
}

void CheckStoredSize(hid_t dataset, const std::string& where) {
  Hdf5Handle plist(H5Dget_create_plist(dataset), H5Pclose);
  Hdf5Handle type(H5Dget_type(dataset), H5Tclose);
  Hdf5Handle space(H5Dget_space(dataset), H5Sclose);
  if (!plist.ok() || !type.ok() || !space.ok()) throw InputError(where, "unreadable dataset header");
  const H5D_layout_t layout = H5Pget_layout(plist.get());
  const hssize_t points = H5Sget_simple_extent_npoints(space.get());
  const std::size_t element = H5Tget_size(type.get());
  if (points < 0 || element == 0) throw InputError(where, "unreadable dataset shape or type");
  if (layout == H5D_CHUNKED) {
    // A chunk larger than the dataset can be is malformed (HDF5 refuses to
    // create one, and reads past its buffers on one), and a chunk is
    // decompressed whole into memory: both are refused.
    const int rank = H5Sget_simple_extent_ndims(space.get());
    if (rank < 0 || rank > 32 || H5Pget_chunk(plist.get(), rank, nullptr) != rank) {
      throw InputError(where, "unreadable chunk layout (corrupt file)");
    }
    hsize_t dims[32], max_dims[32], chunk[32];
    H5Sget_simple_extent_dims(space.get(), dims, max_dims);
    H5Pget_chunk(plist.get(), rank, chunk);
    unsigned long long chunk_bytes = element;
    for (int i = 0; i < rank; ++i) {
      if (chunk[i] == 0 || (max_dims[i] != H5S_UNLIMITED && chunk[i] > max_dims[i]) ||
          __builtin_mul_overflow(chunk_bytes, chunk[i], &chunk_bytes)) {
        throw InputError(where, "has chunks larger than the dataset (corrupt file)");
      }
    }
    if (chunk_bytes > (256ull << 20)) {
      throw InputError(where, "has chunks of " + std::to_string(chunk_bytes) +
                                  " bytes, more than the 256 MiB demoplan decompresses at once");
    }
    // HDF5 allocates each chunk's stored size, as the file's index records
    // it, before it decompresses: a corrupt index can ask for gigabytes. A
    // compressed chunk is never much larger than its data (deflate adds at
    // most a few bytes per 16 kB).
    // The dataset's own space, not H5S_ALL: libhdf5 1.10 refuses H5S_ALL
    // here, and every chunked dataset would read as corrupt.
    hsize_t chunks = 0;
    if (H5Dget_num_chunks(dataset, space.get(), &chunks) < 0) {
      throw InputError(where, "unreadable chunk index (corrupt file)");
    }
    const unsigned long long largest = chunk_bytes + chunk_bytes / 8 + 4096;
    for (hsize_t i = 0; i < chunks; ++i) {
      hsize_t offset[32];
      unsigned filter_mask = 0;
      haddr_t address = 0;
      hsize_t size = 0;
      if (H5Dget_chunk_info(dataset, space.get(), i, offset, &filter_mask, &address, &size) < 0 ||
          size > largest) {
        throw InputError(where, "has a chunk whose stored size is larger than its data can be "
                                "(corrupt file)");
      }
    }
    return;
  }
  if (layout != H5D_CONTIGUOUS && layout != H5D_COMPACT) return;
  unsigned long long declared = 0;
  if (__builtin_mul_overflow(static_cast<unsigned long long>(points), element, &declared)) {
    throw InputError(where, "declares an impossible size");
  }
  const hsize_t stored = H5Dget_storage_size(dataset);
  // A contiguous dataset never written reads as its fill value; a compact
  // one keeps its data in its header and must hold all of it.
  if ((stored == 0 && layout == H5D_CONTIGUOUS) || stored >= declared) return;
  throw InputError(where, "declares " + std::to_string(declared) + " bytes of data but holds " +
                              std::to_string(stored) + " (corrupt file)");
}

}  // namespace demoplan
