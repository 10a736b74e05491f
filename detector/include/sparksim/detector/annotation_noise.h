// Annotation noise: the harness's exact labels turned into labels as a real dataset's
// annotators would have made them, so that the harness can reproduce (and explain) the
// ground-truth row of a real evaluation: SPARK's "ground-truth keypoints" score KITTI 67.7 %,
// nuScenes 85.4 %, ATE 0.159 m, AOE 0.001 rad against their own labels, not 100 % and 0 m.
//
// The real labels come from a 20 Hz LiDAR and a 45 Hz camera that are not triggered together.
// Annotators fit a box to the LiDAR points (helped by the opponent's localisation), the box is
// carried into the camera frame of the nearest image and projected into 3D keypoints, and the
// keypoints an annotator can see are then moved onto the image features by hand. So:
//   - the 3D box (the evaluation's ground truth) is the car at the LiDAR's time, not the
//     image's: the car relative to the ego moves by v dt, with dt = time_offset_bias_ms +
//     U(-time_offset_jitter_ms, time_offset_jitter_ms) (the nearest 45 Hz image to a LiDAR
//     sweep is at most half a camera period, 11.1 ms, away) and the relative velocity
//     v = (N(relative_speed_mean_mps, relative_speed_sigma_mps), N(0, lateral_speed_sigma_mps))
//     along and across the car's heading; plus the box fit's own error N(0,
//     position_sigma_long_m + r position_sigma_per_range), N(0, position_sigma_lat_m + r
//     position_sigma_per_range) along and across the car, r the car's range (a LiDAR's points
//     on a car thin out with range, and its box with them), and a yaw error N(0,
//     yaw_sigma_rad). All of it is one rigid change of the car's pose in its own
//     frame (car_from_annotated), so any camera of the frame (the rectified KITTI camera too)
//     gets the same box;
//   - each visible keypoint is refined: the exact projection (where the image shows it) plus
//     N(0, pixel_sigma_px) per coordinate, the annotator's click error;
//   - an occluded keypoint cannot be refined (nothing to click on): it stays the projection of
//     the annotated box's keypoint (its 3D point moved with car_from_annotated). Keypoints
//     outside the image stay as they are. Visibility flags do not change.
// Only cars in view are changed; distance, heading and azimuth follow the annotated box. The
// rolling shutter's per-keypoint row times are not modelled (the still camera projects).
//
// Randomness: CounterRng(seed, frame, "annotation/car/<id>"), every value drawn whether or not
// it is used, so a car's noise depends on neither the other cars nor which options are zero.
// All-zero options (the default) return the labels unchanged, bit for bit.
#pragma once

#include <cstdint>
#include <span>
#include <string>

#include <Eigen/Geometry>

#include "sparksim/geometry/labels.h"

namespace sparksim {

struct AnnotationOptions {
  std::string name = "exact";
  // LiDAR time minus image time, ms: bias + U(-jitter, jitter).
  double time_offset_bias_ms = 0.0;
  double time_offset_jitter_ms = 0.0;  // >= 0
  // The opponent's velocity relative to the ego, m/s, in the car's frame.
  double relative_speed_mean_mps = 0.0;   // along its heading
  double relative_speed_sigma_mps = 0.0;  // >= 0
  double lateral_speed_sigma_mps = 0.0;   // >= 0, across it
  // The 3D box fit's own error.
  double position_sigma_long_m = 0.0;  // >= 0, along the car
  double position_sigma_lat_m = 0.0;   // >= 0, across the car
  double position_sigma_per_range = 0.0;  // >= 0, m per m of range, added to both
  double yaw_sigma_rad = 0.0;          // >= 0
  // The refinement's click error of visible keypoints, px per coordinate.
  double pixel_sigma_px = 0.0;  // >= 0

  bool exact() const;  // every number zero: labels unchanged
  // Throws OptionError naming the field.
  void Check() const;
};

// Every number of AnnotationOptions by its key (the YAML keys), in declaration order.
struct AnnotationField {
  const char* key;
  double AnnotationOptions::*value;
  bool non_negative;
};
std::span<const AnnotationField> AnnotationFields();

// The rigid change of a car's pose that annotation `options` makes for car `car_id` of frame
// `frame` at range `range_m` (the box's pose in the exact car's frame).
Eigen::Isometry3d CarFromAnnotated(const AnnotationOptions& options, std::uint64_t seed,
                                   std::int64_t frame, int car_id, double range_m);

// The labels as annotated (above), changed in place and returned. `seed` is the run's seed;
// labels.frame the frame index.
FrameLabels AnnotateLabels(FrameLabels labels, const AnnotationOptions& options,
                           std::uint64_t seed);

}  // namespace sparksim
