// The shortest decimal that reads back as a given double (the digits std::to_chars prints
// for it), by Giulietti's Schubfach algorithm ("The Schubfach way to render doubles", 2020):
// three 128-bit products with a tabled power of ten instead of Ryu's several, so labels and
// annotations, which are mostly such numbers, are written about twice as fast.
//
// ShortestDecimal(v) for a finite v > 0 returns {digits, exponent} with v's shortest
// round-trip decimal = digits * 10^exponent, digits without trailing zeros (digits % 10 != 0)
// and at most 17 digits; among equally short decimals, the one nearest v (ties to an even
// last digit). Subnormals (below 2.3e-308) go through std::to_chars. A test compares it with
// std::to_chars over every binary exponent.
#pragma once

#include <cstdint>

namespace sparksim {

struct DecimalDouble {
  std::uint64_t digits = 0;
  int exponent = 0;
};

DecimalDouble ShortestDecimal(double v);

}  // namespace sparksim
