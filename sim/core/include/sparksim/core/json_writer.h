// JSON text written straight into a string, in nlohmann's layouts: dump(indent) (one value per
// line, `indent` spaces per level, `"key": value`, `[]` and `{}` for empty containers, no
// trailing newline) or dump() (one line, no spaces). Integers are decimal. Doubles are the
// shortest text that reads back to the same double (std::to_chars' digits, by ShortestDecimal),
// laid out like nlohmann lays out its own shortest digits: a fraction or ".0" below 1e15 (`1371.0`,
// `0.35`, `0.0001`), an exponent otherwise (`1e-05`, `1.5e+20`); non-finite values are written as
// null, like nlohmann. The text is nlohmann's byte for byte except where its Grisu2 prints a
// longer (equally exact) form of a double, about one double in 2500. Several times faster than
// building an nlohmann tree and dumping it: labels.json, the COCO files and the manifest of
// datasets of millions of frames.
#pragma once

#include <algorithm>
#include <charconv>
#include <cstddef>
#include <cstring>
#include <string>
#include <string_view>

#include <nlohmann/json.hpp>

namespace sparksim {

// RFC 3629 UTF-8 (what nlohmann accepts when it dumps or parses a string).
bool IsValidUtf8(std::string_view s);

// Writes `v` at `p` as nlohmann would (see above) and returns the end; `p` needs 40 characters
// of room.
char* FormatJsonDouble(char* p, double v);

class JsonWriter {
 public:
  // `indent`: nlohmann's dump(indent) layout; < 0: dump()'s (one line, no spaces).
  // `capacity`: the expected size (the text grows beyond it when needed).
  JsonWriter(std::size_t capacity, int indent)
      : text_(capacity, '\0'),
        p_(text_.data()),
        end_(p_ + text_.size()),
        one_line_(indent < 0),
        indent_(std::max(indent, 0)) {}

  // The text written since the last Drain, leaving the writer where it is in the document: a
  // large text is streamed out in pieces through one buffer. The view is valid until the next
  // write.
  std::string_view Drain() {
    const std::string_view text(text_.data(), static_cast<std::size_t>(p_ - text_.data()));
    p_ = text_.data();
    return text;
  }
  // The bytes since the last Drain.
  std::size_t size() const { return static_cast<std::size_t>(p_ - text_.data()); }

  // The text so far; the writer is empty afterwards.
  std::string Finish() && {
    text_.resize(static_cast<std::size_t>(p_ - text_.data()));
    return std::move(text_);
  }

  void BeginObject() { Open('{'); }
  void EndObject() { Close('}'); }
  void BeginArray() { Open('['); }
  void EndArray() { Close(']'); }

  // A key of the current object; `key` needs no escaping.
  void Key(std::string_view key) {
    Reserve(key.size() + 4);
    Separate();
    *p_++ = '"';
    Put(key);
    *p_++ = '"';
    AfterKey();
  }
  // Any valid UTF-8 key, escaped like String().
  void EscapedKey(std::string_view key) {
    Reserve(6 * key.size() + 4);
    Separate();
    PutQuoted(key);
    AfterKey();
  }

  void Double(double v) {
    BeginValue(kMaxNumber);
    p_ = FormatJsonDouble(p_, v);
  }
  template <typename Int>
  void Integer(Int v) {
    BeginValue(kMaxNumber);
    p_ = std::to_chars(p_, p_ + kMaxNumber, v).ptr;
  }
  void Bool(bool v) {
    BeginValue(5);
    Put(v ? std::string_view("true") : std::string_view("false"));
  }
  void Null() {
    BeginValue(4);
    Put("null");
  }
  // A string that needs no escaping.
  void PlainString(std::string_view s) {
    BeginValue(s.size() + 2);
    *p_++ = '"';
    Put(s);
    *p_++ = '"';
  }
  // Any valid UTF-8 string: escapes '"', '\' and the control characters, like nlohmann.
  void String(std::string_view s) {
    BeginValue(6 * s.size() + 2);
    PutQuoted(s);
  }

 private:
  static constexpr std::size_t kMaxNumber = 40;

  // Room for `n` characters after a separator and the indentation (and for the 16 spaces that
  // Indent() copies at once).
  void Reserve(std::size_t n) {
    n += static_cast<std::size_t>(std::max(depth_ * indent_, 16)) + 2;
    if (static_cast<std::size_t>(end_ - p_) < n) Grow(n);
  }
  void Grow(std::size_t n) {
    const auto used = static_cast<std::size_t>(p_ - text_.data());
    text_.resize(std::max(2 * text_.size(), used + n));
    p_ = text_.data() + used;
    end_ = text_.data() + text_.size();
  }
  void Put(std::string_view s) {
    std::memcpy(p_, s.data(), s.size());
    p_ += s.size();
  }
  void AfterKey() {
    *p_++ = ':';
    if (!one_line_) *p_++ = ' ';
    after_key_ = true;
  }
  void PutQuoted(std::string_view s);
  void Indent() {
    const int n = depth_ * indent_;
    if (n <= 16) {
      std::memcpy(p_, "                ", 16);  // one fixed-size store
    } else {
      std::memset(p_, ' ', static_cast<std::size_t>(n));
    }
    p_ += n;
  }
  // The line break and indentation before an element (none at the root, none after a key).
  void Separate() {
    if (depth_ == 0) return;
    if (!first_) *p_++ = ',';
    first_ = false;
    if (one_line_) return;
    *p_++ = '\n';
    Indent();
  }
  void BeginValue(std::size_t n) {
    Reserve(n);
    if (after_key_) {
      after_key_ = false;
    } else {
      Separate();
    }
  }
  void Open(char c) {
    BeginValue(1);
    *p_++ = c;
    ++depth_;
    first_ = true;
  }
  void Close(char c) {
    Reserve(1);
    --depth_;
    if (!first_ && !one_line_) {  // an empty container stays on one line: [] or {}
      *p_++ = '\n';
      Indent();
    }
    *p_++ = c;
    first_ = false;  // the enclosing container now has an element
  }

  std::string text_;
  char* p_;
  char* end_;
  const bool one_line_;
  const int indent_;
  int depth_ = 0;
  bool first_ = false;  // nothing written yet in the innermost open container
  bool after_key_ = false;
};

// Writes an nlohmann value (its object keys in their order) through `w`; strings must be
// valid UTF-8.
void WriteJsonValue(JsonWriter& w, const nlohmann::ordered_json& value);

}  // namespace sparksim
