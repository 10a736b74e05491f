// The error of an options struct's Check(): a value out of range, with the option's key as
// data (the struct's field name, "edge_spp"), not inside the message. Each caller turns it into
// an error naming what its user wrote: a command-line flag (`--edge-spp`), or a YAML key at its
// line. Every library uses it, the detector's included, so it lives at the bottom of the
// layering.
#pragma once

#include <stdexcept>
#include <string>

namespace sparksim {

class OptionError : public std::invalid_argument {
 public:
  // what() is "<key>: <message>".
  OptionError(std::string key, std::string message)
      : std::invalid_argument(key + ": " + message),
        key_(std::move(key)),
        message_(std::move(message)) {}

  const std::string& key() const { return key_; }
  const std::string& message() const { return message_; }

 private:
  std::string key_;
  std::string message_;
};

}  // namespace sparksim
