#include "sparksim/core/json_writer.h"

#include <array>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "sparksim/core/shortest_double.h"

namespace sparksim {

// RFC 3629 UTF-8 (what nlohmann accepts when it dumps or parses a string).
bool IsValidUtf8(std::string_view s) {
  std::size_t i = 0;
  while (i < s.size()) {
    const auto c = static_cast<unsigned char>(s[i]);
    if (c < 0x80) {
      ++i;
      continue;
    }
    std::size_t len = 0;
    unsigned char lo = 0x80, hi = 0xBF;  // range of the second byte
    if (c >= 0xC2 && c <= 0xDF) {
      len = 2;
    } else if (c >= 0xE0 && c <= 0xEF) {
      len = 3;
      if (c == 0xE0) lo = 0xA0;  // no overlong forms
      if (c == 0xED) hi = 0x9F;  // no surrogates
    } else if (c >= 0xF0 && c <= 0xF4) {
      len = 4;
      if (c == 0xF0) lo = 0x90;  // no overlong forms
      if (c == 0xF4) hi = 0x8F;  // nothing above U+10FFFF
    } else {
      return false;
    }
    if (s.size() - i < len) return false;
    const auto c1 = static_cast<unsigned char>(s[i + 1]);
    if (c1 < lo || c1 > hi) return false;
    for (std::size_t k = 2; k < len; ++k) {
      const auto ck = static_cast<unsigned char>(s[i + k]);
      if (ck < 0x80 || ck > 0xBF) return false;
    }
    i += len;
  }
  return true;
}

namespace {

// nlohmann writes its shortest digits in fixed notation when the decimal point falls within
// the first 15 digits (1e-4 <= |v| < 1e15, with ".0" for whole numbers) and in to_chars'
// scientific notation otherwise. The range is decided on the value (the same, parsing being
// monotonic); the digits are ShortestDecimal's, those of to_chars.
char* FormatFiniteDouble(char* p, double v) {
  if (std::signbit(v)) {
    *p++ = '-';
    v = -v;
  }
  if (v < 1e15 && v == std::trunc(v)) {  // whole numbers, zero included: the integer and ".0"
    p = std::to_chars(p, p + 16, static_cast<std::uint64_t>(v)).ptr;
    *p++ = '.';
    *p++ = '0';
    return p;
  }
  const DecimalDouble d = ShortestDecimal(v);
  // The digits, right-aligned in `buffer`, two at a time.
  static constexpr char kPairs[] =
      "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
      "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
      "8081828384858687888990919293949596979899";
  char buffer[24];
  char* digits = buffer + sizeof(buffer);
  std::uint64_t rest = d.digits;
  while (rest >= 100) {
    digits -= 2;
    std::memcpy(digits, kPairs + 2 * (rest % 100), 2);
    rest /= 100;
  }
  if (rest >= 10) {
    digits -= 2;
    std::memcpy(digits, kPairs + 2 * rest, 2);
  } else {
    *--digits = static_cast<char>('0' + rest);
  }
  const int k = static_cast<int>(buffer + sizeof(buffer) - digits);  // > 0
  const int n = d.exponent + k;    // the decimal point after n digits
  if (!(v >= 1e-4 && v < 1e15)) {  // d[.ddd]e(+|-)XX[X]
    *p++ = digits[0];
    if (k > 1) {
      *p++ = '.';
      std::memcpy(p, digits + 1, static_cast<std::size_t>(k - 1));
      p += k - 1;
    }
    const int e = n - 1;
    *p++ = 'e';
    *p++ = e < 0 ? '-' : '+';
    const int a = e < 0 ? -e : e;
    if (a >= 100) *p++ = static_cast<char>('0' + a / 100);
    std::memcpy(p, kPairs + 2 * (a % 100), 2);
    return p + 2;
  }
  // n in [-3, 15]; k > n digits, as v is not whole.
  if (n <= 0) {  // 0.[000]digits
    std::memcpy(p, "0.000", 5);
    p += 2 - n;
    std::memcpy(p, digits, static_cast<std::size_t>(k));
    return p + k;
  }
  std::memcpy(p, digits, static_cast<std::size_t>(n));  // dig.its
  p += n;
  *p++ = '.';
  std::memcpy(p, digits + n, static_cast<std::size_t>(k - n));
  return p + (k - n);
}

}  // namespace

char* FormatJsonDouble(char* p, double v) {
  if (!std::isfinite(v)) {
    std::memcpy(p, "null", 4);
    return p + 4;
  }
  return FormatFiniteDouble(p, v);
}

void JsonWriter::PutQuoted(std::string_view s) {
  *p_++ = '"';
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    if (c >= 0x20 && c != '"' && c != '\\') {
      *p_++ = ch;
      continue;
    }
    *p_++ = '\\';
    switch (c) {
      case '"':
        *p_++ = '"';
        break;
      case '\\':
        *p_++ = '\\';
        break;
      case '\b':
        *p_++ = 'b';
        break;
      case '\f':
        *p_++ = 'f';
        break;
      case '\n':
        *p_++ = 'n';
        break;
      case '\r':
        *p_++ = 'r';
        break;
      case '\t':
        *p_++ = 't';
        break;
      default:
        *p_++ = 'u';
        *p_++ = '0';
        *p_++ = '0';
        *p_++ = "0123456789abcdef"[c >> 4];
        *p_++ = "0123456789abcdef"[c & 0xF];
    }
  }
  *p_++ = '"';
}

void WriteJsonValue(JsonWriter& w, const nlohmann::ordered_json& value) {
  using Type = nlohmann::ordered_json::value_t;
  switch (value.type()) {
    case Type::object:
      w.BeginObject();
      for (auto it = value.begin(); it != value.end(); ++it) {
        w.EscapedKey(it.key());
        WriteJsonValue(w, it.value());
      }
      w.EndObject();
      return;
    case Type::array:
      w.BeginArray();
      for (const auto& v : value) WriteJsonValue(w, v);
      w.EndArray();
      return;
    case Type::string:
      w.String(value.get_ref<const std::string&>());
      return;
    case Type::boolean:
      w.Bool(value.get<bool>());
      return;
    case Type::number_integer:
      w.Integer(value.get<std::int64_t>());
      return;
    case Type::number_unsigned:
      w.Integer(value.get<std::uint64_t>());
      return;
    case Type::number_float:
      w.Double(value.get<double>());
      return;
    case Type::null:
    case Type::discarded:
    case Type::binary:
      w.Null();
      return;
  }
}

}  // namespace sparksim
