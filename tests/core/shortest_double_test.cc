// ShortestDecimal against std::to_chars (Ryu in libstdc++), and FormatJsonDouble's text against
// one built from std::to_chars: random bit patterns, label-like values, every binary exponent
// with the mantissas at its ends, powers of two (where the spacing halves below), subnormals.
#include "sparksim/core/shortest_double.h"

#include <gtest/gtest.h>

#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "sparksim/core/json_writer.h"

namespace sparksim {
namespace {

// Digits and exponent of std::to_chars' shortest scientific text of v > 0.
DecimalDouble FromToChars(double v) {
  char text[40];
  const char* const end =
      std::to_chars(text, text + sizeof(text), v, std::chars_format::scientific).ptr;
  DecimalDouble d;
  int count = 0;
  const char* p = text;
  for (; *p != 'e'; ++p) {
    if (*p == '.') continue;
    d.digits = 10 * d.digits + static_cast<std::uint64_t>(*p - '0');
    ++count;
  }
  int exponent = 0;
  std::from_chars(p + 1 + (p[1] == '+'), end, exponent);
  d.exponent = exponent - (count - 1);
  return d;
}

std::vector<double> Values() {
  std::mt19937_64 rng(3);
  std::vector<double> values;
  for (int i = 0; i < 600000; ++i) {
    values.push_back(std::bit_cast<double>(rng() >> 1));  // any positive bits
    values.push_back(std::uniform_real_distribution<double>(0.0, 2000.0)(rng));  // pixels
    values.push_back(std::uniform_real_distribution<double>(0.0, 1.0)(rng));
  }
  for (std::uint64_t e = 0; e < 2047; ++e) {
    for (const std::uint64_t m : {std::uint64_t{0}, std::uint64_t{1}, std::uint64_t{2},
                                  (std::uint64_t{1} << 52) - 1, (std::uint64_t{1} << 51)}) {
      values.push_back(std::bit_cast<double>((e << 52) | m));
    }
  }
  for (std::uint64_t t = 1; t < 3000; ++t) values.push_back(std::bit_cast<double>(t));
  for (int i = 1; i < 20000; ++i) {
    values.insert(values.end(), {double(i), i / 10.0, i / 1000.0, i * 1e-7, i * 1e15, i + 0.5,
                                 0.1 * i, i * 1e-300, i * 1e300});
  }
  values.insert(values.end(), {5e-324, 2.2250738585072014e-308, 1.7976931348623157e308, 1e23,
                               9007199254740993.0, 0.3, 2.0 / 3.0, 1e-4, 1e15});
  std::erase_if(values, [](double v) { return !(v > 0.0) || !std::isfinite(v); });
  return values;
}

TEST(ShortestDecimalTest, DigitsAreThoseOfToChars) {
  const std::vector<double> values = Values();
  ASSERT_GT(values.size(), 1900000u);
  for (const double v : values) {
    const DecimalDouble got = ShortestDecimal(v), want = FromToChars(v);
    ASSERT_EQ(got.digits, want.digits) << std::hexfloat << v;
    ASSERT_EQ(got.exponent, want.exponent) << std::hexfloat << v;
    ASSERT_NE(got.digits % 10, 0u);
  }
}

// nlohmann's layout: fixed notation for 1e-4 <= |v| < 1e15 (whole numbers with ".0"), to_chars'
// scientific otherwise.
TEST(ShortestDecimalTest, JsonTextIsToCharsInNlohmannsLayout) {
  std::vector<double> values = Values();
  const std::size_t n = values.size();
  for (std::size_t i = 0; i < n; i += 3) values.push_back(-values[i]);
  values.push_back(0.0);
  values.push_back(-0.0);
  for (const double v : values) {
    char want[64];
    char* end = want;
    const double a = std::abs(v);
    if (a < 1e15 && a == std::trunc(a)) {
      end = std::to_chars(want, want + 40, v, std::chars_format::fixed).ptr;
      if (std::signbit(v) && v == 0.0) end = std::copy_n("-0", 2, want);
      end = std::copy_n(".0", 2, end);
    } else if (a >= 1e-4 && a < 1e15) {
      end = std::to_chars(want, want + 40, v, std::chars_format::fixed).ptr;
    } else {
      end = std::to_chars(want, want + 40, v, std::chars_format::scientific).ptr;
    }
    char got[64];
    ASSERT_EQ(std::string(got, FormatJsonDouble(got, v)), std::string(want, end))
        << std::hexfloat << v;
  }
}

}  // namespace
}  // namespace sparksim
