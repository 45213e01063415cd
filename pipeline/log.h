#ifndef DEMOPLAN_PIPELINE_LOG_H_
#define DEMOPLAN_PIPELINE_LOG_H_

#include <string>
#include <string_view>

#include <spdlog/logger.h>

#include "common/reporter.h"

namespace demoplan {

// How much the command line says on standard error besides its output.
//   quiet:   warnings and errors only (the table or result stays on stdout);
//   normal:  also why each stage runs, the progress line on a terminal,
//            and what a command wrote;
//   verbose: also the stages' own messages (timings, what was read) and
//            progress as plain lines when standard error is not a terminal.
enum class Verbosity { kQuiet, kNormal, kVerbose };

// The one logger of the command line's messages to people, on standard
// error, with no decoration: a message reads as it is written. Messages
// at info level show by default, debug ones with --verbose.
spdlog::logger& Log();

void SetVerbosity(Verbosity verbosity);
Verbosity CurrentVerbosity();

// A stage's Reporter outside the driver (`demoplan stage`): its messages
// reach the log as a run's would, progress as lines with --verbose, and
// Ctrl-C stops it.
class LogReporter : public Reporter {
 public:
  explicit LogReporter(std::string stage) : stage_(std::move(stage)) {}
  void Progress(double fraction, std::string_view what) override;
  void Info(std::string_view message) override;
  void Warn(std::string_view message) override;
  bool Cancelled() const override;

 private:
  std::string stage_;
};

}  // namespace demoplan

#endif  // DEMOPLAN_PIPELINE_LOG_H_
