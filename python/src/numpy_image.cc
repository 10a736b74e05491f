#include "numpy_image.h"

#include <cstring>
#include <stdexcept>
#include <utility>
#include <vector>

namespace sparksim::python {
namespace {

namespace py = pybind11;

template <typename T>
py::object ArrayOwning(Image<T>&& image) {
  if (image.width == 0 || image.height == 0) return py::none();
  auto* buffer = new std::vector<T>(std::move(image.data));
  py::capsule owner(buffer, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  const auto c = static_cast<py::ssize_t>(image.channels);
  const auto w = static_cast<py::ssize_t>(image.width);
  const auto h = static_cast<py::ssize_t>(image.height);
  const auto size = static_cast<py::ssize_t>(sizeof(T));
  std::vector<py::ssize_t> shape = {h, w}, strides = {w * c * size, c * size};
  if (c > 1) {
    shape.push_back(c);
    strides.push_back(size);
  }
  return py::array_t<T>(shape, strides, buffer->data(), owner);
}

}  // namespace

py::object ImageArray(Image<std::uint8_t>&& image) { return ArrayOwning(std::move(image)); }
py::object ImageArray(Image<std::uint16_t>&& image) { return ArrayOwning(std::move(image)); }
py::object ImageArray(Image<float>&& image) { return ArrayOwning(std::move(image)); }

Image<std::uint8_t> ImageFromArray(const py::array_t<std::uint8_t>& array) {
  if (array.ndim() != 2 && array.ndim() != 3) {
    throw std::invalid_argument("an image is an array of shape (h, w) or (h, w, channels)");
  }
  const auto contiguous = py::array_t<std::uint8_t, py::array::c_style>::ensure(array);
  const int channels = array.ndim() == 3 ? static_cast<int>(array.shape(2)) : 1;
  Image<std::uint8_t> image(static_cast<int>(array.shape(1)), static_cast<int>(array.shape(0)),
                            channels);
  if (!image.data.empty()) std::memcpy(image.data.data(), contiguous.data(), image.data.size());
  return image;
}

}  // namespace sparksim::python
