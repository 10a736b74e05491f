// Options structs report bad values as OptionError with the field's name; a command reports
// them with the flag its user typed. Also the flags several commands share.
#pragma once

#include <CLI/CLI.hpp>

#include <span>
#include <string>
#include <string_view>
#include <utility>

#include "sparksim/geometry/option_error.h"

namespace sparksim {

// The flag of option `key`: the flag `renames` gives for it, else "--" and the key's last
// part (after a '.') with '-' for '_' ("render.edge_spp" -> "--edge-spp").
using FlagRename = std::pair<std::string_view, std::string_view>;
using FlagRenames = std::span<const FlagRename>;
std::string FlagOf(const std::string& key, FlagRenames renames = {});

// A seed flag's check: a whole number in 0 .. 2^64 - 1 written in decimal digits (a parser of
// unsigned numbers would turn "-1" into 2^64 - 1 without a word).
CLI::Validator SeedValidator();

// The error as an InputError (exit code 2) naming the flag.
[[noreturn]] void ThrowAsFlag(const OptionError& e, FlagRenames renames = {});

// --quiet of the commands that report progress on stderr (sparksim/core/progress.h): no
// progress line; their closing summary and their messages stay.
void AddQuietFlag(CLI::App& cmd, bool& quiet);

}  // namespace sparksim
