#include "sparksim/core/file_util.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "sparksim/core/error.h"
#include "sparksim/core/hex.h"
#include "sparksim/core/memory.h"
#include "sparksim/core/json_writer.h"

namespace sparksim {
namespace {

namespace fs = std::filesystem;

class AtomicFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("sparksim_atomic_file." + std::to_string(::getpid()) + "." +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::vector<std::string> Entries() const {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir_)) names.push_back(e.path().filename());
    return names;
  }
  fs::path dir_;
};

TEST_F(AtomicFileTest, PiecesAppearOnlyOnCommit) {
  const std::string path = (dir_ / "a.json").string();
  AtomicFile file(path);
  file.Append("{\"a\":");
  file.Append("");
  file.Append("1}");
  EXPECT_FALSE(fs::exists(path));
  ASSERT_EQ(Entries().size(), 1u);  // the temporary file, beside the target
  EXPECT_EQ(Entries()[0].rfind(".tmp.", 0), 0u);
  file.Commit();
  EXPECT_EQ(ReadFile(path), "{\"a\":1}");
  EXPECT_EQ(Entries(), std::vector<std::string>{"a.json"});
  EXPECT_THROW(file.Commit(), std::logic_error);
  EXPECT_THROW(file.Append("x"), std::logic_error);
  EXPECT_EQ(ReadFile(path), "{\"a\":1}");
}

// Many pieces (more than one writev batch), empty ones among them, and a long one.
TEST_F(AtomicFileTest, ManyPiecesAreWrittenInOrder) {
  std::vector<std::string> texts;
  std::string expected;
  for (int i = 0; i < 1500; ++i) {
    texts.push_back(i % 7 == 0 ? "" : std::to_string(i) + (i % 2 ? "," : "\n"));
    if (i == 700) texts.back() = std::string(3 << 20, 'x');
    expected += texts.back();
  }
  const std::vector<std::string_view> views(texts.begin(), texts.end());
  const std::string path = (dir_ / "many.txt").string();
  WriteTextAtomically(path, views);
  EXPECT_EQ(ReadFile(path), expected);
}

TEST_F(AtomicFileTest, AbandonedFileLeavesTheOldOneAndNoTemporary) {
  const std::string path = (dir_ / "b.txt").string();
  WriteTextAtomically(path, "old");
  {
    AtomicFile file(path);
    file.Append("half of the new");
  }  // destroyed uncommitted: an exception on the way
  EXPECT_EQ(ReadFile(path), "old");
  EXPECT_EQ(Entries(), std::vector<std::string>{"b.txt"});
}

TEST_F(AtomicFileTest, CreatesTheDirectoryAndNamesTheFileOnErrors) {
  const std::string nested = (dir_ / "x" / "y" / "c.txt").string();
  const std::vector<std::string_view> pieces = {"1", "2", "3"};
  WriteTextAtomically(nested, pieces);
  EXPECT_EQ(ReadFile(nested), "123");
  fs::create_directories(dir_ / "d.txt" / "inside");  // a directory where the file should go
  WriteTextAtomically((dir_ / "plain").string(), "a file, not a directory");
  try {
    AtomicFile file((dir_ / "plain" / "g.txt").string());
    FAIL() << "opened a file below a regular file";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find("g.txt"), std::string::npos) << e.what();
  }
  AtomicFile renamed_over_a_directory((dir_ / "d.txt").string());
  renamed_over_a_directory.Append("x");
  try {
    renamed_over_a_directory.Commit();
    FAIL() << "renamed a file over a directory";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("d.txt"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(fs::is_directory(dir_ / "d.txt" / "inside"));
}

// A document streamed out through Drain is the text written in one piece, in both layouts.
TEST(JsonWriterTest, DrainedPiecesMakeTheWholeText) {
  for (const int indent : {-1, 1, 2}) {
    const auto write = [&](JsonWriter& w, std::string* streamed) {
      w.BeginObject();
      w.Key("frames");
      w.BeginArray();
      for (int i = 0; i < 50; ++i) {
        w.BeginObject();
        w.Key("frame");
        w.Integer(i);
        w.Key("empty");
        w.BeginArray();
        w.EndArray();
        w.Key("x");
        w.Double(0.1 * i);
        w.EndObject();
        if (streamed && i % 7 == 3) *streamed += w.Drain();
      }
      w.EndArray();
      w.EndObject();
    };
    JsonWriter whole(16, indent), pieces(16, indent);
    write(whole, nullptr);
    std::string streamed;
    write(pieces, &streamed);
    streamed += pieces.Drain();
    EXPECT_EQ(pieces.size(), 0u);
    const std::string text = std::move(whole).Finish();
    EXPECT_EQ(streamed, text) << "indent " << indent;
    EXPECT_EQ(nlohmann::ordered_json::parse(text).dump(indent), text);
  }
}

// Values formatted again come from the per-thread memo of recent texts: over 4,000 values of
// every kind (more than the memo holds, so entries are replaced), each written three times in
// shuffled order, every text is the one a fresh thread writes and reads back to the same bits.
TEST(JsonWriterTest, RepeatedDoublesGiveTheSameText) {
  std::mt19937_64 rng(8);
  std::vector<double> values = {0.66,
                                -0.29999997854232785,
                                5.232999801635742,
                                959.5,
                                -0.0,
                                0.0,
                                1e-5,
                                123456789012345.6,
                                1e15,
                                -2.5e-300,
                                1371.0};
  while (values.size() < 4000) {
    const double any = std::bit_cast<double>(static_cast<std::uint64_t>(rng()));
    if (std::isfinite(any)) values.push_back(any);
    values.push_back(std::uniform_real_distribution<double>(-2000.0, 2000.0)(rng));
    values.push_back(std::round(std::uniform_real_distribution<double>(-1e6, 1e6)(rng)) / 8.0);
  }
  const auto format = [](double v) {
    char text[64];
    return std::string(text, FormatJsonDouble(text, v));
  };
  std::vector<std::string> reference(values.size());
  std::thread([&] {  // its own memo, each value written once
    for (std::size_t i = 0; i < values.size(); ++i) reference[i] = format(values[i]);
  })
      .join();
  for (std::size_t i = 0; i < values.size(); ++i) {
    double back = 0.0;
    std::from_chars(reference[i].data(), reference[i].data() + reference[i].size(), back);
    ASSERT_EQ(std::bit_cast<std::uint64_t>(back), std::bit_cast<std::uint64_t>(values[i]))
        << reference[i];
  }
  for (int pass = 0; pass < 3; ++pass) {
    std::vector<std::size_t> order(values.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::shuffle(order.begin(), order.end(), rng);
    for (const std::size_t i : order) ASSERT_EQ(format(values[i]), reference[i]) << pass;
  }
}

}  // namespace
}  // namespace sparksim

namespace sparksim {
namespace {

TEST(OutputErrorTest, AnUnwritablePathIsAnOutputErrorNamingTheFile) {
  namespace fs = std::filesystem;
  const fs::path dir =
      fs::temp_directory_path() / ("sparksim_output_error." + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  WriteTextAtomically((dir / "a_file").string(), "x");
  // A file where a directory must be.
  const std::string below_file = (dir / "a_file" / "sub" / "out.txt").string();
  try {
    WriteTextAtomically(below_file, "y");
    ADD_FAILURE() << "expected OutputError";
  } catch (const OutputError& e) {
    EXPECT_EQ(e.path(), below_file);
    EXPECT_NE(std::string(e.what()).find("cannot write " + below_file), std::string::npos);
  }
  std::vector<std::string> left;
  for (const auto& e : fs::directory_iterator(dir)) left.push_back(e.path().filename().string());
  EXPECT_EQ(left, std::vector<std::string>{"a_file"});  // no temporary left behind
  fs::remove_all(dir);
}

}  // namespace
}  // namespace sparksim

namespace sparksim {
namespace {

TEST(HexTest, PadsToTheWidthAndNeverCuts) {
  EXPECT_EQ(Hex(0xbeef, 8), "0000beef");
  EXPECT_EQ(Hex(0, 8), "00000000");
  EXPECT_EQ(Hex(0xffffffffffffffffull, 16), "ffffffffffffffff");
  EXPECT_EQ(Hex(0x123456789ull, 8), "123456789");  // wider than asked: all digits kept
  EXPECT_EQ(Hex(0xcbf29ce484222325ull, 16), "cbf29ce484222325");
}

TEST(MemoryTest, AvailableMemoryIsSomeOfTheMachinesAndPrintsInUnits) {
  const std::optional<std::uint64_t> available = AvailableMemoryBytes();
  ASSERT_TRUE(available.has_value());  // Linux: /proc/meminfo
  EXPECT_GT(*available, 16ull << 20);
  EXPECT_LT(*available, 64ull << 40);
  EXPECT_EQ(ByteSizeText(512), "512 B");
  EXPECT_EQ(ByteSizeText(3400000000ull), "3.4 GB");
  EXPECT_EQ(ByteSizeText(120000000ull), "120 MB");
  EXPECT_EQ(ByteSizeText(25769803776ull), "26 GB");
}

}  // namespace
}  // namespace sparksim
