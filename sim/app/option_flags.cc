#include "option_flags.h"

#include <algorithm>
#include <charconv>
#include <cstdint>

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

void AddQuietFlag(CLI::App& cmd, bool& quiet) {
  cmd.add_flag("--quiet,-q", quiet,
               "No progress line on stderr (default: redrawn in place on a terminal, else a line "
               "every 30 s or $SPARKSIM_PROGRESS_EVERY seconds; SPARKSIM_PROGRESS=off also "
               "silences it)");
}

CLI::Validator SeedValidator() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        std::uint64_t value = 0;
        const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
        if (text.empty() || ec != std::errc() || end != text.data() + text.size()) {
          return "a seed is a whole number in 0..18446744073709551615, got '" + text + "'";
        }
        return "";
      },
      "SEED");
}

}  // namespace sparksim
