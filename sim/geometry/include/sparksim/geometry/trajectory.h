// A rigid pose as a function of time over a frame's window (its exposure and readout): where a
// car, or the camera, is at time t. Times are seconds relative to the frame's timestamp.
//
// A trajectory is sampled: poses at increasing times. Between two samples the translation is
// interpolated linearly and the rotation by spherical linear interpolation (slerp, the shorter
// arc); before the first sample and after the last the end pose is held. With one sample the
// pose does not move, and At(t) returns that pose bit for bit at every t.
//
// Names follow the b_from_a convention of the poses they hold: a PoseTrajectory
// `world_from_car` maps car-frame points into the world frame at every time.
#pragma once

#include <vector>

#include <Eigen/Geometry>

namespace sparksim {

class PoseTrajectory {
 public:
  // The identity, at rest.
  PoseTrajectory();
  // `pose` at every time.
  explicit PoseTrajectory(const Eigen::Isometry3d& pose);
  // Poses at `times` (strictly increasing, finite, as many as poses, at least one). Throws
  // std::invalid_argument otherwise.
  PoseTrajectory(std::vector<double> times, std::vector<Eigen::Isometry3d> poses);

  // The pose at time t.
  Eigen::Isometry3d At(double t) const;
  // True when the trajectory has more than one sample (it may still not move).
  bool moving() const { return poses_.size() > 1; }
  const std::vector<double>& times() const { return times_; }
  const std::vector<Eigen::Isometry3d>& poses() const { return poses_; }
  // True when the samples are equally spaced in time (to 1e-9 of the span): what the ray
  // tracer's motion blur needs. A trajectory at rest is.
  bool uniform() const;

  // Every sample multiplied on the right by `b_from_a`: world_from_ego * ego_from_cam gives
  // world_from_cam over time.
  PoseTrajectory operator*(const Eigen::Isometry3d& b_from_a) const;

 private:
  // Each sample's rotation as a quaternion and each interval's slerp constants, computed once
  // (At is called per keypoint and per row under a rolling shutter): At is Eigen's
  // Quaternion::slerp of the two samples, to rounding, with one sine and one cosine per call.
  struct Interval {
    double theta = 0.0, sin_theta = 1.0, cos_theta = 1.0;
    bool linear = true;   // the rotations (nearly) equal: Eigen's lerp branch
    bool negate = false;  // the shorter arc: the second quaternion's sign flipped
    bool constant = false;  // the same rotation at both ends: `rotation` throughout
    Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  };
  void Prepare();

  std::vector<double> times_;
  std::vector<Eigen::Isometry3d> poses_;
  std::vector<Eigen::Quaterniond> rotations_;
  std::vector<Interval> intervals_;
};

}  // namespace sparksim
