// The camera over one frame as the car's own sensors know it, for row-time-aware pose
// estimation: when each image row saw the world (the shutter's mid-exposure times, linear in
// the row) and how the camera moved meanwhile (constant angular and linear velocity in the
// camera frame at the frame's timestamp: the ego's odometry through the camera's mount).
//
// Constant velocity in the camera frame at the timestamp: the camera at time t is turned by
// exp([angular_velocity] t) and displaced by velocity * t from where it was at the timestamp
// (over a 30 ms readout at 0.5 rad/s the velocity's own turn, 15 mrad, moves the camera by
// 0.5 x 15e-3 x 70 m/s x 30 ms = 0.016 m: neglected).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace sparksim {

struct CameraMotion {
  double row_time_offset_s = 0.0;   // row v saw the world at offset + per_row * v, s from the
  double row_time_per_row_s = 0.0;  // timestamp (Shutter::MidExposureOffset / Slope)
  Eigen::Vector3d angular_velocity = Eigen::Vector3d::Zero();  // rad/s, camera frame
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();          // m/s, camera frame

  // Every row at the timestamp and the camera at rest: a global-shutter still.
  bool still() const {
    return row_time_offset_s == 0.0 && row_time_per_row_s == 0.0 && angular_velocity.isZero(0) &&
           velocity.isZero(0);
  }
  double RowTime(double v) const { return row_time_offset_s + row_time_per_row_s * v; }
  // The camera at time t from the camera at the timestamp: maps points given in the camera
  // frame at the timestamp into the camera frame at t.
  Eigen::Isometry3d CamAtFromCam(double t) const {
    Eigen::Isometry3d cam_from_cam_at = Eigen::Isometry3d::Identity();
    const double angle = angular_velocity.norm() * t;
    if (angle != 0.0) {
      cam_from_cam_at.linear() =
          Eigen::AngleAxisd(angle, angular_velocity.normalized()).toRotationMatrix();
    }
    cam_from_cam_at.translation() = velocity * t;
    return cam_from_cam_at.inverse();
  }
};

}  // namespace sparksim
