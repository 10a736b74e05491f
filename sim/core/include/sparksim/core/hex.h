// Hash and checksum values as text: lower-case hexadecimal, zero-padded to a fixed width
// (dataset.json's "fnv1a64" values, the journal's CRC-32s).
#pragma once

#include <charconv>
#include <cstdint>
#include <string>

namespace sparksim {

// `value` in lower-case hex, zero-padded on the left to `digits` characters (more when the
// value needs them): Hex(0xbeef, 8) == "0000beef".
inline std::string Hex(std::uint64_t value, int digits) {
  char buf[16];
  const auto result = std::to_chars(buf, buf + sizeof buf, value, 16);
  const int length = static_cast<int>(result.ptr - buf);
  std::string text(static_cast<std::size_t>(digits > length ? digits - length : 0), '0');
  text.append(buf, result.ptr);
  return text;
}

}  // namespace sparksim
