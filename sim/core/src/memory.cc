#include "sparksim/core/memory.h"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

namespace sparksim {
namespace {

// The first number on the line of /proc/meminfo that starts with `key`, in bytes.
std::optional<std::uint64_t> MeminfoBytes(const std::string& key) {
  std::ifstream in("/proc/meminfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(key, 0) != 0) continue;
    std::istringstream fields(line.substr(key.size()));
    std::uint64_t kib = 0;
    if (fields >> kib) return kib * 1024;
  }
  return std::nullopt;
}

// A cgroup v2 file holding one number ("max": no limit).
std::optional<std::uint64_t> CgroupNumber(const std::string& path) {
  std::ifstream in(path);
  std::uint64_t value = 0;
  if (in >> value) return value;
  return std::nullopt;
}

// The process's cgroup v2 directory, from /proc/self/cgroup ("0::/path").
std::string CgroupDir() {
  std::ifstream in("/proc/self/cgroup");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("0::", 0) == 0) return "/sys/fs/cgroup" + line.substr(3);
  }
  return "";
}

}  // namespace

std::optional<std::uint64_t> AvailableMemoryBytes() {
  std::optional<std::uint64_t> available = MeminfoBytes("MemAvailable:");
  const std::string dir = CgroupDir();
  if (!dir.empty()) {
    const std::optional<std::uint64_t> max = CgroupNumber(dir + "/memory.max");
    const std::optional<std::uint64_t> current = CgroupNumber(dir + "/memory.current");
    if (max && current) {
      const std::uint64_t left = *max > *current ? *max - *current : 0;
      available = available ? std::min(*available, left) : left;
    }
  }
  return available;
}

std::string ByteSizeText(std::uint64_t bytes) {
  const char* units[] = {"B", "kB", "MB", "GB", "TB"};
  double value = static_cast<double>(bytes);
  int unit = 0;
  while (value >= 1000.0 && unit < 4) {
    value /= 1000.0;
    ++unit;
  }
  char buf[32];
  std::snprintf(buf, sizeof buf, value < 10.0 && unit > 0 ? "%.1f %s" : "%.0f %s", value,
                units[unit]);
  return buf;
}

}  // namespace sparksim
