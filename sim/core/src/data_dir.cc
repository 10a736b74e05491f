#include "sparksim/core/data_dir.h"

#include <dlfcn.h>
#include <link.h>

#include <cstdlib>
#include <filesystem>
#include <system_error>
#include <vector>

namespace sparksim {
namespace {

namespace fs = std::filesystem;

// The file the running code was loaded from.
struct CodeFile {
  fs::path path;               // empty when it cannot be told
  bool shared_object = false;  // the Python module, else the executable
};

CodeFile ThisCode() {
  // The main program's link map has an empty name, a shared object's its path.
  Dl_info info;
  link_map* map = nullptr;
  std::error_code ec;
  if (dladdr1(reinterpret_cast<void*>(&ThisCode), &info, reinterpret_cast<void**>(&map),
              RTLD_DL_LINKMAP) != 0 &&
      map != nullptr && map->l_name != nullptr && map->l_name[0] != '\0') {
    return {fs::weakly_canonical(map->l_name, ec), true};
  }
  return {fs::read_symlink("/proc/self/exe", ec), false};
}

// Data directories 2 and 3 of FindData, found once.
std::vector<fs::path> DirsBesideCode() {
  const CodeFile code = ThisCode();
  if (code.path.empty()) return {};
  const fs::path dir = code.path.parent_path();
  std::vector<fs::path> dirs;
  std::error_code ec;
  const fs::path installed =
      (dir / (code.shared_object ? SPARKSIM_DATA_FROM_PYTHON_DIR : SPARKSIM_DATA_FROM_BIN_DIR))
          .lexically_normal();
  if (fs::is_directory(installed, ec)) dirs.push_back(installed);
  if (fs::exists(dir.parent_path() / "CMakeCache.txt", ec)) {
    dirs.push_back(dir.parent_path().parent_path());
  }
  return dirs;
}

}  // namespace

std::string FindData(const std::string& path) {
  std::error_code ec;
  const fs::path p(path);
  if (path.empty() || p.is_absolute() || fs::exists(p, ec)) return path;
  static const std::vector<fs::path> beside_code = DirsBesideCode();
  std::vector<fs::path> dirs;
  if (const char* env = std::getenv("SPARKSIM_DATA_DIR"); env != nullptr && *env != '\0') {
    dirs.emplace_back(env);
  }
  dirs.insert(dirs.end(), beside_code.begin(), beside_code.end());
  for (const fs::path& dir : dirs) {
    const fs::path candidate = dir / p;
    if (fs::exists(candidate, ec)) return candidate.string();
  }
  return path;
}

}  // namespace sparksim
