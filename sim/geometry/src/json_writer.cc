#include "sparksim/geometry/json_writer.h"

#include <array>
#include <bit>
#include <cmath>
#include <cstdint>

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
// scientific notation otherwise. The range is decided on the value (the same, parsing being monotonic), and the
// digits always come from to_chars' scientific notation, its cheapest.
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
  if (!(v >= 1e-4 && v < 1e15))
    return std::to_chars(p, p + 30, v, std::chars_format::scientific).ptr;
  // d[.dddd]e(+|-)XX: n in [-3, 15] is the position of the decimal point after the first digit
  // (an exponent of two digits); k > n digits, as v is not whole.
  char sci[48] = {};
  const char* const end = std::to_chars(sci, sci + 32, v, std::chars_format::scientific).ptr;
  const int exp10 = 10 * (end[-2] - '0') + (end[-1] - '0');
  const int n = (end[-3] == '-' ? -exp10 : exp10) + 1;
  const int k = end - sci > 5 ? static_cast<int>(end - sci) - 5 : 1;
  if (n <= 0) {  // 0.[000]digits
    std::memcpy(p, "0.000000", 8);
    p += 2 - n;
    *p = sci[0];
    std::memcpy(p + 1, sci + 2, 16);  // fixed-size copies, trimmed by the returned end
    return p + k;
  }
  *p = sci[0];  // dig.its
  std::memcpy(p + 1, sci + 2, 16);
  p += n;
  *p = '.';
  std::memcpy(p + 1, sci + n + 1, 16);
  return p + 1 + (k - n);
}

// The text of recently formatted values, by their bits, per thread: labels repeat many values
// within a frame and across frames (the camera, the car's dimensions, box corners), and the
// shortest digits cost tens of nanoseconds.
struct DoubleMemo {
  struct Entry {
    std::uint64_t bits = ~std::uint64_t{0};  // a NaN: never stored
    std::uint32_t size = 0;
    char text[28];
  };
  std::array<Entry, 256> entries;

  Entry& Slot(std::uint64_t bits) { return entries[(bits * 0x9E3779B97F4A7C15ull) >> 56]; }
};
thread_local DoubleMemo memo;

}  // namespace

char* FormatJsonDouble(char* p, double v) {
  if (!std::isfinite(v)) {
    std::memcpy(p, "null", 4);
    return p + 4;
  }
  const std::uint64_t bits = std::bit_cast<std::uint64_t>(v);
  DoubleMemo::Entry& entry = memo.Slot(bits);
  if (entry.bits == bits) {
    std::memcpy(p, entry.text, sizeof(entry.text));  // a fixed size: the writer reserved it
    return p + entry.size;
  }
  char* const end = FormatFiniteDouble(p, v);
  entry.bits = bits;
  entry.size = static_cast<std::uint32_t>(end - p);
  std::memcpy(entry.text, p, entry.size);
  return end;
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
