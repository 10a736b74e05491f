#include "sparksim/io/image_io.h"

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
  WriteFileAtomically(path, [&](const std::string& tmp) {
    auto out = OIIO::ImageOutput::create(tmp);
    if (!out) throw std::runtime_error("cannot write " + path + ": " + OIIO::geterror());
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
    if (!out->open(tmp, spec) || !out->write_image(TypeOf<T>(), image.data.data()) ||
        !out->close()) {
      throw std::runtime_error("cannot write " + path + ": " + out->geterror());
    }
  });
}

template <typename T>
Image<T> ReadTyped(const std::string& path) {
  auto in = OIIO::ImageInput::open(path);
  if (!in) throw InputError(path, 0, "", "cannot read image: " + OIIO::geterror());
  const OIIO::ImageSpec& spec = in->spec();
  Image<T> image(spec.width, spec.height, spec.nchannels);
  if (!in->read_image(0, 0, 0, spec.nchannels, TypeOf<T>(), image.data.data())) {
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
