// Atomic file output: every file the harness writes goes to a temporary name in the same
// directory and is renamed into place once complete, so a killed run never leaves a torn
// file behind.
#pragma once

#include <functional>
#include <span>
#include <string>
#include <string_view>

namespace sparksim {

// Calls `write(tmp_path)` to produce the file at a temporary path beside `path`, then renames
// it to `path`. On any exception the temporary file is removed and the exception rethrown.
void WriteFileAtomically(const std::string& path,
                         const std::function<void(const std::string& tmp_path)>& write);

// Writes `contents` to `path` atomically; the second form the concatenation of `pieces`
// (large files assembled from parts, without copying them into one string).
void WriteTextAtomically(const std::string& path, std::string_view contents);
void WriteTextAtomically(const std::string& path, std::span<const std::string_view> pieces);

// Reads a whole file; throws InputError naming the file when it cannot be read.
std::string ReadFile(const std::string& path);

}  // namespace sparksim
