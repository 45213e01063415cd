#ifndef DEMOPLAN_COMMON_FILE_IO_H_
#define DEMOPLAN_COMMON_FILE_IO_H_

// How demoplan touches files it did not write itself, and files it writes
// where the user asked. Every reader of user input and every `--out` goes
// through here, so that one set of rules holds everywhere:
//   - input is read from regular files only, checked before opening (a FIFO
//     would block, a device would never end);
//   - a file named by a dataset resolves, after following symbolic links,
//     inside the folders it may come from;
//   - nothing larger than a stated limit is read into memory;
//   - output replaces regular files only, atomically, and never through a
//     symbolic link;
//   - what an error message quotes from the input is short and printable.

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace demoplan {

// At most `max_chars` of `text`, with control and non-ASCII bytes written
// as \xNN and a cut marked by "...". For quoting input in messages.
std::string Excerpt(std::string_view text, std::size_t max_chars = 60);

// Throws InputError naming `path` and `what` ("session file", "robot
// model") unless it names an existing regular file (symbolic links are
// followed). Nothing is opened.
void RequireRegularFile(const std::string& path, const std::string& what);

// `path` with every symbolic link resolved, after RequireRegularFile;
// throws InputError unless it lies inside one of `roots` (folders, also
// resolved). `mentioned` says where the path was named
// ("dataset.yaml:12:11"); `roots_meaning` says what the roots are ("the
// dataset folder").
std::string ConfinedFile(const std::string& path, const std::vector<std::string>& roots,
                         const std::string& what, const std::string& mentioned,
                         const std::string& roots_meaning);

// Whether `path` (resolved) lies inside folder `root` (resolved).
bool IsInside(const std::string& path, const std::string& root);

// The whole of a regular file, refused (InputError naming the file and
// `limit_name`) when it holds more than `max_bytes`. The size is checked
// before anything is allocated; the file is opened non-blocking and checked
// again once open, so a file swapped for a FIFO in between cannot block.
std::string ReadBoundedFile(const std::string& path, std::uint64_t max_bytes,
                            const std::string& limit_name, const std::string& what = "file");

// "1.5 MiB", "512.0 KiB", "12 bytes".
std::string ByteSize(std::uint64_t bytes);

// --- writing ---------------------------------------------------------------

// Throws InputError unless `path` may be written as an output file: it does
// not exist yet (its folder is created), or it is a regular file. A folder,
// FIFO, device or socket is refused, and so is a symbolic link: demoplan
// does not write through links (the folders on the way may be links).
void CheckOutputFile(const std::string& path);

// A fresh name in the folder of `target` for writing it atomically:
// ".<name>.tmp-<pid>-<random>". The next run on a workdir removes such
// names that a killed process left (RemoveStaleTemporaries).
std::string TemporaryPathFor(const std::string& target);
// Whether a file name is one TemporaryPathFor (or an older demoplan) made.
bool IsTemporaryName(const std::string& filename);

// Renames `temporary` over `target` after CheckOutputFile(target), and
// makes the rename durable (fsync of the folder). Removes `temporary` when
// it fails.
void CommitTemporary(const std::string& temporary, const std::string& target);

// Writes `bytes` to `path`: CheckOutputFile, a temporary file beside it
// (fsync'ed), then rename. A failure (disk full, no permission) is an
// InputError naming the file and the system's reason, and leaves `path` as
// it was and no temporary file behind.
void WriteOutputFile(const std::string& path, std::string_view bytes);

// Removes the temporary files (IsTemporaryName) under `folder`, recursively,
// that a killed process left; returns how many. For a folder only this
// process writes (a workdir whose lock it holds).
int RemoveStaleTemporaries(const std::string& folder);

// Removes a temporary file or folder when it goes out of scope, unless
// released. For every exit path of a writer.
class TemporaryGuard {
 public:
  explicit TemporaryGuard(std::string path) : path_(std::move(path)) {}
  ~TemporaryGuard();
  TemporaryGuard(const TemporaryGuard&) = delete;
  TemporaryGuard& operator=(const TemporaryGuard&) = delete;
  void Release() { path_.clear(); }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// The system's reason for the last failed call ("No space left on device").
std::string SystemReason(int error_number);

// Opens /dev/null on each of the standard descriptors 0, 1 and 2 that is
// closed. A process started with one of them closed would otherwise get it
// back from its first open() or pipe(), and write its output, or hand a
// child its pipe, on the wrong file.
void OpenClosedStandardDescriptors();

}  // namespace demoplan

#endif  // DEMOPLAN_COMMON_FILE_IO_H_
