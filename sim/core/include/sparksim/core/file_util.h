// Atomic file output: every file the harness writes goes to a temporary name in the same
// directory and is renamed into place once complete, so a killed run never leaves a torn
// file behind.
#pragma once

#include <span>
#include <string>
#include <string_view>

namespace sparksim {

// Writes `contents` to `path` atomically; the second form the concatenation of `pieces`
// (large files assembled from parts, without copying them into one string).
void WriteTextAtomically(const std::string& path, std::span<const std::string_view> pieces);
void WriteTextAtomically(const std::string& path, std::string_view contents);

// A file written atomically in pieces (large files, streamed as they are made): Append writes
// to the temporary file, Commit renames it into place. Destroyed uncommitted (an exception, a
// failed write), it removes the temporary file. Errors throw OutputError naming the file. Plain
// POSIX calls: the hot path of dataset generation.
class AtomicFile {
 public:
  // Opens the temporary file beside `path`, creating the parent directory when it is missing.
  explicit AtomicFile(std::string path);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  void Append(std::string_view text);
  // The pieces one after the other, gathered into few system calls (writev).
  void Append(std::span<const std::string_view> pieces);
  void Commit();

 private:
  std::string path_, tmp_;
  int fd_ = -1;
};

// Reads a whole file; throws InputError naming the file when it cannot be read.
std::string ReadFile(const std::string& path);

// `path` resolved against the directory of `referring_file`; absolute paths are unchanged.
std::string ResolveRelativeTo(const std::string& referring_file, const std::string& path);

}  // namespace sparksim
