#include "sparksim/io/image_io.h"

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <stdexcept>
#include <string_view>

#include "sparksim/core/error.h"
#include "sparksim/core/file_util.h"

namespace sparksim {
namespace {

template <typename T>
OIIO::TypeDesc TypeOf() {
  if constexpr (std::is_same_v<T, std::uint8_t>) return OIIO::TypeDesc::UINT8;
  if constexpr (std::is_same_v<T, std::uint16_t>) return OIIO::TypeDesc::UINT16;
  if constexpr (std::is_same_v<T, float>) return OIIO::TypeDesc::FLOAT;
}

template <typename T>
void WriteTyped(const std::string& path, const Image<T>& image, const ImageWriteOptions& options) {
  options.Check();
  if (image.width <= 0 || image.height <= 0 ||
      image.data.size() != static_cast<std::size_t>(image.width) * image.height * image.channels) {
    throw std::invalid_argument("WriteImage: image size does not match its data");
  }
  // Encoded in memory, then written with checked writes: an encoder never sees the disk, so a
  // full disk is an OutputError naming the file, not an encoder's exit() from a worker thread.
  std::vector<unsigned char> bytes;
  OIIO::Filesystem::IOVecOutput proxy(bytes);
  auto out = OIIO::ImageOutput::create(path, &proxy);  // the format from the extension
  if (!out) throw OutputError(path, OIIO::geterror());
  if (!out->supports("ioproxy")) {
    throw std::logic_error("WriteImage: the " + std::string(out->format_name()) +
                           " writer cannot encode into memory");
  }
  OIIO::ImageSpec spec(image.width, image.height, image.channels, TypeOf<T>());
  spec.attribute("Software", "sparksim");
  if (!options.description.empty()) spec.attribute("ImageDescription", options.description);
  spec.attribute("CompressionQuality", options.jpeg_quality);
  if (std::string_view(out->format_name()) == "openexr") {
    spec.attribute("Compression", "zip");
    // OpenEXR files get the wall-clock time (capDate) unless one is given: a fixed one, the
    // EXIF "unknown", keeps the same frame the same bytes.
    spec.attribute("DateTime", "0000:00:00 00:00:00");
  }
  if (!out->open(path, spec) || !out->write_image(TypeOf<T>(), image.data.data()) ||
      !out->close()) {
    throw OutputError(path, "cannot encode: " + out->geterror());
  }
  WriteTextAtomically(path,
                      std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

template <typename T>
Image<T> ReadTyped(const std::string& path) {
  auto in = OIIO::ImageInput::open(path);
  if (!in) throw InputError(path, 0, "", "cannot read image: " + OIIO::geterror());
  const OIIO::ImageSpec& spec = in->spec();
  Image<T> image(spec.width, spec.height, spec.nchannels);
  // A decoder that only warns (libjpeg on a truncated file fills the rest with grey) still
  // leaves its message: a half-decoded image is an error, not a frame.
  if (!in->read_image(0, 0, 0, spec.nchannels, TypeOf<T>(), image.data.data()) || in->has_error()) {
    throw InputError(path, 0, "", "cannot read image: " + in->geterror());
  }
  in->close();
  return image;
}

}  // namespace

void ImageWriteOptions::Check() const {
  if (jpeg_quality < 1 || jpeg_quality > 100) {
    throw std::invalid_argument("ImageWriteOptions: jpeg_quality must be in 1..100");
  }
}

void WriteImage(const std::string& path, const Image<std::uint8_t>& image,
                const ImageWriteOptions& options) {
  WriteTyped(path, image, options);
}
void WriteImage(const std::string& path, const Image<std::uint16_t>& image,
                const ImageWriteOptions& options) {
  WriteTyped(path, image, options);
}
void WriteImage(const std::string& path, const Image<float>& image,
                const ImageWriteOptions& options) {
  WriteTyped(path, image, options);
}

Image<std::uint8_t> ReadImageU8(const std::string& path) { return ReadTyped<std::uint8_t>(path); }
Image<std::uint16_t> ReadImageU16(const std::string& path) {
  return ReadTyped<std::uint16_t>(path);
}
Image<float> ReadImageF32(const std::string& path) { return ReadTyped<float>(path); }

std::string ReadImageDescription(const std::string& path) {
  auto in = OIIO::ImageInput::open(path);
  if (!in) throw InputError(path, 0, "", "cannot read image: " + OIIO::geterror());
  return in->spec().get_string_attribute("ImageDescription");
}

const char* OpenImageIoVersion() { return OIIO_VERSION_STRING; }

}  // namespace sparksim
