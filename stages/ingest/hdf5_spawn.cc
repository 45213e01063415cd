// The parent's side of reading a session HDF5 file in a child process
// (hdf5_isolation.h). posix_spawn, not fork: this process runs TBB's
// threads, and a forked child of a multi-threaded process may only call
// async-signal-safe functions before exec.

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "common/error.h"
#include "common/file_io.h"
#include "common/format.h"
#include "common/interrupt.h"
#include "common/reporter.h"
#include "stages/ingest/hdf5_isolation.h"
#include "stages/ingest/ingest.h"

#ifndef DEMOPLAN_READ_HDF5_BUILT
#define DEMOPLAN_READ_HDF5_BUILT ""
#endif

namespace demoplan {
namespace {

namespace fs = std::filesystem;
constexpr const char* kReaderName = "demoplan-read-hdf5";

class Fd {
 public:
  explicit Fd(int fd = -1) : fd_(fd) {}
  ~Fd() { Close(); }
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  int get() const { return fd_; }
  void Reset(int fd) {
    Close();
    fd_ = fd;
  }
  void Close() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }

 private:
  int fd_;
};

void Pipe(Fd* read_end, Fd* write_end) {
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) {
    throw std::runtime_error(std::string("cannot create a pipe: ") + std::strerror(errno));
  }
  read_end->Reset(fds[0]);
  write_end->Reset(fds[1]);
}

std::string SignalName(int signal) {
  const char* name = ::sigabbrev_np(signal);
  return name == nullptr ? std::to_string(signal)
                         : std::to_string(signal) + ", SIG" + std::string(name);
}

// The child, its pipes, and waiting for it; killed if still running when
// this goes out of scope (an exception, an interrupt).
class Child {
 public:
  Child(const std::string& executable, const std::vector<std::string>& arguments) {
    Fd out_write, err_write;
    Pipe(&out_, &out_write);
    Pipe(&err_, &err_write);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_adddup2(&actions, out_write.get(), 1);
    posix_spawn_file_actions_adddup2(&actions, err_write.get(), 2);
    // Signals the parent blocks or ignores are not the child's business: it
    // must die of SIGPIPE if the parent goes, and of SIGINT with it.
    posix_spawnattr_t attributes;
    posix_spawnattr_init(&attributes);
    sigset_t none, all;
    sigemptyset(&none);
    sigfillset(&all);
    posix_spawnattr_setsigmask(&attributes, &none);
    posix_spawnattr_setsigdefault(&attributes, &all);
    posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
    std::vector<char*> argv;
    argv.push_back(const_cast<char*>(executable.c_str()));
    for (const auto& a : arguments) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    // A clean environment: nothing of the user's (HDF5_PLUGIN_PATH,
    // LD_PRELOAD, HDF5_USE_FILE_LOCKING ...) reaches the reader.
    char* environment[] = {nullptr};
    const int error = ::posix_spawn(&pid_, executable.c_str(), &actions, &attributes, argv.data(),
                                    environment);
    posix_spawn_file_actions_destroy(&actions);
    posix_spawnattr_destroy(&attributes);
    if (error != 0) {
      pid_ = -1;
      throw std::runtime_error("cannot run " + executable + ": " + std::strerror(error));
    }
  }
  ~Child() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      Reap();
    }
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  enum class Outcome { kDone, kTimedOut, kOutputTooLarge };

  // Reads both pipes until the child closes them, or until `deadline`.
  // Throws Cancelled on an interrupt.
  Outcome Collect(std::chrono::steady_clock::time_point deadline, std::size_t max_output) {
    char buffer[1 << 16];
    while (out_.get() >= 0 || err_.get() >= 0) {
      if (InterruptRequested()) throw Cancelled();
      const auto left = deadline - std::chrono::steady_clock::now();
      if (left <= std::chrono::steady_clock::duration::zero()) return Outcome::kTimedOut;
      // Short waits, so that an interrupt is seen within 0.1 s.
      const int wait_ms = static_cast<int>(std::min<long long>(
          100, std::chrono::duration_cast<std::chrono::milliseconds>(left).count() + 1));
      pollfd fds[2] = {{out_.get(), POLLIN, 0}, {err_.get(), POLLIN, 0}};
      if (::poll(fds, 2, wait_ms) < 0) {
        if (errno == EINTR) continue;
        throw std::runtime_error(std::string("poll: ") + std::strerror(errno));
      }
      for (int k = 0; k < 2; ++k) {
        if (fds[k].fd < 0 || fds[k].revents == 0) continue;
        const ssize_t n = ::read(fds[k].fd, buffer, sizeof buffer);
        if (n < 0 && (errno == EINTR || errno == EAGAIN)) continue;
        Fd& fd = k == 0 ? out_ : err_;
        if (n <= 0) {
          fd.Close();
          continue;
        }
        std::string& into = k == 0 ? output_ : errors_;
        // Standard error is kept only for a message's excerpt.
        if (k == 1 && into.size() > 4096) continue;
        into.append(buffer, static_cast<std::size_t>(n));
        if (k == 0 && into.size() > max_output) return Outcome::kOutputTooLarge;
      }
    }
    return Outcome::kDone;
  }

  // The child's wait status, once it has exited (it closed its pipes, so
  // it is exiting); waits until `deadline`, then kills it.
  int Wait(std::chrono::steady_clock::time_point deadline) {
    while (true) {
      int status = 0;
      const pid_t done = ::waitpid(pid_, &status, WNOHANG);
      if (done == pid_) {
        pid_ = -1;
        return status;
      }
      if (done < 0 && errno != EINTR) {
        pid_ = -1;
        throw std::runtime_error(std::string("waitpid: ") + std::strerror(errno));
      }
      if (InterruptRequested()) throw Cancelled();
      if (std::chrono::steady_clock::now() > deadline) {
        ::kill(pid_, SIGKILL);
        deadline = std::chrono::steady_clock::time_point::max();
      }
      ::usleep(2000);
    }
  }

  const std::string& output() const { return output_; }
  const std::string& errors() const { return errors_; }

 private:
  void Reap() {
    int status = 0;
    while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
    pid_ = -1;
  }

  pid_t pid_ = -1;
  Fd out_, err_;
  std::string output_, errors_;
};

bool IsExecutable(const fs::path& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec) && ::access(p.c_str(), X_OK) == 0;
}

}  // namespace

std::string Hdf5ReaderExecutable() {
  // A reader that is missing is an installation's fault, reported as the
  // user's to fix (exit 2), never replaced by reading in this process.
  const std::string how = std::string(" (demoplan reads HDF5 session files with ") + kReaderName +
                          "; install it next to demoplan, or name it in DEMOPLAN_READ_HDF5)";
  if (const char* override_path = std::getenv("DEMOPLAN_READ_HDF5");
      override_path != nullptr && *override_path != '\0') {
    if (!IsExecutable(override_path)) {
      throw InputError(std::string("DEMOPLAN_READ_HDF5 = ") + override_path,
                       "not an executable file" + how);
    }
    return override_path;
  }
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  const fs::path beside = ec ? fs::path(kReaderName) : self.parent_path() / kReaderName;
  if (!ec && IsExecutable(beside)) return beside.string();
  const std::string built = DEMOPLAN_READ_HDF5_BUILT;
  if (!built.empty() && IsExecutable(built)) return built;
  throw InputError(beside.string(), "not found" + how);
}

std::size_t MachineMemoryMegabytes() {
  const long pages = ::sysconf(_SC_PHYS_PAGES);
  const long page_size = ::sysconf(_SC_PAGE_SIZE);
  std::size_t megabytes =
      pages > 0 && page_size > 0 ? static_cast<std::size_t>(pages) * static_cast<std::size_t>(page_size) >> 20 : 8192;
  // A container's limit, on this process's group and every group above it:
  // cgroup v2's memory.max ("0::/path"; a byte count, or "max" for none) or
  // v1's memory.limit_in_bytes ("N:memory:/path").
  std::ifstream groups("/proc/self/cgroup");
  std::string line;
  while (std::getline(groups, line)) {
    fs::path root, file;
    std::size_t path_at = 0;
    if (line.rfind("0::", 0) == 0) {
      root = "/sys/fs/cgroup", file = "memory.max", path_at = 3;
    } else if (const auto at = line.find(":memory:"); at != std::string::npos) {
      root = "/sys/fs/cgroup/memory", file = "memory.limit_in_bytes", path_at = at + 8;
    } else {
      continue;
    }
    for (fs::path group = line.substr(path_at);; group = group.parent_path()) {
      std::ifstream limit(root / group.relative_path() / file);
      unsigned long long bytes = 0;
      if (limit >> bytes && bytes > 0) {
        megabytes = std::min<std::size_t>(megabytes, std::max<std::size_t>(1, bytes >> 20));
      }
      if (group == group.parent_path()) break;
    }
  }
  return megabytes;
}

ReadingBudget& ReadingBudget::ForThisMachine() {
  static ReadingBudget budget(MachineMemoryMegabytes());
  return budget;
}

void ReadingBudget::Acquire(std::size_t megabytes) {
  std::unique_lock<std::mutex> lock(mutex_);
  while (held_ != 0 && held_ + megabytes > megabytes_) {
    if (InterruptRequested()) throw Cancelled();
    released_.wait_for(lock, std::chrono::milliseconds(100));
  }
  held_ += megabytes;
}

void ReadingBudget::Release(std::size_t megabytes) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    held_ -= megabytes;
  }
  released_.notify_all();
}

std::size_t ReadingBudget::held() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return held_;
}

Hdf5Contents ReadHdf5Isolated(const std::string& path, const Hdf5Request& request,
                              const IngestOptions& options) {
  // Checked here too, so that a FIFO is refused before a child waits on it.
  RequireRegularFile(path, "session file");
  std::error_code ec;
  const auto size = fs::file_size(path, ec);
  if (ec) throw InputError(path, "cannot read the session file: " + ec.message());
  if (size == 0) throw InputError(path, "empty file, expected HDF5");
  const double limit_s = options.hdf5_read_s * (1.0 + static_cast<double>(size) / (100 << 20));

  Hdf5ReaderCall call;
  call.path = path;
  call.request = request;
  call.key = options.hdf5_key;
  call.time_key = options.hdf5_time_key;
  call.rate_hz = options.hdf5_rate_hz;
  call.max_samples = options.max_samples;
  call.max_channels = options.max_channels;
  call.memory_mb = options.hdf5_read_mb;
  call.cpu_s = static_cast<long>(std::ceil(limit_s)) + 1;

  const std::string executable = Hdf5ReaderExecutable();
  // The child's memory and its reply, both up to hdf5_read_mb.
  const ReadingShare share(ReadingBudget::ForThisMachine(), 2 * static_cast<std::size_t>(options.hdf5_read_mb));
  Child child(executable, Hdf5ReaderArguments(call));
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(limit_s));
  const std::string limits = "ingest.hdf5_read_s = " + Significant(options.hdf5_read_s) +
                             ", scaled by the file's size";
  switch (child.Collect(deadline, static_cast<std::size_t>(options.hdf5_read_mb) << 20)) {
    case Child::Outcome::kTimedOut:
      throw InputError(path, "libhdf5 did not finish reading this file within " +
                                 Significant(limit_s, 3) + " s (" + limits +
                                 "); the file is malformed, or larger than that limit allows");
    case Child::Outcome::kOutputTooLarge:
      throw InputError(path, "reading it gives more than ingest.hdf5_read_mb = " +
                                 std::to_string(options.hdf5_read_mb) + " MB of data");
    case Child::Outcome::kDone: break;
  }
  const int status = child.Wait(deadline + std::chrono::seconds(1));
  if (WIFSIGNALED(status)) {
    const int signal = WTERMSIG(status);
    if (signal == SIGINT && InterruptRequested()) throw Cancelled();
    if (signal == SIGXCPU) {
      throw InputError(path, "libhdf5 used more than " + std::to_string(call.cpu_s) +
                                 " s of CPU reading this file (" + limits +
                                 "); the file is malformed, or larger than that limit allows");
    }
    throw InputError(path, "libhdf5 crashed reading this file (signal " + SignalName(signal) +
                               "); the file is malformed");
  }
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  if (code != 0) {
    std::string said = child.errors().substr(0, 600);
    while (!said.empty() && (said.back() == '\n' || said.back() == ' ')) said.pop_back();
    throw std::runtime_error(executable + " failed on " + path + " (exit " + std::to_string(code) +
                             ")" + (said.empty() ? "" : ": " + Excerpt(said)));
  }
  return DecodeHdf5Stream(child.output(), path, request, options);
}

}  // namespace demoplan
