// Strict YAML reading (pbrt's ReportUnused, Mitsuba's unqueried properties): values are read
// through typed Get(key, default) calls, and YamlFile::Finish() fails on every key that was
// never read. Every error names the file, the 1-based line and the full key path
// ("segments[2].radius"), and is thrown as InputError (exit code 2).
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "sparksim/core/error.h"

namespace sparksim {

class YamlMap;

namespace internal {
struct YamlContext;
}

// One parsed YAML document.
class YamlFile {
 public:
  // Parses `path`; a missing file or a syntax error is an InputError.
  static YamlFile Load(const std::string& path);
  // Parses `text`; `name` stands in for the file name in messages.
  static YamlFile FromString(const std::string& text, const std::string& name);

  // The top-level mapping (an empty document reads as an empty mapping).
  YamlMap Root();
  // Throws InputError naming the first key (in document order) that was never read.
  void Finish() const;

  const std::string& path() const;

 private:
  explicit YamlFile(std::shared_ptr<internal::YamlContext> context);
  std::shared_ptr<internal::YamlContext> context_;
};

// A mapping inside a YamlFile. Cheap to copy; all copies share the file's bookkeeping.
class YamlMap {
 public:
  bool Has(const std::string& key) const;
  // `key` is present and holds a mapping (marks nothing as read).
  bool IsMap(const std::string& key) const;

  // Typed reads. T is bool, int, double, std::string, or std::vector of those. A value of
  // the wrong type is an InputError naming the key.
  template <typename T>
  T Get(const std::string& key, const T& default_value) const;
  template <typename T>
  T Require(const std::string& key) const;
  template <typename T>
  std::optional<T> GetOptional(const std::string& key) const;

  // Angles: the YAML key carries degrees (`*_deg`), the value returned is in radians.
  double GetAngleDeg(const std::string& key, double default_deg) const;

  // Child mappings and lists of mappings.
  YamlMap Map(const std::string& key) const;  // required
  std::optional<YamlMap> OptionalMap(const std::string& key) const;
  std::vector<YamlMap> MapList(const std::string& key) const;  // missing key: empty list
  // Keys of this mapping in document order (marks nothing as read).
  std::vector<std::string> Keys() const;

  // Throws InputError at `key` (its line, its full path) when `condition` is false.
  void Check(bool condition, const std::string& key, const std::string& message) const;
  [[noreturn]] void Fail(const std::string& key, const std::string& message) const;

  // 1-based line of `key`'s value (of the mapping itself when the key is absent).
  int Line(const std::string& key) const;
  const std::string& file() const;
  // Full dotted path of `key` inside the document.
  std::string KeyPath(const std::string& key) const;

 private:
  friend class YamlFile;
  YamlMap(std::shared_ptr<internal::YamlContext> context, int index);
  YAML::Node Value(const std::string& key) const;  // marks `key` as read
  std::shared_ptr<internal::YamlContext> context_;
  int index_ = 0;  // this mapping's entry in the context
};

}  // namespace sparksim
