// Advisory file locks (flock) between sparksim processes writing one output: held while the
// object lives and released by the kernel when the process ends, so a killed run never leaves a
// stale lock behind.
#pragma once

#include <string>

namespace sparksim {

class FileLock {
 public:
  enum class Mode { kShared, kExclusive };
  FileLock() = default;
  ~FileLock();
  FileLock(FileLock&& other) noexcept;
  FileLock& operator=(FileLock&& other) noexcept;
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;

  // Takes the lock on `path` (created when missing) without waiting: false when another
  // process holds it in a conflicting mode. OutputError when the file cannot be opened.
  bool TryLock(const std::string& path, Mode mode);
  void Unlock();
  bool locked() const { return fd_ >= 0; }

 private:
  int fd_ = -1;
};

}  // namespace sparksim
