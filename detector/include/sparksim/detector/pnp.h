// Pose from keypoints: SPARK's visibility filter and PnP (DESIGN.md, the paper's Method).
//
// For each keypoint detection:
//   1. keep keypoint i when it is in the subset (PnpOptions::subset; all 9 by default), its
//      values are finite, vis_score >= t_vis, and its pixel lies inside the lens model's valid
//      region; fewer than min_points (4) -> the detection is discarded and counted, never an
//      exception;
//   2. undistort the kept pixels exactly (Camera::Undistort: Newton iterations to 1e-9 px, any
//      of the 4/5/8-coefficient models) and solve PnP on the normalised coordinates with an
//      identity camera matrix. cv::solvePnP would undistort with cv::undistortPoints' fixed 5
//      fixed-point iterations, which leave pixel-level errors under strong barrel distortion;
//      solving on exactly undistorted points keeps exact keypoints exact (pnp_test.cc);
//   3. methods: SQPnP (default, globally optimal: our implementation, sqpnp.h, 4x faster than
//      OpenCV 4.6's and free of its wrong minima with 4 points), EPnP, iterative
//      (Levenberg-Marquardt from a SQPnP start: OpenCV's own DLT start needs 6 points), RANSAC
//      (cv::solvePnPRansac, EPnP minimal sets, final fit with SQPnP on the inliers; threshold
//      in pixels, converted with fx); optional Levenberg-Marquardt refinement
//      (cv::solvePnPRefineLM) of any of them;
//   4. reject a pose that puts a used keypoint less than min_depth_m in front of the camera
//      (the car behind the camera: a mirror solution), or whose car origin lies further below the
//      ego's ground plane (z = 0 of the ego frame) than the road can fall: max_below_road_m +
//      max_road_slope x its horizontal distance (tracks have grades and banking: the esses drop 1.2
//      m over 106 m);
//   5. report cam_from_car, the ego-frame position and yaw (vehicle_from_cam), the car model's
//      box, the points used and the reprojection RMSE in the distorted image.
//
// Row-time-aware PnP (PnpOptions::row_time, with the frame's CameraMotion): under a rolling
// shutter each keypoint was seen at its own row's time, from where the (moving) camera was
// then. SPARK as published solves as if every keypoint were seen at the timestamp (kOff). The
// row-time-aware variants take keypoint i's time t_i from its detected row, turn its ray back
// by the camera's rotation over t_i (so any method above starts from rays of one instant), and
// refine the pose at the timestamp with every keypoint projected from the camera at t_i
// (Gauss-Newton with Levenberg damping on the normalised reprojection error). What matters is
// the motion relative to the opponent, whose own motion one frame does not tell:
//   kRotation  the camera's rotation only: the opponent taken to move with the ego's velocity
//              (racing: cars at similar speeds); its closing speed is what is left
//   kFull      the camera's rotation and translation: the opponent taken to be at rest in the
//              world (a stopped car); wrong for an opponent moving with the ego
#pragma once

#include <array>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sparksim/detector/car_model.h"
#include "sparksim/detector/detection3d.h"
#include "sparksim/detector/keypoint_detection.h"
#include "sparksim/geometry/camera.h"
#include "sparksim/geometry/camera_motion.h"

namespace sparksim {

enum class PnpMethod { kSqpnp, kEpnp, kIterative, kRansac };

// "sqpnp" | "epnp" | "iterative" | "ransac".
std::optional<PnpMethod> ParsePnpMethod(std::string_view name);
std::string_view PnpMethodName(PnpMethod method);

// The paper's keypoint subset: the four wheels and the top camera.
inline constexpr std::array<std::string_view, 5> kPaperKeypointSubset = {
    "wheel_front_left", "wheel_front_right", "wheel_rear_left", "wheel_rear_right", "top_camera"};

struct PnpOptions {
  PnpMethod method = PnpMethod::kSqpnp;
  double t_vis = 0.5;               // keep keypoints with vis_score >= t_vis (0: no filter)
  std::vector<std::string> subset;  // keypoint names to use; empty: all 9
  int min_points = 4;               // fewer points -> discarded (>= 4)
  bool refine_lm = false;           // Levenberg-Marquardt refinement after the solver
  // RANSAC (method kRansac).
  double ransac_reprojection_px = 8.0;  // inlier threshold, px (> 0)
  int ransac_iterations = 100;          // > 0
  double ransac_confidence = 0.99;      // (0, 1)
  // Plausibility of the pose.
  double min_depth_m = 0.3;       // every used keypoint's z in the camera frame must exceed this, m
  double max_below_road_m = 1.0;  // the car origin may lie this far below ego z = 0, m,
  double max_road_slope = 0.1;    // plus this much per metre of horizontal distance
  // Row-time-aware PnP (above); kOff: every keypoint taken as seen at the timestamp.
  enum class RowTime { kOff, kRotation, kFull };
  RowTime row_time = RowTime::kOff;

  // Throws std::invalid_argument naming the field (an unknown subset name included).
  void Check() const;
  // Which keypoints the subset allows, in label order.
  std::array<bool, kNumKeypoints> SubsetMask() const;
};

// "off" | "rotation" | "full".
std::optional<PnpOptions::RowTime> ParseRowTime(std::string_view name);
std::string_view RowTimeName(PnpOptions::RowTime row_time);

enum class PoseStatus { kOk, kTooFewPoints, kSolverFailed, kBehindCamera, kBelowRoad };

struct PoseEstimate {
  PoseStatus status = PoseStatus::kSolverFailed;
  Detection3D detection;  // meaningful when status == kOk
  int nonfinite_keypoints = 0;
};

class PnpEstimator {
 public:
  // Throws std::invalid_argument for bad options, intrinsics or car model.
  PnpEstimator(const CameraIntrinsics& camera, const Eigen::Isometry3d& vehicle_from_cam,
               const CarModel& car, const PnpOptions& options = {});

  // `motion`: the frame's camera motion, used unless options().row_time is kOff (one whose rows
  // all saw the world at the timestamp changes nothing).
  PoseEstimate Estimate(const KeypointDetection& detection,
                        const CameraMotion& motion = {}) const;
  // Every detection of a frame: the poses that pass, in input order, and the discard counts.
  FrameDetections EstimateAll(const std::vector<KeypointDetection>& detections,
                              const CameraMotion& motion = {}) const;

  const PnpOptions& options() const { return options_; }
  const Camera& camera() const { return camera_; }

 private:
  Camera camera_;
  Eigen::Isometry3d vehicle_from_cam_;
  CarModel car_;
  PnpOptions options_;
  std::array<bool, kNumKeypoints> mask_;
};

}  // namespace sparksim
