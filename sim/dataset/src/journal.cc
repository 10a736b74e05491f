#include "journal.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>
#include <zlib.h>

#include <cerrno>
#include <charconv>
#include <cstring>
#include <filesystem>
#include <sstream>

#include "sparksim/core/error.h"
#include "sparksim/core/file_util.h"
#include "sparksim/core/hex.h"

namespace sparksim::internal {
namespace {

namespace fs = std::filesystem;

template <typename T>
bool ParseNumber(std::string_view s, T& value, int base = 10) {
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), value, base);
  return ec == std::errc() && end == s.data() + s.size();
}

std::vector<std::string_view> Tokens(std::string_view line) {
  std::vector<std::string_view> tokens;
  std::size_t i = 0;
  while (i < line.size()) {
    const std::size_t j = std::min(line.find(' ', i), line.size());
    tokens.push_back(line.substr(i, j - i));
    i = j + 1;
  }
  return tokens;
}

// A journal line without its newline -> the entry; false when it does not check.
bool ParseLine(std::string_view line, JournalEntry& entry) {
  const std::size_t last = line.rfind(' ');
  if (last == std::string_view::npos) return false;
  std::uint32_t crc = 0;
  if (!ParseNumber(line.substr(last + 1), crc, 16) || Crc32(line.substr(0, last)) != crc) {
    return false;
  }
  const std::vector<std::string_view> t = Tokens(line.substr(0, last));
  std::size_t n = 0;
  if (t.size() < 4 || t[0] != "U" || !ParseNumber(t[1], entry.first) ||
      !ParseNumber(t[2], entry.count) || !ParseNumber(t[3], n) || t.size() != 4 + 3 * n) {
    return false;
  }
  entry.files.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    JournalFile& f = entry.files[i];
    f.path = std::string(t[4 + 3 * i]);
    if (!ParseNumber(t[5 + 3 * i], f.size) || !ParseNumber(t[6 + 3 * i], f.crc32, 16)) return false;
  }
  return true;
}

}  // namespace

std::uint32_t Crc32(std::string_view bytes) {
  return static_cast<std::uint32_t>(
      crc32_z(crc32_z(0L, Z_NULL, 0), reinterpret_cast<const Bytef*>(bytes.data()), bytes.size()));
}

std::string RunStateDir(const std::string& out) { return (fs::path(out) / ".sparksim").string(); }

std::string JournalPath(const std::string& out, const Shard& shard) {
  return (fs::path(RunStateDir(out)) /
          ("journal." + std::to_string(shard.index) + "-of-" + std::to_string(shard.count)))
      .string();
}

JournalWriter::JournalWriter(std::string out, const Shard& shard)
    : out_(std::move(out)), path_(JournalPath(out_, shard)) {
  std::error_code ec;
  fs::create_directories(RunStateDir(out_), ec);
  if (ec) throw OutputError(RunStateDir(out_), ec.message());
  fd_ = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    const int err = errno;
    throw OutputError(path_, std::strerror(err));
  }
}

JournalWriter::~JournalWriter() {
  if (fd_ >= 0) ::close(fd_);
}

void JournalWriter::Record(std::int64_t first, std::int64_t count,
                           const std::vector<std::string>& files) {
  std::string line = "U " + std::to_string(first) + " " + std::to_string(count) + " " +
                     std::to_string(files.size());
  for (const std::string& file : files) {
    const std::string bytes = ReadFile((fs::path(out_) / file).string());
    line.append(" ").append(file).append(" ").append(std::to_string(bytes.size()));
    line.append(" ").append(Hex(Crc32(bytes), 8));
  }
  const std::string line_crc = Hex(Crc32(line), 8);
  line.append(" ").append(line_crc).append("\n");
  const std::lock_guard<std::mutex> lock(mutex_);
  std::size_t done = 0;
  while (done < line.size()) {
    const ssize_t n = ::write(fd_, line.data() + done, line.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int err = errno;
      throw OutputError(path_, n < 0 ? std::strerror(err) : "no progress");
    }
    done += static_cast<std::size_t>(n);
  }
}

std::map<std::int64_t, JournalEntry> ReadJournals(const std::string& out) {
  std::map<std::int64_t, JournalEntry> entries;
  const fs::path dir = RunStateDir(out);
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return entries;
  std::vector<fs::path> journals;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().filename().string().rfind("journal.", 0) == 0) journals.push_back(e.path());
  }
  std::sort(journals.begin(), journals.end());
  for (const fs::path& path : journals) {
    const std::string text = ReadFile(path.string());
    std::size_t i = 0;
    while (i < text.size()) {
      const std::size_t j = text.find('\n', i);
      if (j == std::string::npos) break;  // a torn last line
      JournalEntry entry;
      if (ParseLine(std::string_view(text).substr(i, j - i), entry)) {
        entries[entry.first] = std::move(entry);
      }
      i = j + 1;
    }
  }
  return entries;
}

std::string VerifyEntry(const std::string& out, const JournalEntry& entry) {
  for (const JournalFile& f : entry.files) {
    const std::string path = (fs::path(out) / f.path).string();
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0) return f.path + ": missing";
    if (static_cast<std::uint64_t>(st.st_size) != f.size) {
      return f.path + ": " + std::to_string(st.st_size) + " bytes, recorded " +
             std::to_string(f.size);
    }
    if (Crc32(ReadFile(path)) != f.crc32) return f.path + ": its checksum differs from the record";
  }
  return "";
}

std::optional<std::string> VerifyUnit(const std::string& out,
                                      const std::map<std::int64_t, JournalEntry>& journal,
                                      std::int64_t first, std::int64_t count) {
  const auto it = journal.find(first);
  if (it == journal.end() || it->second.count != count) return std::nullopt;
  return VerifyEntry(out, it->second);
}

}  // namespace sparksim::internal
