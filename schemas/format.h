#ifndef DEMOPLAN_SCHEMAS_FORMAT_H_
#define DEMOPLAN_SCHEMAS_FORMAT_H_

// Numbers in the summaries and messages people read.

#include <cmath>
#include <string>
#include <string_view>

#include <fmt/format.h>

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

// `v` with `decimals` digits after the point, as printf's "%.*f":
// Fixed(0.5) -> "0.500".
inline std::string Fixed(double v, int decimals = 3) { return fmt::format("{:.{}f}", v, decimals); }

// Fixed, or "-" where there is no number to show (NaN, infinity).
inline std::string FixedOrDash(double v, int decimals = 3) {
  return std::isfinite(v) ? Fixed(v, decimals) : "-";
}

// `v` to `digits` significant digits, as printf's "%.*g" (and a stream's
// default): Significant(0.000313822, 3) -> "0.000314", 1e-9 -> "1e-09".
inline std::string Significant(double v, int digits = 6) {
  return fmt::format("{:.{}g}", v, digits);
}

// `text` without leading and trailing blanks (space, tab, CR, LF).
inline std::string_view Trim(std::string_view text) {
  const auto begin = text.find_first_not_of(" \t\r\n");
  if (begin == std::string_view::npos) return {};
  return text.substr(begin, text.find_last_not_of(" \t\r\n") - begin + 1);
}

}  // namespace demoplan

#endif  // DEMOPLAN_SCHEMAS_FORMAT_H_
