// KITTI object-detection labels (`label_2/<frame>.txt`) and calibration (`calib/<frame>.txt`)
// from FrameLabels: pure functions from labels to file text, and parsers for both.
//
// The KITTI camera. KITTI images are rectified pinhole images: a KITTI frame is re-rendered
// with KittiCamera(camera, options) (the same K, no distortion; optionally centre-cropped to
// KITTI's 1242 x 375) and labelled with that same camera, so the label text, the image and P2
// agree exactly. Crop: offset_x = floor((W - crop_width) / 2), offset_y = floor((H -
// crop_height) / 2) (integers, so pixel (i, j) of the crop is pixel (i + offset_x, j +
// offset_y) of the uncropped pinhole image), cx' = cx - offset_x, cy' = cy - offset_y.
//
// Pixels. KITTI's devkit gives boxes as "0-based" pixel coordinates and P2 projects to the
// same coordinates: integer values are pixel centres, the first pixel's centre is 0. That is
// our convention (pixel (0,0) is the centre of the top-left pixel), so every pixel value is
// written unchanged: P2 = K [I | 0] with our cx, cy, the box [x1, y1, x2, y2] as continuous
// coordinates in [-0.5, W - 0.5] (a box around pixels 10..20 fully covered runs 9.5..20.5).
//
// label_2 line, one per car with `in_view` (cars outside the (cropped) image are not written),
// in label order:
//   Car truncated occluded alpha x1 y1 x2 y2 h w l x y z rotation_y
// - truncated: CarLabel::truncation (0..1, fraction of the silhouette outside the image).
// - occluded: CarLabel::kitti_occluded (0 fully visible, 1 partly, 2 largely; never 3).
// - alpha: the observation angle, rotation_y - atan2(x, z), wrapped to [-pi, pi).
// - x1 y1 x2 y2: the 2D box (KittiOptions::Box): the amodal box `box2d`; or the visible box
//   from the instance mask `box2d_visible` (the amodal box when there is none); or the bounding
//   box of the keypoints inside the image (vis > 0; the amodal box when fewer than 2).
// - h w l: the car's box height, width, length, m.
// - x y z: location, the bottom centre of the 3D box in the camera frame =
//   cam_from_car.translation() (the vehicle-frame origin is the bottom centre of the box).
// - rotation_y: KITTI's box corners are R_y(ry) * c + location with R_y(ry) = [[cos, 0, sin],
//   [0, 1, 0], [-sin, 0, cos]] and the object frame c = (x forward along the length, y down,
//   z along the width, origin at the bottom centre). With z = x cross y = forward cross down =
//   left, our vehicle frame (x forward, y left, z up) maps to KITTI's object frame by
//   (x, y, z)_vehicle -> (x, -z, y)_object (KittiObjectFromVehicle, a proper rotation). The
//   car's forward in the camera is then R_y(ry) e_x = (cos ry, 0, -sin ry), so
//   ry = atan2(-f_z, f_x) with f = cam_from_car.linear().col(0), wrapped to [-pi, pi).
//   EXACT only when the car's up axis is the camera's -y (car and camera on one plane, camera
//   neither pitched nor rolled relative to it); then R_y(ry) * KittiObjectFromVehicle is
//   cam_from_car's rotation and the box reprojects exactly. Otherwise it is KITTI's yaw-only
//   approximation: the yaw of the forward axis projected on the camera's x-z plane, with the
//   location still the exact bottom centre (undefined when the car points along camera y).
// - Numbers: %.6f fixed for every real (1 um, 1e-6 rad, 1e-6 px; KITTI's own files use %.2f,
//   too coarse for 0.01 px reprojection at 5 m: the 5 m car of kitti_format_test.cc reprojects
//   within 6e-4 px); integers for occluded. Angles at the +-pi boundary are rounded toward
//   zero (-pi is written -3.141592, not -3.141593 < -pi), so the text stays in [-pi, pi].
//
// calib file (KITTI object format, every number %.12e, 7 lines):
//   P0: .. P3: 12 numbers each, row-major 3x4 = K [I | 0] (one camera, so all four are equal;
//              KITTI's P1..P3 carry the stereo baselines, here zero)
//   R0_rect: 9 numbers, identity (the images are already rectified)
//   Tr_velo_to_cam: 12 numbers, row-major 3x4 = cam_from_vehicle: KITTI's "velo" frame is
//              the ego vehicle frame here (ISO 8855, x forward, y left, z up, like KITTI's
//              Velodyne frame), so a point X in the ego frame projects as P2 R0_rect Tr X.
//   Tr_imu_to_velo: 12 numbers, identity.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sparksim/geometry/camera.h"
#include "sparksim/geometry/labels.h"

namespace sparksim {

struct KittiOptions {
  // Centre-crop the rectified image to crop_width x crop_height (KITTI's 1242 x 375).
  bool crop = false;
  int crop_width = 1242;  // px, > 0
  int crop_height = 375;  // px, > 0
  // Which 2D box label_2 gets (see above).
  enum class Box { kAmodal, kMask, kKeypoints } box = Box::kAmodal;

  // Throws std::invalid_argument when a value is out of range.
  void Check() const;
};

// The rectified KITTI camera (see above). Throws std::invalid_argument when the crop is larger
// than the image.
CameraIntrinsics KittiCamera(const CameraIntrinsics& camera, const KittiOptions& options);

// label_2 text of labels made with the KITTI camera: one line per car with `in_view`, each
// ending in '\n'. Throws std::invalid_argument when labels.camera has distortion (labels of
// the original camera: the KITTI box would not reproject onto them).
std::string KittiLabelText(const FrameLabels& labels, KittiOptions::Box box);

// calib text for the KITTI camera (no distortion: throws std::invalid_argument otherwise) and
// the camera's mount, cam_from_vehicle = vehicle_from_cam.inverse().
std::string KittiCalibText(const CameraIntrinsics& kitti_camera,
                           const Eigen::Isometry3d& cam_from_vehicle);

// One label_2 line.
struct KittiObject {
  std::string type = "Car";
  double truncated = 0.0;
  int occluded = 0;
  double alpha = 0.0;
  std::array<double, 4> bbox = {0, 0, 0, 0};  // x1 y1 x2 y2
  double h = 0.0, w = 0.0, l = 0.0;
  Eigen::Vector3d location = Eigen::Vector3d::Zero();  // bottom centre, camera frame
  double rotation_y = 0.0;
  std::optional<double> score;  // 16th column, detections only
};

// The values KittiLabelText writes for one car, unrounded.
KittiObject MakeKittiObject(const CarLabel& car, KittiOptions::Box box);

// Parses label_2 text (15 columns, or 16 with a score; blank lines skipped). Throws
// std::invalid_argument naming the 1-based line.
std::vector<KittiObject> ParseKittiLabelText(const std::string& text);

struct KittiCalib {
  using Matrix34 = Eigen::Matrix<double, 3, 4>;
  std::array<Matrix34, 4> P = {Matrix34::Identity(), Matrix34::Identity(), Matrix34::Identity(),
                               Matrix34::Identity()};  // P0..P3
  Eigen::Matrix3d R0_rect = Eigen::Matrix3d::Identity();
  Matrix34 Tr_velo_to_cam = Matrix34::Identity();
  Matrix34 Tr_imu_to_velo = Matrix34::Identity();
};

// Parses calib text: `key: numbers` lines; P2 is required, P0, P1, P3, R0_rect, Tr_velo_to_cam
// and Tr_imu_to_velo are optional (missing: P as P2, the rest identity); other keys are
// ignored. Throws std::invalid_argument naming the line on a wrong count or a bad number.
KittiCalib ParseKittiCalibText(const std::string& text);

// (x, y, z) in the vehicle frame (x forward, y left, z up) -> (x, -z, y) in KITTI's object
// frame (x forward, y down, z left).
Eigen::Vector3d KittiObjectFromVehicle(const Eigen::Vector3d& p_vehicle);
// R_y(ry) of the devkit.
Eigen::Matrix3d KittiRotationY(double rotation_y);
// The car pose the KITTI box stands for: cam_from_car = [R_y(ry) * KittiObjectFromVehicle |
// location]; equal to the labels' cam_from_car when the yaw-only box is exact (see above).
Eigen::Isometry3d KittiCamFromCar(const KittiObject& object);

// An angle wrapped to [-pi, pi).
double KittiWrapAngle(double angle);

}  // namespace sparksim
