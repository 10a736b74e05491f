#include "sparksim/core/error.h"

#include <sstream>

namespace sparksim {
namespace {

std::string FormatInputError(const std::string& file, int line, const std::string& key,
                             const std::string& message) {
  std::ostringstream out;
  if (!file.empty()) {
    out << file;
    if (line > 0) out << ':' << line;
    out << ": ";
  }
  if (!key.empty()) out << "key '" << key << "': ";
  out << message;
  return out.str();
}

}  // namespace

InputError::InputError(std::string file, int line, std::string key, const std::string& message)
    : std::runtime_error(FormatInputError(file, line, key, message)),
      file_(std::move(file)),
      line_(line),
      key_(std::move(key)) {}

OutputError::OutputError(std::string path, const std::string& reason)
    : std::runtime_error("cannot write " + path + ": " + reason), path_(std::move(path)) {}

void CheckInput(bool condition, const std::string& file, int line, const std::string& key,
                const std::string& message) {
  if (!condition) throw InputError(file, line, key, message);
}

}  // namespace sparksim
