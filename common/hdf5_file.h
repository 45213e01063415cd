#ifndef DEMOPLAN_COMMON_HDF5_FILE_H_
#define DEMOPLAN_COMMON_HDF5_FILE_H_

// Opening HDF5 files that may come from anywhere (session logs, artifacts
// given to `stage --in` or `inspect`). An HDF5 file can point outside
// itself: an external link names another file, a dataset with external
// storage keeps its bytes in any file ("/etc/shadow"), and a virtual dataset
// maps other files' datasets. demoplan reads only what is inside the file it
// was given, so such files are refused before any data is read.

#include <hdf5.h>

#include <mutex>
#include <string>

namespace demoplan {

// Every HDF5 call goes under this lock, so that one thread's sequence of
// calls on a file (create, write, close) does not interleave with another's,
// and so that an HDF5 built without thread safety is safe too.
std::recursive_mutex& Hdf5Mutex();

// Turns off HDF5's printing of the calling thread's error stack (demoplan
// reports errors itself). Call it on every thread before HDF5 calls.
void SilenceHdf5();

// Closes an HDF5 handle when it goes out of scope.
class Hdf5Handle {
 public:
  Hdf5Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  ~Hdf5Handle() {
    if (id_ >= 0) close_(id_);
  }
  Hdf5Handle(const Hdf5Handle&) = delete;
  Hdf5Handle& operator=(const Hdf5Handle&) = delete;
  hid_t get() const { return id_; }
  bool ok() const { return id_ >= 0; }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

// Opens `path` read-only after checking that it is a regular HDF5 file, with
// external links made untraversable, and refuses (InputError naming the
// file, exit 2) a file holding an external or user-defined link, or a
// dataset with external storage or a virtual layout. `what` names the file
// in messages ("session file", "artifact"). Call under Hdf5Mutex().
hid_t OpenSelfContainedHdf5(const std::string& path, const std::string& what);

// Throws InputError (naming `where`) when a dataset stored contiguously or
// compactly holds fewer bytes than its shape and type declare: reading it
// would run past the stored data (a malformed file), inside HDF5 itself;
// and when a chunked one has chunks larger than the dataset may grow to, or
// than 256 MiB.
void CheckStoredSize(hid_t dataset, const std::string& where);

}  // namespace demoplan

#endif  // DEMOPLAN_COMMON_HDF5_FILE_H_
