// The 9 keypoints of the EAV24 in label order (DESIGN.md). This order is the label order of
// every writer, reader and detector.
#pragma once

#include <array>
#include <optional>
#include <string_view>

namespace sparksim {

inline constexpr int kNumKeypoints = 9;

enum class Keypoint : int {
  kWheelFrontLeft = 0,
  kWheelFrontRight = 1,
  kWheelRearLeft = 2,
  kWheelRearRight = 3,
  kTopCamera = 4,
  kFrontWingLeft = 5,
  kFrontWingRight = 6,
  kRearWingLeft = 7,
  kRearWingRight = 8,
};

inline constexpr std::array<std::string_view, kNumKeypoints> kKeypointNames = {
    "wheel_front_left", "wheel_front_right", "wheel_rear_left", "wheel_rear_right", "top_camera",
    "front_wing_left",  "front_wing_right",  "rear_wing_left",  "rear_wing_right"};

// Index of each keypoint's mirror image under a left-right flip (Ultralytics `flip_idx`).
inline constexpr std::array<int, kNumKeypoints> kKeypointFlipIndex = {1, 0, 3, 2, 4, 6, 5, 8, 7};

// Skeleton drawn in overlays and written to COCO: axles, sides, wings, and the top camera to
// the rear wing.
inline constexpr std::array<std::array<int, 2>, 12> kKeypointSkeleton = {{{0, 1},
                                                                          {2, 3},
                                                                          {0, 2},
                                                                          {1, 3},
                                                                          {5, 6},
                                                                          {7, 8},
                                                                          {0, 5},
                                                                          {1, 6},
                                                                          {2, 7},
                                                                          {3, 8},
                                                                          {4, 7},
                                                                          {4, 8}}};

// Index of `name` in kKeypointNames, or nullopt.
std::optional<int> KeypointIndex(std::string_view name);

}  // namespace sparksim
