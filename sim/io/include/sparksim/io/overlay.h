// A drawn copy of a frame for people: per car the 3D box wireframe (projected through the
// camera model, so its edges bend with the distortion), the amodal 2D box (and the visible one
// when known), the keypoint skeleton, and the keypoints coloured by visibility (green visible,
// orange occluded; outside keypoints are not drawn), with the car id and range.
#pragma once

#include <cstdint>

#include "sparksim/core/image.h"
#include "sparksim/geometry/camera.h"
#include "sparksim/geometry/labels.h"

namespace sparksim {

struct OverlayOptions {
  bool box3d = true;
  bool box2d = true;
  bool skeleton = true;
  bool text = true;
  double scale = 1.0;  // line widths and marker sizes (1 for 1080p)

  void Check() const;
};

// Draws the labels of `labels` onto a copy of `rgb` (3 channels).
Image<std::uint8_t> DrawOverlay(const Image<std::uint8_t>& rgb, const FrameLabels& labels,
                                const OverlayOptions& options = {});

}  // namespace sparksim
