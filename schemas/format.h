#ifndef DEMOPLAN_SCHEMAS_FORMAT_H_
#define DEMOPLAN_SCHEMAS_FORMAT_H_

// Numbers in the summaries and messages people read.

#include <cstdio>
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

// `v` to `digits` significant digits, as printf's "%.*g" (and a stream's
// default): Significant(0.000313822, 3) -> "0.000314", 1e-9 -> "1e-09".
inline std::string Significant(double v, int digits = 6) {
  char text[64];
  std::snprintf(text, sizeof(text), "%.*g", digits, v);
  return text;
}

}  // namespace demoplan

#endif  // DEMOPLAN_SCHEMAS_FORMAT_H_
