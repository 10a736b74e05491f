// Images handed to numpy without a copy: the image's buffer moves into a capsule that the
// array owns, so the array stays valid however long Python keeps it (and torch.from_numpy
// shares it too). Shapes: (height, width) for one channel, (height, width, channels) else;
// C-contiguous.
#pragma once

#include <cstdint>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "sparksim/core/image.h"

namespace sparksim::python {

// The image as an array owning its buffer; None for an empty (0 x 0) image.
pybind11::object ImageArray(Image<std::uint8_t>&& image);
pybind11::object ImageArray(Image<std::uint16_t>&& image);
pybind11::object ImageArray(Image<float>&& image);

// An 8-bit array of shape (h, w) or (h, w, c) as an image (a copy). Throws
// std::invalid_argument for another shape.
Image<std::uint8_t> ImageFromArray(const pybind11::array_t<std::uint8_t>& array);

}  // namespace sparksim::python
