// Errors that reach the user. InputError is bad input (exit code 2): it carries the file,
// the line (1-based, 0 when unknown) and the key, so the message can point at the culprit.
// OutputError is an output that cannot be written (a full disk, a read-only file system, a
// path that is not a directory): also exit code 2, naming the path.
#pragma once

#include <stdexcept>
#include <string>

namespace sparksim {

class InputError : public std::runtime_error {
 public:
  // `file` may be empty (e.g. a command-line value); `line` is 1-based, 0 when unknown;
  // `key` names the YAML/JSON key or command-line option, empty when not applicable.
  InputError(std::string file, int line, std::string key, const std::string& message);

  const std::string& file() const { return file_; }
  int line() const { return line_; }
  const std::string& key() const { return key_; }

 private:
  std::string file_;
  int line_ = 0;
  std::string key_;
};

class OutputError : public std::runtime_error {
 public:
  // "cannot write PATH: REASON".
  OutputError(std::string path, const std::string& reason);
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

// Throws InputError when `condition` is false. For validating user input, not for
// programming errors.
void CheckInput(bool condition, const std::string& file, int line, const std::string& key,
                const std::string& message);

}  // namespace sparksim
