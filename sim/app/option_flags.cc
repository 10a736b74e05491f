#include "option_flags.h"

#include <algorithm>

#include "sparksim/core/error.h"

namespace sparksim {

std::string FlagOf(const std::string& key, FlagRenames renames) {
  for (const auto& [from, to] : renames) {
    if (key == from) return std::string(to);
  }
  std::string flag = key.substr(key.rfind('.') == std::string::npos ? 0 : key.rfind('.') + 1);
  std::replace(flag.begin(), flag.end(), '_', '-');
  return "--" + flag;
}

void ThrowAsFlag(const OptionError& e, FlagRenames renames) {
  throw InputError("", 0, FlagOf(e.key(), renames), e.message());
}

}  // namespace sparksim
