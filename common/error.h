#ifndef DEMOPLAN_COMMON_ERROR_H_
#define DEMOPLAN_COMMON_ERROR_H_

#include <stdexcept>
#include <string>

namespace demoplan {

// A problem with what the user gave us: a file, a parameter, a command-line
// argument. The message names the place ("sessions/s01.csv:12:3") and what
// was expected. The command line turns it into exit code 2.
class InputError : public std::runtime_error {
 public:
  InputError(const std::string& where, const std::string& what)
      : std::runtime_error(where.empty() ? what : where + ": " + what),
        where_(where),
        what_(what) {}
  const std::string& where() const { return where_; }
  const std::string& problem() const { return what_; }

 private:
  std::string where_;
  std::string what_;
};

// A plan request that was refused because the start is outside the
// demonstrated, known-safe area; an operator has to guide the arm. Exit 3.
class PlanRefused : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// "file:row:column" with the parts that are known (row/column 1-based,
// 0 meaning unknown).
std::string Place(const std::string& file, long row = 0, long column = 0);

}  // namespace demoplan

#endif  // DEMOPLAN_COMMON_ERROR_H_
