#include "pipeline/log.h"

#include <memory>

#include <spdlog/sinks/stdout_sinks.h>

#include "common/interrupt.h"

namespace demoplan {

namespace {

Verbosity current = Verbosity::kNormal;

spdlog::level::level_enum LevelOf(Verbosity v) {
  switch (v) {
    case Verbosity::kQuiet:
      return spdlog::level::warn;
    case Verbosity::kVerbose:
      return spdlog::level::debug;
    case Verbosity::kNormal:
      break;
  }
  return spdlog::level::info;
}

std::shared_ptr<spdlog::logger> Make() {
  auto logger = std::make_shared<spdlog::logger>(
      "demoplan", std::make_shared<spdlog::sinks::stderr_sink_mt>());
  logger->set_pattern("%v");
  logger->set_level(LevelOf(current));
  // Each message at once, so that it interleaves in order with the
  // progress line and with standard output on a shared terminal.
  logger->flush_on(spdlog::level::trace);
  return logger;
}

}  // namespace

spdlog::logger& Log() {
  static const std::shared_ptr<spdlog::logger> logger = Make();
  return *logger;
}

void SetVerbosity(Verbosity verbosity) {
  current = verbosity;
  Log().set_level(LevelOf(verbosity));
}

Verbosity CurrentVerbosity() { return current; }

void LogReporter::Progress(double fraction, std::string_view what) {
  Log().debug("  {}: {:3.0f}% {}", stage_, 100.0 * fraction, what);
}

void LogReporter::Info(std::string_view message) { Log().debug("{}: {}", stage_, message); }

void LogReporter::Warn(std::string_view message) {
  Log().warn("{}: warning: {}", stage_, message);
}

bool LogReporter::Cancelled() const { return InterruptRequested(); }

}  // namespace demoplan
