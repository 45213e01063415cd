#ifndef DEMOPLAN_STAGES_INGEST_HDF5_ISOLATION_H_
#define DEMOPLAN_STAGES_INGEST_HDF5_ISOLATION_H_

// Session HDF5 files come from anywhere, and libhdf5 is not safe on a
// hostile file: a corrupt one can crash it or keep it walking for minutes
// (tests/fuzz/corpus/hdf5 holds such files). demoplan therefore never opens
// a session HDF5 file in its own process. The executable demoplan-read-hdf5
// reads one file with the reader of hdf5_reader.cc, under limits on its
// memory, CPU time and core dumps, and writes what it read to its standard
// output in the stream format below; the parent waits for it with a
// wall-clock limit. Its crash, timeout or exceeded limit is an InputError
// naming the file, as any other malformed input is.
//
// Stream format, version 1 (native byte order: the two processes are the
// same build on the same machine):
//   magic "DPH5" | u32 version | u8 kind
//   kind 1 (an input error):  str where | str problem
//   kind 0 (the contents):    u32 n, n x i32 demo
//                             u32 m, m x (i32 demo | str name | str level)
//                             i32 columns
//                             u32 k, k x (str where | u64 rows | u64 cols |
//                                         rows x f64 time | rows*cols x f64 value, row-major)
//   then "END." ; str = u32 length | bytes.

#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "stages/ingest/session_log.h"

namespace demoplan {

struct IngestOptions;

// What one reading of a session HDF5 file asks for. The file's demo list is
// always read.
struct Hdf5Request {
  bool operators = false;  // robomimic's operator masks (Hdf5Operators)
  bool columns = false;    // the column count of the first demo's observation
  bool all_logs = false;   // every demo's log ...
  std::vector<int> logs;   // ... or these demos' logs, in this order
};

// What it returns.
struct Hdf5Contents {
  std::vector<int> demos;  // ascending
  std::map<int, Hdf5Operator> operators;
  int columns = -1;
  std::vector<SessionLog> logs;  // in the requested order
};

// Reads in a child process (demoplan-read-hdf5), as described above. Throws
// InputError naming `path` for anything wrong with the file, including the
// child's crash or timeout; Cancelled when an interrupt (SIGINT) arrives
// while it waits, after killing the child.
Hdf5Contents ReadHdf5Isolated(const std::string& path, const Hdf5Request& request,
                              const IngestOptions& options);

// Reads in this process, with libhdf5: what demoplan-read-hdf5 runs.
Hdf5Contents ReadHdf5InProcess(const std::string& path, const Hdf5Request& request,
                               const IngestOptions& options);

// The memory that session readings in flight may hold, in megabytes. While
// a file is read, its child may use up to ingest.hdf5_read_mb and the
// parent collects up to as much of its reply, so a reading's share is twice
// that. Readings side by side (one per TBB thread) could otherwise ask for
// threads x 2 x hdf5_read_mb on a many-core machine and wake the
// out-of-memory killer. A reading waits until its share fits; one that
// exceeds the whole budget runs alone rather than never. The share ends
// when the reading does: contents the read-ahead keeps for later are the
// decoded samples, bounded by ingest.max_samples per session.
class ReadingBudget {
 public:
  explicit ReadingBudget(std::size_t megabytes) : megabytes_(megabytes) {}
  ReadingBudget(const ReadingBudget&) = delete;
  ReadingBudget& operator=(const ReadingBudget&) = delete;

  // A budget of MachineMemoryMegabytes() (below), made once.
  static ReadingBudget& ForThisMachine();

  // Blocks until `megabytes` fit beside what is held, or nothing is held.
  // Throws Cancelled when an interrupt (SIGINT) arrives while waiting.
  void Acquire(std::size_t megabytes);
  void Release(std::size_t megabytes);

  std::size_t megabytes() const { return megabytes_; }
  std::size_t held() const;

 private:
  const std::size_t megabytes_;
  mutable std::mutex mutex_;
  std::condition_variable released_;
  std::size_t held_ = 0;
};

// The machine's physical memory in megabytes, or where lower the memory
// limit of this process's cgroup or of a group above it (v1 or v2).
std::size_t MachineMemoryMegabytes();

// Holds a share of a ReadingBudget for its lifetime.
class ReadingShare {
 public:
  ReadingShare(ReadingBudget& budget, std::size_t megabytes) : budget_(budget), megabytes_(megabytes) {
    budget_.Acquire(megabytes_);
  }
  ~ReadingShare() { budget_.Release(megabytes_); }
  ReadingShare(const ReadingShare&) = delete;
  ReadingShare& operator=(const ReadingShare&) = delete;

 private:
  ReadingBudget& budget_;
  const std::size_t megabytes_;
};

// The child's executable: $DEMOPLAN_READ_HDF5 when set, else
// demoplan-read-hdf5 next to the running executable, else the one the build
// tree holds. Throws InputError (exit 2) when none exists: reading in this
// process instead would defeat the isolation.
std::string Hdf5ReaderExecutable();

// --- the stream and the command line, shared by both sides ------------------

inline constexpr std::uint32_t kHdf5StreamVersion = 1;

std::string EncodeHdf5Contents(const Hdf5Contents& contents);
std::string EncodeHdf5Error(const std::string& where, const std::string& problem);

// Decodes a stream, checking every length and count against what is left
// and against the ingest limits (a child that went wrong writes anything).
// An error reply is thrown as the InputError it carries; a malformed stream
// is an InputError naming `path`.
Hdf5Contents DecodeHdf5Stream(std::string_view bytes, const std::string& path,
                              const Hdf5Request& request, const IngestOptions& options);

// The child's arguments (after the executable) and their parsing.
struct Hdf5ReaderCall {
  std::string path;
  Hdf5Request request;
  std::string key, time_key;
  double rate_hz = 0;
  long max_samples = 0, max_channels = 0;
  long memory_mb = 0;  // RLIMIT_AS
  long cpu_s = 0;      // RLIMIT_CPU
};
std::vector<std::string> Hdf5ReaderArguments(const Hdf5ReaderCall& call);
// Throws std::invalid_argument on arguments that Hdf5ReaderArguments did not write.
Hdf5ReaderCall ParseHdf5ReaderArguments(const std::vector<std::string>& arguments);

}  // namespace demoplan

#endif  // DEMOPLAN_STAGES_INGEST_HDF5_ISOLATION_H_
