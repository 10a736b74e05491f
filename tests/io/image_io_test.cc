// Image files through OpenImageIO: 8-bit RGB (PNG, JPEG), 16-bit ids, float depth (EXR), the
// description metadata, and atomic writes.
#include "sparksim/io/image_io.h"

#include <cmath>
#include <ctime>
#include <filesystem>
#include <limits>

#include <gtest/gtest.h>
#include <unistd.h>

#include "sparksim/core/error.h"
#include "sparksim/core/file_util.h"

namespace sparksim {
namespace {

namespace fs = std::filesystem;

fs::path TempDir() {
  const fs::path dir = fs::temp_directory_path() / "sparksim_image_io_test";
  fs::create_directories(dir);
  return dir;
}

TEST(ImageIoTest, FormatsRoundTripWithTheirMetadata) {
  const fs::path dir = TempDir();
  Image<std::uint8_t> rgb(7, 5, 3);
  Image<std::uint16_t> ids(7, 5, 1);
  Image<float> depth(7, 5, 1);
  for (int y = 0; y < 5; ++y) {
    for (int x = 0; x < 7; ++x) {
      for (int c = 0; c < 3; ++c) rgb.at(x, y, c) = static_cast<std::uint8_t>(30 * x + 7 * y + c);
      ids.at(x, y) = static_cast<std::uint16_t>(x == 3 ? 65535 : y);
      depth.at(x, y) = x == 0 ? std::numeric_limits<float>::infinity() : 0.123456f * x * y + 50.0f;
    }
  }
  ImageWriteOptions options;
  options.description = R"({"seed": 7, "camera": {"fx": 1371}})";
  WriteImage((dir / "rgb.png").string(), rgb, options);
  WriteImage((dir / "ids.png").string(), ids, options);
  WriteImage((dir / "depth.exr").string(), depth, options);
  EXPECT_EQ(ReadImageU8((dir / "rgb.png").string()).data, rgb.data);   // lossless
  EXPECT_EQ(ReadImageU16((dir / "ids.png").string()).data, ids.data);  // 16 bits kept
  const Image<float> back = ReadImageF32((dir / "depth.exr").string());
  ASSERT_EQ(back.data.size(), depth.data.size());
  for (std::size_t i = 0; i < depth.data.size(); ++i) {
    if (std::isinf(depth.data[i])) {
      EXPECT_TRUE(std::isinf(back.data[i]));
    } else {
      EXPECT_EQ(back.data[i], depth.data[i]);  // full float precision
    }
  }
  for (const char* name : {"rgb.png", "ids.png", "depth.exr"}) {
    EXPECT_EQ(ReadImageDescription((dir / name).string()), options.description) << name;
  }
  // No temporary files left behind.
  for (const auto& entry : fs::directory_iterator(dir)) {
    EXPECT_EQ(entry.path().filename().string().rfind(".tmp.", 0), std::string::npos);
  }
}

// The same image written twice is the same bytes: no file holds the wall-clock date (OpenEXR
// writers add one unless told otherwise).
TEST(ImageIoTest, FilesHoldNoWallClockDate) {
  const fs::path dir = TempDir();
  const auto today = [] {
    const std::time_t now = std::time(nullptr);
    char text[16];
    std::strftime(text, sizeof(text), "%Y:%m:%d", std::localtime(&now));
    return std::string(text);
  };
  const std::string before = today();
  Image<std::uint8_t> rgb(8, 4, 3, 100);
  Image<float> depth(8, 4, 1, 12.5f);
  WriteImage((dir / "a.png").string(), rgb, {});
  WriteImage((dir / "a.jpg").string(), rgb, {});
  WriteImage((dir / "a.exr").string(), depth, {});
  const std::string after = today();
  for (const char* name : {"a.png", "a.jpg", "a.exr"}) {
    const std::string bytes = ReadFile((dir / name).string());
    EXPECT_EQ(bytes.find(before), std::string::npos) << name;
    EXPECT_EQ(bytes.find(after), std::string::npos) << name;
  }
}

TEST(ImageIoTest, JpegQualityChangesTheFile) {
  const fs::path dir = TempDir();
  Image<std::uint8_t> rgb(64, 64, 3);
  for (std::size_t i = 0; i < rgb.data.size(); ++i)
    rgb.data[i] = static_cast<std::uint8_t>((i * 37) % 251);
  ImageWriteOptions low, high;
  low.jpeg_quality = 20;
  high.jpeg_quality = 95;
  WriteImage((dir / "low.jpg").string(), rgb, low);
  WriteImage((dir / "high.jpg").string(), rgb, high);
  EXPECT_LT(fs::file_size(dir / "low.jpg"), fs::file_size(dir / "high.jpg"));
  low.jpeg_quality = 0;
  EXPECT_THROW(WriteImage((dir / "bad.jpg").string(), rgb, low), std::invalid_argument);
  EXPECT_THROW(ReadImageU8("/nonexistent/image.png"), InputError);
}

}  // namespace
}  // namespace sparksim

namespace sparksim {
namespace {

// A truncated JPEG decodes to grey below the cut with only a warning from libjpeg: it is an
// error naming the file, not a frame.
TEST(ImageIoTest, ATruncatedImageIsAnError) {
  const fs::path dir =
      fs::temp_directory_path() / ("sparksim_truncated." + std::to_string(::getpid()));
  fs::create_directories(dir);
  Image<std::uint8_t> rgb(64, 48, 3);
  for (std::size_t i = 0; i < rgb.data.size(); ++i) rgb.data[i] = static_cast<std::uint8_t>(i * 7);
  const std::string path = (dir / "rgb.jpg").string();
  WriteImage(path, rgb);
  EXPECT_NO_THROW(ReadImageU8(path));
  const std::string bytes = ReadFile(path);
  WriteTextAtomically(path, std::string_view(bytes).substr(0, bytes.size() / 2));
  try {
    ReadImageU8(path);
    ADD_FAILURE() << "a half JPEG was read without an error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), path);
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace sparksim
