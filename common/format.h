#ifndef DEMOPLAN_COMMON_FORMAT_H_
#define DEMOPLAN_COMMON_FORMAT_H_

// Numbers in the summaries and messages people read.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <string_view>

#include <fmt/format.h>
#include <fmt/printf.h>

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

// `v` through one printf conversion ("%.3f", "%+.3f", "%.4g"), for tables
// whose columns each pick theirs; "-" where there is no number to show.
inline std::string ConvertedOrDash(double v, const char* conversion) {
  return std::isfinite(v) ? fmt::sprintf(conversion, v) : "-";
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

// A measured value for people: `digits` significant digits in plain
// decimal notation, the integer part grouped in thousands, and a sign on
// request (for changes): Decimal(1.065e-06) -> "0.000001065",
// Decimal(2370753.4) -> "2,371,000", Decimal(0.0164, 4, true) -> "+0.0164".
// Values beyond 1e-9 .. 1e15 in magnitude keep the exponent, where plain
// digits would no longer be read at a glance.
inline std::string Decimal(double v, int digits = 4, bool sign = false) {
  const std::string plus = sign && v > 0 ? "+" : "";
  if (v == 0 || !std::isfinite(v) || std::fabs(v) < 1e-9 || std::fabs(v) >= 1e15) {
    return plus + (v == 0 ? std::string("0") : Significant(v, digits));
  }
  // Rounded to its significant digits first, so that a carry (9.9996 ->
  // 10.00) moves the exponent.
  char text[64];
  std::snprintf(text, sizeof(text), "%.*e", digits - 1, v);
  const double rounded = std::strtod(text, nullptr);
  const int exponent = std::atoi(std::strchr(text, 'e') + 1);
  const int decimals = exponent >= digits - 1 ? 0 : digits - 1 - exponent;
  std::snprintf(text, sizeof(text), "%.*f", decimals, std::fabs(rounded));
  std::string plain = text;
  if (plain.find('.') != std::string::npos) {
    plain.erase(plain.find_last_not_of('0') + 1);
    if (plain.back() == '.') plain.pop_back();
  }
  const std::size_t point = std::min(plain.find('.'), plain.size());
  const std::string whole = WithThousands(std::atoll(plain.substr(0, point).c_str()));
  return (v < 0 ? "-" : plus) + whole + plain.substr(point);
}

}  // namespace demoplan

#endif  // DEMOPLAN_COMMON_FORMAT_H_
