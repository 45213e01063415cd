#include "pipeline/lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <thread>

#include <nlohmann/json.hpp>

#include "common/error.h"
#include "common/file_io.h"
#include "common/interrupt.h"
#include "common/reporter.h"
#include "common/time.h"

namespace demoplan {
namespace {

std::string ReadAll(int fd) {
  std::string text;
  char buffer[512];
  ::lseek(fd, 0, SEEK_SET);
  ssize_t n;
  while (text.size() < 4096 && (n = ::read(fd, buffer, sizeof(buffer))) > 0) {
    text.append(buffer, static_cast<std::size_t>(n));
  }
  return text;
}

std::string Describe(const std::string& record) {
  if (record.empty()) return "a run that has just started";
  try {
    const auto j = nlohmann::json::parse(record);
    return "pid " + std::to_string(j.value("pid", 0)) + " on host " +
           Excerpt(j.value("host", "?")) + " since " + Excerpt(j.value("since", "?"));
  } catch (const nlohmann::json::exception&) {
    return "an unreadable record";
  }
}

std::string Hostname() {
  char host[256] = {0};
  ::gethostname(host, sizeof(host) - 1);
  return host;
}

}  // namespace

WorkdirLock::WorkdirLock(const std::string& workdir, double wait_s,
                         const std::function<void(const std::string&)>& say) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(fs::symlink_status(workdir, ec)) && !fs::is_directory(workdir, ec)) {
    throw InputError(workdir, "is not a folder (a workdir is a folder demoplan creates)");
  }
  fs::create_directories(workdir, ec);
  if (ec) throw InputError(workdir, "cannot be created (" + ec.message() + ")");
  dir_fd_ = ::open(workdir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir_fd_ < 0) {
    throw InputError(workdir, std::string("cannot be opened: ") + std::strerror(errno));
  }
  path_ = (fs::path(workdir) / "lock").string();
  const auto holder = [this] {
    const int fd = ::open(path_.c_str(), O_RDONLY | O_NONBLOCK | O_NOFOLLOW | O_CLOEXEC);
    if (fd < 0) return std::string("its lock record was deleted");
    const std::string text = ReadAll(fd);
    ::close(fd);
    return Describe(text);
  };
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(std::max(0.0, wait_s));
  bool told = false;
  while (::flock(dir_fd_, LOCK_EX | LOCK_NB) != 0) {
    if (errno != EWOULDBLOCK && errno != EINTR) {
      const int error = errno;
      ::close(dir_fd_);
      dir_fd_ = -1;
      throw InputError(workdir, std::string("cannot lock: ") + std::strerror(error));
    }
    if (InterruptRequested() || std::chrono::steady_clock::now() >= deadline) {
      ::close(dir_fd_);
      dir_fd_ = -1;
      if (InterruptRequested()) throw Cancelled();
      throw InputError(path_, "the workdir is in use by another demoplan run (" + holder() +
                                  "); wait for it to finish or pass --wait-lock SECONDS");
    }
    if (!told) {
      say("workdir is locked by " + holder() + "; waiting");
      told = true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  fd_ = ::open(path_.c_str(), O_RDWR | O_CREAT | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC, 0644);
  struct stat st {};
  if (fd_ < 0 || ::fstat(fd_, &st) != 0 || !S_ISREG(st.st_mode)) {
    const int error = errno;
    const bool opened = fd_ >= 0;
    if (opened) ::close(fd_);
    fd_ = -1;
    ::close(dir_fd_);
    dir_fd_ = -1;
    throw InputError(path_, opened ? std::string("the lock record is not a regular file")
                                   : std::string("cannot open the lock record: ") +
                                         std::strerror(error));
  }
  const std::string previous = ReadAll(fd_);
  if (!previous.empty()) {
    stale_record_ = previous;
    say("warning: stale lock found (" + Describe(previous) +
        "): that run ended without releasing it; taking over");
  }
  const nlohmann::json record = {{"pid", static_cast<int>(::getpid())},
                                 {"host", Hostname()},
                                 {"since", IsoTimestamp()}};
  const std::string text = record.dump() + "\n";
  if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, text.data(), text.size(), 0) < 0) {
    say("warning: cannot record the lock holder in " + path_);
  }
  ::fsync(fd_);
}

WorkdirLock::~WorkdirLock() {
  if (fd_ >= 0) {
    // An empty lock record means "released cleanly"; leaving it behind only
    // makes the next run report it as stale.
    if (::ftruncate(fd_, 0) != 0) {
    }
    ::close(fd_);
  }
  if (dir_fd_ >= 0) {
    ::flock(dir_fd_, LOCK_UN);
    ::close(dir_fd_);
  }
}

}  // namespace demoplan
