// An image in memory: width x height pixels of `channels` interleaved values, row-major. The
// renderer's RGB, depth and instance-id images and every image file read or written
// (sparksim/io/image_io.h) are of this type.
#pragma once

#include <cstddef>
#include <vector>

namespace sparksim {

template <typename T>
struct Image {
  int width = 0;
  int height = 0;
  int channels = 1;
  std::vector<T> data;  // row-major, interleaved channels

  Image() = default;
  Image(int w, int h, int c, T fill = T{})
      : width(w), height(h), channels(c), data(static_cast<std::size_t>(w) * h * c, fill) {}
  T& at(int x, int y, int c = 0) {
    return data[(static_cast<std::size_t>(y) * width + x) * channels + c];
  }
  const T& at(int x, int y, int c = 0) const {
    return data[(static_cast<std::size_t>(y) * width + x) * channels + c];
  }
};

}  // namespace sparksim
