#ifndef DEMOPLAN_COMMON_TIME_H_
#define DEMOPLAN_COMMON_TIME_H_

// Times written into run records, artifact headers and locks: UTC, to the
// second, so that records from machines in other time zones compare.

#include <chrono>
#include <ctime>
#include <string>

namespace demoplan {

// `format` (strftime) of `t` in UTC.
inline std::string FormatUtc(std::time_t t, const char* format) {
  std::tm tm{};
  gmtime_r(&t, &tm);
  char text[64];
  return std::string(text, std::strftime(text, sizeof(text), format, &tm));
}

// "2026-12-15T02:32:36Z" (ISO 8601).
inline std::string IsoTimestamp(
    std::chrono::system_clock::time_point t = std::chrono::system_clock::now()) {
  return FormatUtc(std::chrono::system_clock::to_time_t(t), "%Y-%m-%dT%H:%M:%SZ");
}

// "20261215T023225": the same, compact, for names (run ids).
inline std::string CompactTimestamp(std::chrono::system_clock::time_point t) {
  return FormatUtc(std::chrono::system_clock::to_time_t(t), "%Y%m%dT%H%M%S");
}

}  // namespace demoplan

#endif  // DEMOPLAN_COMMON_TIME_H_
