// Per-frame ground truth, the structure behind `labels.json` (DESIGN.md). Every dataset
// writer, the oracle keypoint source and the evaluator read this one structure.
//
// Pixel coordinates follow the camera model (pixel (0,0) is the centre of the top-left pixel;
// the image spans [-0.5, width - 0.5) x [-0.5, height - 0.5)). Boxes are continuous
// coordinates [x1, y1, x2, y2] in that convention, clipped to the image.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sparksim/geometry/camera.h"
#include "sparksim/geometry/camera_motion.h"
#include "sparksim/geometry/keypoints.h"

namespace sparksim {

// Keypoint visibility, COCO / Ultralytics convention.
enum Visibility : int {
  kOutside = 0,   // outside the image, behind the camera or beyond the lens model
  kOccluded = 1,  // inside the image, hidden (by the car itself, another car or the track)
  kVisible = 2,
};

// What makes a keypoint visible (docs/labels.md "Visibility models"), recorded in labels.json.
enum class VisibilityModel {
  kPoint,    // the ray to the exact keypoint reaches it
  kFeature,  // the exact keypoint, or enough of its feature's surface around it, is seen
};
const char* VisibilityModelName(VisibilityModel model);  // "point", "feature"
// std::invalid_argument naming the accepted values.
VisibilityModel VisibilityModelFromName(std::string_view name);

enum class Occluder : int { kNone = 0, kSelf = 1, kCar = 2, kTrack = 3 };

struct KeypointLabel {
  Eigen::Vector2d uv = Eigen::Vector2d::Zero();  // exact projection (distorted image)
  int vis = kOutside;
  Occluder occluder = Occluder::kNone;  // for vis == kOccluded
  int occluder_id = 0;                  // the occluding car's id when occluder == kCar
  double depth_m = 0.0;                 // z in the camera frame
};

struct CarLabel {
  int id = 0;  // 1..N in label order; the car's value in the instance-id image
  // The car as the camera saw it: at label_time_s, the camera then too (a still: the
  // timestamp).
  Eigen::Isometry3d cam_from_car = Eigen::Isometry3d::Identity();
  // The car at the frame's timestamp ("where was it"): with world_from_cam, world_from_cam *
  // cam_from_car == world_from_car only for a still camera.
  Eigen::Isometry3d world_from_car = Eigen::Isometry3d::Identity();
  // A camera whose shutter is not still (rolling shutter, exposure): the time the car's label
  // refers to, s from the timestamp: the mid-exposure of the row that images its box centre.
  // cam_from_car, distance, heading, azimuth and the boxes are as seen then; each keypoint is
  // where the row whose time puts it on that row images it, its visibility decided at that
  // time. Unset for a still camera.
  std::optional<double> label_time_s;
  double length = 0.0, width = 0.0, height = 0.0;  // box dimensions, m
  std::array<KeypointLabel, kNumKeypoints> keypoints;
  int num_visible = 0;   // keypoints with vis == kVisible
  int num_in_image = 0;  // keypoints with vis > 0
  bool in_view = false;  // some of the car's silhouette is inside the image
  // Amodal box: the projected silhouette (with distortion), clipped to the image. Only
  // meaningful when in_view.
  std::array<double, 4> box2d = {0, 0, 0, 0};
  // Visible box from the instance-id image (pixel edges), when an image was rendered and some
  // pixel of the car is visible.
  std::optional<std::array<double, 4>> box2d_visible;
  double truncation = 0.0;  // fraction of the projected silhouette outside the image, 0..1
  // Fraction of the car's amodal pixels hidden by other objects (0..1): from the rendered
  // masks when an image exists, otherwise estimated from the keypoints occluded by another car
  // or the track.
  double occlusion = 0.0;
  bool occlusion_from_pixels = false;
  int kitti_occluded = 0;   // KITTI occluded level: 0 fully visible, 1 partly, 2 largely
  double distance_m = 0.0;  // camera centre to the 3D box centre
  double heading = 0.0;     // relative heading, rad in [0, 2 pi): 0 drives away from the camera
  double azimuth = 0.0;     // bearing of the box centre from the optical axis, rad, left > 0
};

struct FrameLabels {
  CameraIntrinsics camera;
  Eigen::Isometry3d world_from_cam = Eigen::Isometry3d::Identity();
  // The camera's mount on the ego car (ego vehicle frame: ISO 8855, origin at the bottom
  // centre of the ego's box). Optional in labels.json (identity when absent); detections and
  // the evaluator's ego-frame positions use it.
  Eigen::Isometry3d vehicle_from_cam = Eigen::Isometry3d::Identity();
  // When each row saw the world and how the camera moved over the frame (rolling shutter,
  // a moving ego); still (all zero) for a still camera. Optional in labels.json ("camera_motion",
  // written when not still).
  CameraMotion camera_motion;
  std::vector<CarLabel> cars;
  std::uint64_t seed = 0;
  std::int64_t frame = 0;
  double time_s = 0.0;
  std::string scene;  // scene name, informational
  std::string split;  // dataset split (train | val | test); "" outside datasets (not written)
  VisibilityModel visibility = VisibilityModel::kPoint;  // "visibility"; point when absent
};

// The 8 corners of a car's box in the car frame (x forward, y left, z up, origin at the
// bottom centre): bottom face first, counter-clockwise from the front left seen from above.
std::array<Eigen::Vector3d, 8> BoxCorners(double length, double width, double height);

// KITTI occluded level from the occlusion fraction: < 0.05 -> 0, < 0.5 -> 1, else 2.
int KittiOccludedLevel(double occlusion);

}  // namespace sparksim
