#include "sparksim/geometry/trajectory.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>

namespace sparksim {

PoseTrajectory::PoseTrajectory() : PoseTrajectory(Eigen::Isometry3d::Identity()) {}

PoseTrajectory::PoseTrajectory(const Eigen::Isometry3d& pose) : times_{0.0}, poses_{pose} {
  Prepare();
}

void PoseTrajectory::Prepare() {
  rotations_.clear();
  intervals_.clear();
  if (poses_.size() < 2) return;
  for (const Eigen::Isometry3d& pose : poses_) rotations_.emplace_back(pose.linear());
  const double one = 1.0 - Eigen::NumTraits<double>::epsilon();
  for (std::size_t i = 0; i + 1 < rotations_.size(); ++i) {
    Interval& s = intervals_.emplace_back();
    const double d = rotations_[i].dot(rotations_[i + 1]);
    const double abs_d = std::abs(d);
    s.negate = d < 0.0;
    s.linear = abs_d >= one;
    // A car driving straight: no slerp, no normalisation, no conversion per call.
    s.constant = rotations_[i].coeffs() == rotations_[i + 1].coeffs();
    if (s.constant) s.rotation = rotations_[i].normalized().toRotationMatrix();
    if (!s.linear) {
      s.theta = std::acos(abs_d);
      s.sin_theta = std::sin(s.theta);
      s.cos_theta = abs_d;
    }
  }
}

PoseTrajectory::PoseTrajectory(std::vector<double> times, std::vector<Eigen::Isometry3d> poses)
    : times_(std::move(times)), poses_(std::move(poses)) {
  if (times_.empty() || times_.size() != poses_.size()) {
    throw std::invalid_argument("PoseTrajectory: needs as many times as poses, at least one");
  }
  for (std::size_t i = 0; i < times_.size(); ++i) {
    if (!std::isfinite(times_[i]) || (i > 0 && !(times_[i] > times_[i - 1]))) {
      throw std::invalid_argument("PoseTrajectory: times must be finite and strictly increasing");
    }
    if (!poses_[i].matrix().allFinite()) {
      throw std::invalid_argument("PoseTrajectory: poses must be finite");
    }
  }
  Prepare();
}

Eigen::Isometry3d PoseTrajectory::At(double t) const {
  if (poses_.size() == 1 || !(t > times_.front())) return poses_.front();
  if (!(t < times_.back())) return poses_.back();
  const auto upper = std::upper_bound(times_.begin(), times_.end(), t);
  const std::size_t i = static_cast<std::size_t>(upper - times_.begin()) - 1;
  const double f = (t - times_[i]) / (times_[i + 1] - times_[i]);
  const Eigen::Isometry3d& a = poses_[i];
  const Eigen::Isometry3d& b = poses_[i + 1];
  // Eigen's slerp, its constants from Prepare.
  const Interval& s = intervals_[i];
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = a.translation() + f * (b.translation() - a.translation());
  if (s.constant) {
    pose.linear() = s.rotation;
    return pose;
  }
  double scale0, scale1;
  if (s.linear) {
    scale0 = 1.0 - f;
    scale1 = f;
  } else {
    // sin((1 - f) theta) = sin(theta) cos(f theta) - cos(theta) sin(f theta): one sincos.
    const double sin_f = std::sin(f * s.theta), cos_f = std::cos(f * s.theta);
    scale0 = (s.sin_theta * cos_f - s.cos_theta * sin_f) / s.sin_theta;
    scale1 = sin_f / s.sin_theta;
  }
  if (s.negate) scale1 = -scale1;
  const Eigen::Quaterniond q(scale0 * rotations_[i].coeffs() + scale1 * rotations_[i + 1].coeffs());
  pose.linear() = q.normalized().toRotationMatrix();
  return pose;
}

bool PoseTrajectory::uniform() const {
  if (times_.size() <= 2) return true;
  const double span = times_.back() - times_.front();
  const double step = span / static_cast<double>(times_.size() - 1);
  for (std::size_t i = 1; i + 1 < times_.size(); ++i) {
    if (std::abs(times_[i] - (times_.front() + step * static_cast<double>(i))) > 1e-9 * span) {
      return false;
    }
  }
  return true;
}

PoseTrajectory PoseTrajectory::operator*(const Eigen::Isometry3d& b_from_a) const {
  PoseTrajectory out = *this;
  for (Eigen::Isometry3d& pose : out.poses_) pose = pose * b_from_a;
  out.Prepare();
  return out;
}

}  // namespace sparksim
