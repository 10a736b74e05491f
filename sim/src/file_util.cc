#include "sparksim/file_util.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <algorithm>
#include <filesystem>

#include "sparksim/error.h"

namespace sparksim {

void WriteFileAtomically(const std::string& path,
                         const std::function<void(const std::string& tmp_path)>& write) {
  namespace fs = std::filesystem;
  const fs::path target(path);
  if (target.has_parent_path()) fs::create_directories(target.parent_path());
  // The temporary keeps the extension, so writers that choose a format by extension work.
  const fs::path tmp = target.parent_path() /
                       (".tmp." + std::to_string(::getpid()) + "." + target.filename().string());
  try {
    write(tmp.string());
    fs::rename(tmp, target);
  } catch (...) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw;
  }
}

void WriteTextAtomically(const std::string& path, std::string_view contents) {
  WriteTextAtomically(path, std::span<const std::string_view>(&contents, 1));
}

void WriteTextAtomically(const std::string& path, std::span<const std::string_view> pieces) {
  // The hot path of dataset generation (several small files per frame): plain POSIX calls,
  // and the parent directory is created only when it is missing.
  namespace fs = std::filesystem;
  const fs::path target(path);
  const fs::path tmp = target.parent_path() /
                       (".tmp." + std::to_string(::getpid()) + "." + target.filename().string());
  int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0 && errno == ENOENT && target.has_parent_path()) {
    fs::create_directories(target.parent_path());
    fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  }
  if (fd < 0) {
    throw std::runtime_error("cannot write " + tmp.string() + ": " + std::strerror(errno));
  }
  for (const std::string_view contents : pieces) {
    const char* data = contents.data();
    std::size_t left = contents.size();
    while (left > 0) {
      const ssize_t n = ::write(fd, data, left);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        const int err = errno;
        ::close(fd);
        ::unlink(tmp.c_str());
        throw std::runtime_error("cannot write " + tmp.string() + ": " + std::strerror(err));
      }
      data += n;
      left -= static_cast<std::size_t>(n);
    }
  }
  if (::close(fd) != 0 || ::rename(tmp.c_str(), target.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw std::runtime_error("cannot write " + path + ": " + std::strerror(err));
  }
}

std::string ReadFile(const std::string& path) {
  // One read into a string of the file's size (labels packs are megabytes; a stream copies
  // them twice).
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw InputError(path, 0, "", "cannot open file");
  struct stat st {};
  std::string text;
  if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode))
    text.resize(static_cast<std::size_t>(st.st_size));
  std::size_t size = 0;
  char more[4096];  // past the expected size (a growing file, or no size known)
  for (;;) {
    const bool full = size == text.size();
    const ssize_t n =
        full ? ::read(fd, more, sizeof(more)) : ::read(fd, text.data() + size, text.size() - size);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int err = errno;
      ::close(fd);
      throw InputError(path, 0, "", std::string("cannot read file: ") + std::strerror(err));
    }
    if (n == 0) break;
    if (full) text.append(more, static_cast<std::size_t>(n));
    size += static_cast<std::size_t>(n);
  }
  ::close(fd);
  text.resize(size);
  return text;
}

}  // namespace sparksim
