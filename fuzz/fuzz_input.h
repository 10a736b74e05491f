// What every fuzz target shares: the input as text, a file for the parsers that read paths,
// and the errors a parser may throw on bad input. Anything else escaping a parser (another
// exception, a crash, a sanitizer report) is a finding.
#pragma once

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include "sparksim/core/error.h"
#include "sparksim/geometry/option_error.h"

namespace sparksim::fuzz {

inline std::string Text(const std::uint8_t* data, std::size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

// `text` in a file of this process named `name`, in a directory that stands in for scenarios/:
// beside it, scenes/ and assets/ link to the repository's, so relative paths resolve (in
// /dev/shm when it exists).
inline std::string AsFile(const std::string& text, const std::string& name) {
  namespace fs = std::filesystem;
  static const fs::path dir = [] {
    const fs::path base = fs::exists("/dev/shm") ? "/dev/shm" : fs::temp_directory_path();
    const fs::path root = base / ("sparksim_fuzz." + std::to_string(::getpid()));
    fs::create_directories(root / "scenarios");
    for (const char* linked : {"scenes", "assets"}) {
      std::error_code ec;
      fs::create_directory_symlink(fs::path(SPARKSIM_SOURCE_DIR) / linked, root / linked, ec);
    }
    return root / "scenarios";
  }();
  const std::string path = (dir / name).string();
  std::ofstream(path, std::ios::binary) << text;
  return path;
}

// Runs `parse`; the documented errors of bad input are fine, everything else escapes.
template <typename F>
void Expect(F&& parse) {
  try {
    parse();
  } catch (const InputError&) {
  } catch (const OptionError&) {
  } catch (const std::invalid_argument&) {  // the documented error of the text parsers
  }
}

// The repository's root (scenes, cameras) for inputs that name other files.
inline std::string SourceDir() { return SPARKSIM_SOURCE_DIR; }

}  // namespace sparksim::fuzz
