// KITTI object-detection files as text: label_2 lines (ground truth, or detections with a
// 16th score column) and calib files, written and parsed. Plain data, no dependency on the
// simulator, so detections from any pipeline can be read and written the same way.
//
// label_2 line (KittiObjectText; the simulator writes one per car with `in_view`, in label
// order, see sparksim/kitti_format.h):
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
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace sparksim {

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
  int line = 0;                 // 1-based line it was parsed from (0: not parsed)
};

// One label_2 line ending in '\n' (%.6f for reals, the score too when present). Throws
// std::invalid_argument for a non-finite value.
std::string KittiObjectText(const KittiObject& object);

// A label_2 or calib line that does not parse: the 1-based line and the field (KITTI's column
// names: "h", "score"; "" for the whole line), so that callers can name file, line and key.
struct KittiParseError : std::invalid_argument {
  KittiParseError(int line, std::string field, const std::string& message)
      : std::invalid_argument(message), line(line), field(std::move(field)) {}
  int line;
  std::string field;
};

// Parses label_2 text (15 columns, or 16 with a score; blank lines skipped). Throws
// KittiParseError naming the 1-based line and the field: a wrong column count, a value that is
// not a finite number, a non-integer `occluded`, or a negative h, w or l on any line but
// `DontCare` (whose dimensions KITTI writes as -1).
// Whether a label line's type is `name`, compared case-insensitively as the KITTI devkit does
// ("car", "Car" and "CAR" are one class).
bool KittiTypeIs(const std::string& type, const char* name);

std::vector<KittiObject> ParseKittiLabelText(const std::string& text);

// Location, rotation_y and alpha of a car pose (bottom centre of the box at the car frame's
// origin) and its box dimensions; the other fields keep their defaults.
KittiObject KittiObjectFromPose(const Eigen::Isometry3d& cam_from_car, double length, double width,
                                double height);

// calib text for a rectified pinhole camera matrix K and the camera's mount,
// cam_from_vehicle = vehicle_from_cam.inverse().
std::string KittiCalibText(const Eigen::Matrix3d& K, const Eigen::Isometry3d& cam_from_vehicle);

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
// ignored. Throws KittiParseError naming the line and key on a wrong count or a bad number.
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
