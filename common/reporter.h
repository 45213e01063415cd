#ifndef DEMOPLAN_COMMON_REPORTER_H_
#define DEMOPLAN_COMMON_REPORTER_H_

#include <string>
#include <string_view>

namespace demoplan {

// What a stage needs from whoever runs it: a place to report progress and
// messages, and a way to learn that it should stop. The driver passes one
// that prints and records; tests pass the silent default.
class Reporter {
 public:
  virtual ~Reporter() = default;
  // fraction in [0, 1] of the stage's work; `what` says what is being done.
  virtual void Progress(double fraction, std::string_view what) {
    (void)fraction;
    (void)what;
  }
  virtual void Info(std::string_view message) { (void)message; }
  virtual void Warn(std::string_view message) { (void)message; }
  // Long loops poll this and stop by throwing Cancelled.
  virtual bool Cancelled() const { return false; }
};

// A Reporter that says nothing; for tests and library use.
inline Reporter& SilentReporter() {
  static Reporter silent;
  return silent;
}

struct Cancelled : std::exception {
  const char* what() const noexcept override { return "cancelled"; }
};

}  // namespace demoplan

#endif  // DEMOPLAN_COMMON_REPORTER_H_
