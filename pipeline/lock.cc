#include "pipeline/lock.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <thread>

#include <nlohmann/json.hpp>

#include "schemas/error.h"

namespace demoplan {
namespace {

std::string ReadAll(int fd) {
  std::string text;
  char buffer[512];
  ::lseek(fd, 0, SEEK_SET);
  ssize_t n;
  while ((n = ::read(fd, buffer, sizeof(buffer))) > 0) text.append(buffer, static_cast<std::size_t>(n));
  return text;
}

std::string Describe(const std::string& record) {
  try {
    const auto j = nlohmann::json::parse(record);
    return "pid " + std::to_string(j.value("pid", 0)) + " on host " + j.value("host", "?") +
           " since " + j.value("since", "?");
  } catch (const nlohmann::json::exception&) {
    return "an unreadable record";
  }
}

std::string Hostname() {
  char host[256] = {0};
  ::gethostname(host, sizeof(host) - 1);
  return host;
}

std::string Now() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char text[32];
  std::strftime(text, sizeof(text), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

}  // namespace

WorkdirLock::WorkdirLock(const std::string& workdir, double wait_s,
                         const std::function<void(const std::string&)>& say) {
  std::filesystem::create_directories(workdir);
  path_ = (std::filesystem::path(workdir) / "lock").string();
  fd_ = ::open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw InputError(path_, std::string("cannot open the lock: ") + std::strerror(errno));
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(std::max(0.0, wait_s));
  bool told = false;
  while (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    if (errno != EWOULDBLOCK && errno != EINTR) {
      ::close(fd_);
      throw InputError(path_, std::string("cannot lock: ") + std::strerror(errno));
    }
    const std::string holder = Describe(ReadAll(fd_));
    if (std::chrono::steady_clock::now() >= deadline) {
      ::close(fd_);
      fd_ = -1;
      throw InputError(path_, "the workdir is in use by another demoplan run (" + holder +
                                  "); wait for it to finish or pass --wait-lock SECONDS");
    }
    if (!told) {
      say("workdir is locked by " + holder + "; waiting");
      told = true;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  const std::string previous = ReadAll(fd_);
  if (!previous.empty()) {
    stale_record_ = previous;
    say("stale lock found (" + Describe(previous) +
        "): that run ended without releasing it; taking over");
  }
  const nlohmann::json record = {{"pid", static_cast<int>(::getpid())},
                                 {"host", Hostname()},
                                 {"since", Now()}};
  const std::string text = record.dump() + "\n";
  if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, text.data(), text.size(), 0) < 0) {
    say("warning: cannot record the lock holder in " + path_);
  }
  ::fsync(fd_);
}

WorkdirLock::~WorkdirLock() {
  if (fd_ < 0) return;
  // An empty lock file means "released cleanly".
  if (::ftruncate(fd_, 0) != 0) {
    // Leaving the record behind only makes the next run report it as stale.
  }
  ::flock(fd_, LOCK_UN);
  ::close(fd_);
}

}  // namespace demoplan
