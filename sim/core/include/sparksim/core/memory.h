// How much memory this process may still take: for checks made before a large allocation
// (a render's buffers), so that an input that cannot fit fails at once with a message naming
// the key, not after minutes in std::bad_alloc or the kernel's OOM killer.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

namespace sparksim {

// The memory available to this process, bytes: the kernel's MemAvailable (/proc/meminfo), or
// less where the process's cgroup (v2: memory.max minus memory.current) allows less. nullopt
// where neither can be read (not Linux).
std::optional<std::uint64_t> AvailableMemoryBytes();

// "3.4 GB", "120 MB", "512 kB" (powers of 1000, two significant digits at least).
std::string ByteSizeText(std::uint64_t bytes);

}  // namespace sparksim
