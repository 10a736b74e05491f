// The journal of a dataset run (private to sparksim_dataset): what is complete, and the size
// and CRC-32 of each of its files, so that a resume and a merge trust only what they verify.
//
// Each shard appends to its own file, DIR/.sparksim/journal.I-of-N, one line per completed
// unit of completion (a pack, or one frame unpacked), written after every file of the unit is
// in place: the line is the unit's completion mark. A line carries its own CRC-32, so a line
// torn by a kill is ignored (its unit is made again). Line format:
//   U <first> <count> <n> (<path> <size> <crc32 hex>){n} <crc32 hex of the line before it>
#pragma once

#include <cstdint>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "sparksim/dataset/dataset.h"

namespace sparksim::internal {

struct JournalFile {
  std::string path;  // relative to the dataset directory
  std::uint64_t size = 0;
  std::uint32_t crc32 = 0;
};

struct JournalEntry {
  std::int64_t first = 0, count = 0;
  std::vector<JournalFile> files;
};

// DIR/.sparksim: the run's own records (journals, locks).
std::string RunStateDir(const std::string& out);
// The journal file of `shard`.
std::string JournalPath(const std::string& out, const Shard& shard);

class JournalWriter {
 public:
  JournalWriter(std::string out, const Shard& shard);  // appends to JournalPath
  ~JournalWriter();
  JournalWriter(const JournalWriter&) = delete;
  JournalWriter& operator=(const JournalWriter&) = delete;
  // Records frames [first, first + count) complete; `files` (relative to the directory) are
  // read back for their sizes and checksums. Thread-safe. OutputError when it cannot append.
  void Record(std::int64_t first, std::int64_t count, const std::vector<std::string>& files);

 private:
  std::string out_, path_;
  int fd_ = -1;
  std::mutex mutex_;
};

// Every journal of the directory, by the unit's first frame (a later record of a unit wins);
// lines that do not check are skipped.
std::map<std::int64_t, JournalEntry> ReadJournals(const std::string& out);

// Empty when every file of `entry` is there with its size and checksum; otherwise what is wrong
// with the first that is not ("images/train/000017.jpg: 81920 bytes, recorded 245760").
std::string VerifyEntry(const std::string& out, const JournalEntry& entry);

// The unit of frames [first, first + count) against the journal: nullopt when no record of it
// is there (never completed, or its line torn), "" when its files verify, else what is wrong.
std::optional<std::string> VerifyUnit(const std::string& out,
                                      const std::map<std::int64_t, JournalEntry>& journal,
                                      std::int64_t first, std::int64_t count);

// The CRC-32 (zlib's) of `bytes`.
std::uint32_t Crc32(std::string_view bytes);

}  // namespace sparksim::internal
