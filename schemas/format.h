#ifndef DEMOPLAN_SCHEMAS_FORMAT_H_
#define DEMOPLAN_SCHEMAS_FORMAT_H_

// Numbers in the summaries and messages people read.

#include <string>

namespace demoplan {

// 1234567 -> "1,234,567".
inline std::string WithThousands(long long n) {
  const std::string digits = std::to_string(n < 0 ? -n : n);
  std::string out = n < 0 ? "-" : "";
  for (std::size_t i = 0; i < digits.size(); ++i) {
    if (i > 0 && (digits.size() - i) % 3 == 0) out += ',';
    out += digits[i];
  }
  return out;
}

// A count and its noun: "1 cell", "2,048 cells".
inline std::string Counted(long long n, const std::string& one, const std::string& many) {
  return WithThousands(n) + " " + (n == 1 ? one : many);
}

}  // namespace demoplan

#endif  // DEMOPLAN_SCHEMAS_FORMAT_H_
