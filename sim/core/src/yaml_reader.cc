#include "sparksim/core/yaml_reader.h"

#include <cmath>
#include <filesystem>
#include <numbers>
#include <set>
#include <string>
#include <unordered_map>

namespace sparksim {
namespace internal {

struct YamlMapEntry {
  YAML::Node node;
  std::string path;  // "" for the root, "a.b[2]" below
  std::set<std::string> read;
};

struct YamlContext {
  std::string file;
  std::vector<YamlMapEntry> maps;

  int Add(YAML::Node node, std::string path) {
    maps.push_back({std::move(node), std::move(path), {}});
    return static_cast<int>(maps.size()) - 1;
  }
};

}  // namespace internal

namespace {

std::string JoinPath(const std::string& prefix, const std::string& key) {
  return prefix.empty() ? key : prefix + "." + key;
}

int LineOf(const YAML::Node& node) { return node.Mark().line >= 0 ? node.Mark().line + 1 : 0; }

template <typename T>
const char* TypeName() {
  if constexpr (std::is_same_v<T, bool>) return "a boolean";
  if constexpr (std::is_same_v<T, int>) return "an integer";
  if constexpr (std::is_same_v<T, double>) return "a number";
  if constexpr (std::is_same_v<T, std::string>) return "a string";
  if constexpr (std::is_same_v<T, std::vector<double>>) return "a list of numbers";
  if constexpr (std::is_same_v<T, std::vector<int>>) return "a list of integers";
  if constexpr (std::is_same_v<T, std::vector<std::string>>) return "a list of strings";
  return "a value of another type";
}

template <typename T>
bool IsFinite(const T& v) {
  if constexpr (std::is_same_v<T, double>) return std::isfinite(v);
  if constexpr (std::is_same_v<T, std::vector<double>>) {
    for (double x : v)
      if (!std::isfinite(x)) return false;
  }
  return true;
}

}  // namespace

YamlFile::YamlFile(std::shared_ptr<internal::YamlContext> context) : context_(std::move(context)) {}

namespace {

// Keys that are not plain names (a list or a mapping as a key, `? [a, b]: 1`, or none), and
// duplicate keys in any mapping of the document: yaml-cpp keeps both and a lookup takes one,
// so a repeated key would silently override the other.
// Nesting is bounded: an alias inside the node it names (`a: &x {b: *x}`) makes the document
// a cycle, which no walk over it would leave.
constexpr int kMaxYamlDepth = 64;

void CheckNoDuplicateKeys(const YAML::Node& node, const std::string& file,
                          const std::string& path, int depth = 0) {
  if (depth > kMaxYamlDepth) {
    throw InputError(file, LineOf(node), path,
                     "nested more than " + std::to_string(kMaxYamlDepth) +
                         " levels deep (or an alias used inside the node it names)");
  }
  if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i) {
      CheckNoDuplicateKeys(node[i], file, path + "[" + std::to_string(i) + "]", depth + 1);
    }
    return;
  }
  if (!node.IsMap()) return;
  std::unordered_map<std::string, int> seen;  // key -> line
  for (const auto& kv : node) {
    const int line = kv.first.Mark().line + 1;
    if (!kv.first.IsScalar()) {
      throw InputError(file, line, path,
                       "a key must be a plain name, not a list, a mapping or nothing");
    }
    const std::string key = kv.first.Scalar();
    const auto [it, inserted] = seen.emplace(key, line);
    if (!inserted) {
      throw InputError(
          file, line, JoinPath(path, key),
          "appears twice in one mapping (first at line " + std::to_string(it->second) + ")");
    }
    CheckNoDuplicateKeys(kv.second, file, JoinPath(path, key), depth + 1);
  }
}

}  // namespace

YamlFile YamlFile::Load(const std::string& path) {
  auto context = std::make_shared<internal::YamlContext>();
  context->file = path;
  // yaml-cpp holds a document as a tree of nodes, about a hundred times the text's size: the
  // largest configuration sparksim ships is 10 KB.
  constexpr std::uintmax_t kMaxYamlBytes = 4u << 20;
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (!ec && size > kMaxYamlBytes) {
    throw InputError(path, 0, "",
                     "a YAML file of " + std::to_string(size >> 20) + " MB: at most " +
                         std::to_string(kMaxYamlBytes >> 20) + " MB");
  }
  if (std::filesystem::is_directory(path, ec)) {
    throw InputError(path, 0, "", "is a directory, not a YAML file");
  }
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw InputError(path, 0, "", "cannot open file");
  } catch (const YAML::Exception& e) {
    throw InputError(path, e.mark.line + 1, "", "YAML syntax error: " + e.msg);
  } catch (const std::ios_base::failure& e) {  // a device or another unreadable file
    throw InputError(path, 0, "", std::string("cannot read file: ") + e.what());
  }
  CheckNoDuplicateKeys(root, path, "");
  context->Add(root, "");
  return YamlFile(context);
}

YamlFile YamlFile::FromString(const std::string& text, const std::string& name) {
  auto context = std::make_shared<internal::YamlContext>();
  context->file = name;
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw InputError(name, e.mark.line + 1, "", "YAML syntax error: " + e.msg);
  }
  CheckNoDuplicateKeys(root, name, "");
  context->Add(root, "");
  return YamlFile(context);
}

YamlMap YamlFile::Root() {
  const YAML::Node& root = context_->maps[0].node;
  if (root && !root.IsNull() && !root.IsMap()) {
    throw InputError(context_->file, LineOf(root), "", "expected a mapping at the top level");
  }
  return YamlMap(context_, 0);
}

const std::string& YamlFile::path() const { return context_->file; }

void YamlFile::Finish() const {
  // Report the earliest unread key in the document, so the message is stable.
  int best_line = 0;
  std::string best_key;
  for (const auto& map : context_->maps) {
    if (!map.node.IsMap()) continue;
    for (const auto& kv : map.node) {
      const std::string key = kv.first.as<std::string>();
      if (map.read.count(key)) continue;
      const int line = LineOf(kv.first);
      if (best_key.empty() || line < best_line) {
        best_line = line;
        best_key = JoinPath(map.path, key);
      }
    }
  }
  if (!best_key.empty()) {
    throw InputError(context_->file, best_line, best_key, "unknown key (never used)");
  }
}

YamlMap::YamlMap(std::shared_ptr<internal::YamlContext> context, int index)
    : context_(std::move(context)), index_(index) {}

bool YamlMap::Has(const std::string& key) const {
  const YAML::Node& node = context_->maps[index_].node;
  if (!node.IsMap()) return false;
  const YAML::Node value = node[key];  // const access: never inserts
  return value && !value.IsNull();
}

bool YamlMap::IsMap(const std::string& key) const {
  const YAML::Node& node = context_->maps[index_].node;
  if (!node.IsMap()) return false;
  const YAML::Node value = node[key];
  return value && value.IsMap();
}

YAML::Node YamlMap::Value(const std::string& key) const {
  auto& entry = context_->maps[index_];
  entry.read.insert(key);
  const YAML::Node& node = entry.node;
  if (!node.IsMap()) return YAML::Node();
  return node[key];  // const access: never inserts
}

template <typename T>
std::optional<T> YamlMap::GetOptional(const std::string& key) const {
  const YAML::Node value = Value(key);
  if (!value || value.IsNull()) return std::nullopt;
  T out;
  try {
    out = value.as<T>();
  } catch (const YAML::Exception&) {
    Fail(key, std::string("expected ") + TypeName<T>());
  }
  if (!IsFinite(out)) Fail(key, "value must be finite");
  return out;
}

template <typename T>
T YamlMap::Get(const std::string& key, const T& default_value) const {
  return GetOptional<T>(key).value_or(default_value);
}

template <typename T>
T YamlMap::Require(const std::string& key) const {
  std::optional<T> value = GetOptional<T>(key);
  if (!value) Fail(key, "required key is missing");
  return *value;
}

#define SPARKSIM_INSTANTIATE(T)                                                \
  template std::optional<T> YamlMap::GetOptional<T>(const std::string&) const; \
  template T YamlMap::Get<T>(const std::string&, const T&) const;              \
  template T YamlMap::Require<T>(const std::string&) const;
SPARKSIM_INSTANTIATE(bool)
SPARKSIM_INSTANTIATE(int)
SPARKSIM_INSTANTIATE(double)
SPARKSIM_INSTANTIATE(std::string)
SPARKSIM_INSTANTIATE(std::vector<double>)
SPARKSIM_INSTANTIATE(std::vector<int>)
SPARKSIM_INSTANTIATE(std::vector<std::string>)
#undef SPARKSIM_INSTANTIATE

double YamlMap::GetAngleDeg(const std::string& key, double default_deg) const {
  return Get<double>(key, default_deg) * std::numbers::pi / 180.0;
}

YamlMap YamlMap::Map(const std::string& key) const {
  std::optional<YamlMap> map = OptionalMap(key);
  if (!map) Fail(key, "required mapping is missing");
  return *map;
}

std::optional<YamlMap> YamlMap::OptionalMap(const std::string& key) const {
  const YAML::Node value = Value(key);
  if (!value || value.IsNull()) return std::nullopt;
  if (!value.IsMap()) Fail(key, "expected a mapping");
  const std::string path = KeyPath(key);
  const int index = context_->Add(value, path);
  return YamlMap(context_, index);
}

std::vector<YamlMap> YamlMap::MapList(const std::string& key) const {
  const YAML::Node value = Value(key);
  std::vector<YamlMap> out;
  if (!value || value.IsNull()) return out;
  if (!value.IsSequence()) Fail(key, "expected a list of mappings");
  const std::string path = KeyPath(key);
  for (std::size_t i = 0; i < value.size(); ++i) {
    const YAML::Node item = value[i];
    const std::string item_path = path + "[" + std::to_string(i) + "]";
    if (!item.IsMap()) {
      throw InputError(context_->file, LineOf(item), item_path, "expected a mapping");
    }
    out.push_back(YamlMap(context_, context_->Add(item, item_path)));
  }
  return out;
}

std::vector<std::string> YamlMap::Keys() const {
  std::vector<std::string> keys;
  const YAML::Node& node = context_->maps[index_].node;
  if (!node.IsMap()) return keys;
  for (const auto& kv : node) keys.push_back(kv.first.as<std::string>());
  return keys;
}

void YamlMap::Check(bool condition, const std::string& key, const std::string& message) const {
  if (!condition) Fail(key, message);
}

void YamlMap::Fail(const std::string& key, const std::string& message) const {
  throw InputError(context_->file, Line(key), KeyPath(key), message);
}

int YamlMap::Line(const std::string& key) const {
  const YAML::Node& node = context_->maps[index_].node;
  if (node.IsMap()) {
    for (const auto& kv : node) {
      if (kv.first.as<std::string>() == key) return LineOf(kv.first);
    }
  }
  return LineOf(node);
}

const std::string& YamlMap::file() const { return context_->file; }

std::string YamlMap::KeyPath(const std::string& key) const {
  return JoinPath(context_->maps[index_].path, key);
}

}  // namespace sparksim
