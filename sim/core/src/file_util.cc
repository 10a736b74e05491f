#include "sparksim/core/file_util.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/uio.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <algorithm>
#include <filesystem>
#include <stdexcept>

#include "sparksim/core/error.h"

namespace sparksim {

AtomicFile::AtomicFile(std::string path) : path_(std::move(path)) {
  namespace fs = std::filesystem;
  const fs::path target(path_);
  tmp_ = (target.parent_path() /
          (".tmp." + std::to_string(::getpid()) + "." + target.filename().string()))
             .string();
  fd_ = ::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0 && errno == ENOENT && target.has_parent_path()) {
    std::error_code ec;
    fs::create_directories(target.parent_path(), ec);
    if (ec) {
      tmp_.clear();
      throw OutputError(path_, ec.message());
    }
    fd_ = ::open(tmp_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  }
  if (fd_ < 0) {
    const int err = errno;
    tmp_.clear();
    throw OutputError(path_, std::strerror(err));
  }
}

AtomicFile::~AtomicFile() {
  if (fd_ >= 0) ::close(fd_);
  if (!tmp_.empty()) ::unlink(tmp_.c_str());
}

void AtomicFile::Append(std::string_view text) {
  Append(std::span<const std::string_view>(&text, 1));
}

void AtomicFile::Append(std::span<const std::string_view> pieces) {
  if (fd_ < 0) throw std::logic_error("AtomicFile: " + path_ + " appended after Commit");
  constexpr std::size_t kBatch = 512;  // below every system's IOV_MAX (1024 on Linux)
  iovec iov[kBatch];
  std::size_t next = 0;  // the first piece not yet in a batch
  while (next < pieces.size()) {
    std::size_t n = 0;
    for (; n < kBatch && next + n < pieces.size(); ++n) {
      iov[n].iov_base = const_cast<char*>(pieces[next + n].data());
      iov[n].iov_len = pieces[next + n].size();
    }
    next += n;
    // A short write leaves the batch part-written: go on from where it stopped.
    iovec* first = iov;
    while (n > 0) {
      const ssize_t written = ::writev(fd_, first, static_cast<int>(n));
      if (written < 0 && errno == EINTR) continue;
      if (written < 0) {
        const int err = errno;
        throw OutputError(path_, std::strerror(err));
      }
      std::size_t left = static_cast<std::size_t>(written);
      while (n > 0 && left >= first->iov_len) {
        left -= first->iov_len;
        ++first;
        --n;
      }
      if (n > 0 && written == 0) throw OutputError(path_, "no progress");
      if (n > 0) {
        first->iov_base = static_cast<char*>(first->iov_base) + left;
        first->iov_len -= left;
      }
    }
  }
}

void AtomicFile::Commit() {
  if (fd_ < 0) throw std::logic_error("AtomicFile: " + path_ + " committed twice");
  const int closed = ::close(fd_);
  fd_ = -1;
  if (closed != 0 || ::rename(tmp_.c_str(), path_.c_str()) != 0) {
    const int err = errno;
    throw OutputError(path_, std::strerror(err));
  }
  tmp_.clear();
}

void WriteTextAtomically(const std::string& path, std::span<const std::string_view> pieces) {
  AtomicFile file(path);
  file.Append(pieces);
  file.Commit();
}

void WriteTextAtomically(const std::string& path, std::string_view contents) {
  WriteTextAtomically(path, std::span<const std::string_view>(&contents, 1));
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

std::string ResolveRelativeTo(const std::string& referring_file, const std::string& path) {
  const std::filesystem::path p(path);
  if (p.is_absolute() || referring_file.empty()) return path;
  return (std::filesystem::path(referring_file).parent_path() / p).lexically_normal().string();
}

}  // namespace sparksim
