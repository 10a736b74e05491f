// A 3D detection: the pose SPARK recovers for one car, and its files.
//
// Frames (DESIGN.md): cam_from_car maps the detected car's vehicle frame (origin at the bottom
// centre of its box) into the camera frame; the ego frame is the observing car's vehicle frame,
// ego_from_car = vehicle_from_cam * cam_from_car. yaw_ego is the heading of the detected car's
// forward axis projected on the ego ground plane, atan2(f_y, f_x), in (-pi, pi].
//
// Per-frame detections file (`detections/NNNNNN.json`, DetectionsToJson): frame, seed, the
// detector's description, counts of what was discarded, and one object per detection with
// score, cam_from_car (4x4 row-major), position_ego_m [x, y, z], yaw_ego_deg, dims {l, w, h},
// distance_m, num_points, points_used (keypoint names), reprojection_rmse_px, box2d, source_id
// and the 9 input keypoints [u, v, vis_score]. Doubles are written in full precision; no
// timing goes into the file, so it is a pure function of the input.
//
// KITTI: KittiObjectFromDetection gives the label_2 line with the score column: the box
// dimensions and the exact bottom-centre location of cam_from_car, rotation_y and alpha from
// its forward axis (sparksim/detector/kitti_io.h), the keypoint detection's 2D box, truncated
// 0 and occluded 0 (unknown to a detector; the evaluator ignores both for detections).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sparksim/detector/keypoint_detection.h"
#include "sparksim/detector/kitti_io.h"

namespace sparksim {

struct Detection3D {
  Eigen::Isometry3d cam_from_car = Eigen::Isometry3d::Identity();
  Eigen::Vector3d position_ego = Eigen::Vector3d::Zero();  // car origin in the ego frame, m
  double yaw_ego = 0.0;                                    // rad, (-pi, pi]
  double length = 0.0, width = 0.0, height = 0.0;          // the car model's box, m
  double distance_m = 0.0;                    // camera centre to the centre of the detected 3D box
  double score = 0.0;                         // the keypoint detection's score
  std::array<bool, kNumKeypoints> used = {};  // keypoints the pose was solved from
  int num_points = 0;
  double reprojection_rmse_px = 0.0;  // over the used keypoints, in the distorted image
  KeypointDetection keypoints;        // the input it was lifted from
};

// Why keypoint detections did not become 3D detections, counted per frame.
struct DiscardCounts {
  int too_few_points = 0;       // fewer than PnpOptions::min_points after filter and subset
  int solver_failed = 0;        // the PnP solver (or RANSAC) found no pose
  int behind_camera = 0;        // pose with the car behind (or too close to) the camera
  int below_road = 0;           // pose with the car below the road plane beyond the tolerance
  int nonfinite_keypoints = 0;  // keypoints dropped for NaN or infinite values (not detections)

  int discarded() const { return too_few_points + solver_failed + behind_camera + below_road; }
  DiscardCounts& operator+=(const DiscardCounts& o);
  bool operator==(const DiscardCounts&) const = default;
};

struct FrameDetections {
  std::int64_t frame = 0;
  std::uint64_t seed = 0;
  std::string detector;  // e.g. "oracle:paper_like", "onnx:model.onnx"
  std::vector<Detection3D> detections;
  DiscardCounts discarded;
};

std::string DetectionsToJson(const FrameDetections& detections);
// Every 2D detection of a frame's keypoint source, as pose estimation received it (before the
// visibility filter and PnP, which may discard it): {"frame", "detector", "detections": [{
// "score", "box2d": [x1, y1, x2, y2], "keypoints": [[u, v, vis] x 9] (label order)}]}, pixels
// in the project's convention (keypoint_detection.h).
std::string KeypointDetectionsToJson(std::int64_t frame, const std::string& detector,
                                     const std::vector<KeypointDetection>& detections);
// The discard counts as a JSON object (the "discarded" value of DetectionsToJson).
std::string DiscardCountsToJson(const DiscardCounts& counts);

KittiObject KittiObjectFromDetection(const Detection3D& detection);
// label_2 text with scores, one line per detection in order.
std::string KittiDetectionText(const std::vector<Detection3D>& detections);

}  // namespace sparksim
