// Image files, all through OpenImageIO: RGB (PNG or JPEG), depth (float EXR), instance ids
// (16-bit PNG). The format follows the extension; files are written atomically, and carry a
// description (JSON text: camera, seed, ...) in their metadata ("ImageDescription"). No file
// holds the time it was written (OpenEXR's capDate is fixed at "0000:00:00 00:00:00", EXIF's
// "unknown"), so the same frame is the same bytes.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "sparksim/core/image.h"

namespace sparksim {

struct ImageWriteOptions {
  int jpeg_quality = 95;    // 1..100, JPEG only
  std::string description;  // stored as ImageDescription (e.g. JSON of camera and seed)

  void Check() const;
};

void WriteImage(const std::string& path, const Image<std::uint8_t>& image,
                const ImageWriteOptions& options = {});
void WriteImage(const std::string& path, const Image<std::uint16_t>& image,
                const ImageWriteOptions& options = {});
void WriteImage(const std::string& path, const Image<float>& image,
                const ImageWriteOptions& options = {});

// Reading (tests, tools, the detector on rendered frames). Throws InputError naming the file.
Image<std::uint8_t> ReadImageU8(const std::string& path);
Image<std::uint16_t> ReadImageU16(const std::string& path);
Image<float> ReadImageF32(const std::string& path);
// The ImageDescription stored in a file ("" when absent).
std::string ReadImageDescription(const std::string& path);

// The version of OpenImageIO images are written with ("2.4.7"), for records of a run.
const char* OpenImageIoVersion();

}  // namespace sparksim
