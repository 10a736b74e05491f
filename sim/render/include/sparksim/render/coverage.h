// Keypoint coverage: how many keypoints a camera sees of a lone car on flat ground over a grid
// of poses (relative heading x range x lateral offset x camera height), under a visibility
// model. Measures the claim behind SPARK's keypoint choice ("at least 4 keypoints visible in
// any orientation") and shows which poses fall short (docs/results.md).
#pragma once

#include <string>
#include <vector>

#include "sparksim/asset/asset.h"
#include "sparksim/geometry/camera.h"
#include "sparksim/render/labeler.h"

namespace sparksim {

struct CoverageOptions {
  std::vector<double> heading_deg;  // relative heading: 0 drives away from the camera
  std::vector<double> range_m;      // camera to the car's centre, along the camera's axis
  std::vector<double> lateral_m;    // the car's centre to the left of the camera's axis
  std::vector<double> camera_height_m;
  double camera_pitch_rad = 0.0;  // down positive, as the camera's mount
  int min_visible = 4;            // the claim's threshold

  // Every 5 deg, 5-120 m, -3..3 m in 1 m steps, the default camera's 0.66 m and 0.4, 0.9, 1.2.
  static CoverageOptions Default();
  void Check() const;  // std::invalid_argument naming the field
};

struct CoveragePose {
  double heading_deg = 0.0, range_m = 0.0, lateral_m = 0.0, camera_height_m = 0.0;
  int in_image = 0;  // keypoints in the image
  int visible = 0;   // keypoints visible
  std::uint16_t visible_mask = 0;  // bit k: keypoint k visible
};

// Every pose of the grid, in the order heading, range, lateral, camera height (outermost last),
// labelled by `options` (its visibility model) through `camera` (its intrinsics; the mount is
// the grid's). Deterministic; runs in parallel.
std::vector<CoveragePose> MeasureCoverage(const CarAsset& car, const CameraIntrinsics& camera,
                                          const LabelOptions& label_options,
                                          const CoverageOptions& options);

// The poses as CSV: model, camera_height_m, range_m, lateral_m, heading_deg, in_image, visible,
// then a 0/1 column per keypoint.
std::string CoverageCsv(const std::vector<CoveragePose>& poses, VisibilityModel model);

}  // namespace sparksim
