#include "common/format.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>

#include <gtest/gtest.h>

namespace demoplan {
namespace {

TEST(WithThousands, GroupsEveryThreeDigits) {
  EXPECT_EQ(WithThousands(0), "0");
  EXPECT_EQ(WithThousands(999), "999");
  EXPECT_EQ(WithThousands(1000), "1,000");
  EXPECT_EQ(WithThousands(2370753), "2,370,753");
  EXPECT_EQ(WithThousands(-1234567), "-1,234,567");
}

TEST(ConvertedOrDash, AppliesThePrintfConversionOrShowsADash) {
  EXPECT_EQ(ConvertedOrDash(0.123456, "%.4g"), "0.1235");
  EXPECT_EQ(ConvertedOrDash(12345.678, "%.4g"), "1.235e+04");
  EXPECT_EQ(ConvertedOrDash(0.25, "%+.3f"), "+0.250");
  EXPECT_EQ(ConvertedOrDash(-0.25, "%+.3f"), "-0.250");
  EXPECT_EQ(ConvertedOrDash(2.0 / 3.0, "%.3g"), "0.667");
  EXPECT_EQ(ConvertedOrDash(std::nan(""), "%.3f"), "-");
  EXPECT_EQ(ConvertedOrDash(-INFINITY, "%+.3f"), "-");
}

TEST(Decimal, SignificantDigitsWithoutAnExponent) {
  EXPECT_EQ(Decimal(0.000359872, 3), "0.00036");
  EXPECT_EQ(Decimal(1.065e-06), "0.000001065");
  EXPECT_EQ(Decimal(0.19859203842690953), "0.1986");
  EXPECT_EQ(Decimal(2370753.4), "2,371,000");
  EXPECT_EQ(Decimal(12.0), "12");
  EXPECT_EQ(Decimal(0.5), "0.5");
  EXPECT_EQ(Decimal(0.0), "0");
  EXPECT_EQ(Decimal(-0.05999), "-0.05999");
  // A carry moves the exponent: four digits of 9.99996 are 10.00.
  EXPECT_EQ(Decimal(9.99996), "10");
  EXPECT_EQ(Decimal(0.0164, 4, true), "+0.0164");
  EXPECT_EQ(Decimal(-3.0, 4, true), "-3");
  EXPECT_EQ(Decimal(0.0, 4, true), "0");
  // Far out of range the exponent stays, as printf's %g writes it.
  EXPECT_EQ(Decimal(1e-12), "1e-12");
  EXPECT_EQ(Decimal(2.5e17), "2.5e+17");
}

// Over many magnitudes and signs: the text, read back with its commas
// removed, is the value to the digits asked for, as printf's %.*e rounds it.
TEST(Decimal, ReadsBackAsTheValueRoundedToItsDigits) {
  std::mt19937 random(17);
  std::uniform_real_distribution<double> exponent(-8.5, 14.5), mantissa(1.0, 10.0);
  for (int i = 0; i < 5000; ++i) {
    const int digits = 1 + i % 6;
    const double v = (i % 2 ? -1 : 1) * mantissa(random) * std::pow(10.0, std::floor(exponent(random)));
    std::string text = Decimal(v, digits);
    ASSERT_EQ(text.find('e'), std::string::npos) << v;
    std::string bare;
    for (char c : text) {
      if (c != ',') bare += c;
    }
    char expected[64];
    std::snprintf(expected, sizeof expected, "%.*e", digits - 1, v);
    EXPECT_EQ(std::strtod(bare.c_str(), nullptr), std::strtod(expected, nullptr))
        << v << " at " << digits << " digits: " << text;
  }
}

}  // namespace
}  // namespace demoplan
