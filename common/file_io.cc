#include "common/file_io.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <random>

#include "common/error.h"

namespace demoplan {

namespace fs = std::filesystem;

namespace {

std::string KindOf(mode_t mode) {
  if (S_ISDIR(mode)) return "a folder";
  if (S_ISFIFO(mode)) return "a FIFO (named pipe)";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  if (S_ISLNK(mode)) return "a symbolic link";
  return "not a regular file";
}

// Canonical form of an existing folder, or its lexical absolute form.
fs::path Resolved(const std::string& path) {
  std::error_code ec;
  fs::path p = fs::canonical(path, ec);
  if (ec) p = fs::absolute(path).lexically_normal();
  return p;
}

}  // namespace

std::string SystemReason(int error_number) { return std::strerror(error_number); }

void OpenClosedStandardDescriptors() {
  for (int fd = 0; fd <= 2; ++fd) {
    if (::fcntl(fd, F_GETFD) != -1 || errno != EBADF) continue;
    // The lowest free descriptor is `fd` itself, since those below it are open.
    const int opened = ::open("/dev/null", fd == 0 ? O_RDONLY : O_WRONLY);
    if (opened >= 0 && opened != fd) ::close(opened);
  }
}

std::string Excerpt(std::string_view text, std::size_t max_chars) {
  std::string out;
  std::size_t shown = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if (shown >= max_chars) {
      out += "... (" + std::to_string(text.size()) + " bytes)";
      return out;
    }
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if (c >= 0x20 && c < 0x7f) {
      out.push_back(static_cast<char>(c));
    } else {
      char hex[8];
      std::snprintf(hex, sizeof hex, "\\x%02x", c);
      out += hex;
    }
    ++shown;
  }
  return out;
}

std::string ByteSize(std::uint64_t bytes) {
  // Binary units: the limits are set in MiB (`ingest.max_file_mb = 1024` is
  // 1024 MiB) and read back the same.
  char text[32];
  if (bytes >= (1u << 20)) {
    std::snprintf(text, sizeof text, "%.1f MiB", bytes / 1048576.0);
  } else if (bytes >= 1024) {
    std::snprintf(text, sizeof text, "%.1f KiB", bytes / 1024.0);
  } else {
    std::snprintf(text, sizeof text, "%llu bytes", static_cast<unsigned long long>(bytes));
  }
  return text;
}

void RequireRegularFile(const std::string& path, const std::string& what) {
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) {
    const int error = errno;
    struct stat link {};
    if (::lstat(path.c_str(), &link) == 0 && S_ISLNK(link.st_mode)) {
      throw InputError(path, what + " is a symbolic link to nothing (" + SystemReason(error) + ")");
    }
    throw InputError(path, what + " not found (" + SystemReason(error) + ")");
  }
  if (!S_ISREG(st.st_mode)) {
    throw InputError(path, what + " is " + KindOf(st.st_mode) + ", not a regular file");
  }
}

bool IsInside(const std::string& path, const std::string& root) {
  const fs::path p = Resolved(path);
  const fs::path r = Resolved(root);
  auto pi = p.begin();
  for (auto ri = r.begin(); ri != r.end(); ++ri, ++pi) {
    if (ri->empty()) continue;  // a trailing separator
    if (pi == p.end() || *pi != *ri) return false;
  }
  return true;
}

std::string ConfinedFile(const std::string& path, const std::vector<std::string>& roots,
                         const std::string& what, const std::string& mentioned,
                         const std::string& roots_meaning) {
  const std::string named = mentioned.empty() ? "" : " (named in " + mentioned + ")";
  try {
    RequireRegularFile(path, what);
  } catch (const InputError& e) {
    throw InputError(e.where(), e.problem() + named);
  }
  const std::string resolved = Resolved(path).string();
  for (const auto& root : roots) {
    if (!root.empty() && IsInside(resolved, root)) return resolved;
  }
  std::string places;
  for (const auto& root : roots) {
    if (!root.empty()) places += (places.empty() ? "" : ", ") + Resolved(root).string();
  }
  throw InputError(path, what + " lies outside " + roots_meaning + named +
                             (resolved != path ? "; it resolves to " + resolved : "") +
                             "; demoplan reads only from " + places);
}

std::string ReadBoundedFile(const std::string& path, std::uint64_t max_bytes,
                            const std::string& limit_name, const std::string& what) {
  RequireRegularFile(path, what);
  const int fd = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) {
    throw InputError(path, what + " cannot be read (" + SystemReason(errno) + ")");
  }
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    throw InputError(path, what + " is " + KindOf(st.st_mode) + ", not a regular file");
  }
  const auto size = static_cast<std::uint64_t>(st.st_size);
  if (size > max_bytes) {
    throw InputError(path, what + " holds " + ByteSize(size) + ", more than " + limit_name +
                               " allows (" + ByteSize(max_bytes) + ")");
  }
  std::string bytes(static_cast<std::size_t>(size), '\0');
  std::size_t done = 0;
  while (true) {
    if (done == bytes.size()) {
      // The file may have grown since fstat: read on, within the limit.
      if (bytes.size() >= max_bytes) {
        char probe;
        const ssize_t n = ::read(fd, &probe, 1);
        if (n > 0) {
          throw InputError(path, what + " grew past " + limit_name + " (" + ByteSize(max_bytes) +
                                     ") while being read");
        }
        break;
      }
      bytes.resize(std::min<std::uint64_t>(max_bytes, bytes.size() + 65536));
    }
    const ssize_t n = ::read(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw InputError(path, what + " cannot be read (" + SystemReason(errno) + ")");
    }
    if (n == 0) break;
    done += static_cast<std::size_t>(n);
  }
  bytes.resize(done);
  return bytes;
}

void CheckOutputFile(const std::string& path) {
  if (path.empty()) throw InputError("--out", "is empty");
  struct stat st {};
  if (::lstat(path.c_str(), &st) != 0) {
    if (errno == ENOENT) return;
    throw InputError(path, "cannot be written (" + SystemReason(errno) + ")");
  }
  if (S_ISLNK(st.st_mode)) {
    throw InputError(path, "is a symbolic link; demoplan does not write through links "
                           "(give the path of the file itself)");
  }
  if (!S_ISREG(st.st_mode)) {
    throw InputError(path, "is " + KindOf(st.st_mode) +
                               "; demoplan writes only regular files and replaces nothing else");
  }
}

std::string TemporaryPathFor(const std::string& target) {
  static std::atomic<unsigned> counter{0};
  static const unsigned seed = std::random_device{}();
  const fs::path t(target);
  char suffix[48];
  std::snprintf(suffix, sizeof suffix, ".tmp-%d-%08x", static_cast<int>(::getpid()),
                seed ^ (counter.fetch_add(1) * 2654435761u));
  return (t.parent_path() / ("." + t.filename().string() + suffix)).string();
}

bool IsTemporaryName(const std::string& filename) {
  if (filename.size() < 2 || filename.front() != '.') return false;
  if (filename.rfind(".report-tmp-", 0) == 0 || filename.rfind(".report-old-", 0) == 0) {
    return true;
  }
  const std::size_t at = filename.rfind(".tmp-");
  if (at == std::string::npos || at == 0) return false;
  for (std::size_t i = at + 5; i < filename.size(); ++i) {
    const char c = filename[i];
    if (!(std::isxdigit(static_cast<unsigned char>(c)) || c == '-')) return false;
  }
  return at + 5 < filename.size();
}

namespace {

void FsyncFolder(const fs::path& folder) {
  const int fd = ::open(folder.empty() ? "." : folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

}  // namespace

void CommitTemporary(const std::string& temporary, const std::string& target) {
  TemporaryGuard guard(temporary);
  CheckOutputFile(target);
  if (::rename(temporary.c_str(), target.c_str()) != 0) {
    throw InputError(target, "cannot be written (" + SystemReason(errno) + ")");
  }
  guard.Release();
  FsyncFolder(fs::path(target).parent_path());
}

void WriteOutputFile(const std::string& path, std::string_view bytes) {
  CheckOutputFile(path);
  const fs::path target(path);
  if (target.has_parent_path()) {
    std::error_code ec;
    fs::create_directories(target.parent_path(), ec);
    if (ec) throw InputError(target.parent_path().string(), "cannot be created (" + ec.message() + ")");
  }
  const std::string temporary = TemporaryPathFor(path);
  TemporaryGuard guard(temporary);
  const int fd = ::open(temporary.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_NOFOLLOW | O_CLOEXEC, 0644);
  if (fd < 0) throw InputError(path, "cannot be written (" + SystemReason(errno) + ")");
  std::size_t written = 0;
  while (written < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + written, bytes.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int error = n < 0 ? errno : ENOSPC;
      ::close(fd);
      throw InputError(path, "cannot be written (" + SystemReason(error) + ")");
    }
    written += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    const int error = errno;
    throw InputError(path, "cannot be written (" + SystemReason(error) + ")");
  }
  CommitTemporary(temporary, path);
  guard.Release();
}

int RemoveStaleTemporaries(const std::string& folder) {
  int removed = 0;
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) return 0;
  std::vector<fs::path> stale;
  for (auto it = fs::recursive_directory_iterator(folder, ec);
       !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (IsTemporaryName(name)) {
      stale.push_back(it->path());
      if (it->is_directory(ec)) it.disable_recursion_pending();
    }
  }
  for (const auto& path : stale) {
    std::error_code remove_error;
    if (fs::remove_all(path, remove_error) > 0) ++removed;
  }
  return removed;
}

TemporaryGuard::~TemporaryGuard() {
  if (path_.empty()) return;
  std::error_code ignored;
  fs::remove_all(path_, ignored);
}

}  // namespace demoplan
