#include "sparksim/scene/frame_plan.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>

namespace sparksim {
namespace {

// The footprint's centre and unit axes (forward, left) in the world x-y plane.
struct Footprint {
  Eigen::Vector2d centre;
  std::array<Eigen::Vector2d, 2> axes;
  std::array<double, 2> half;  // half length, half width
};

Footprint MakeFootprint(const Eigen::Isometry3d& world_from_car, double length, double width,
                        double margin) {
  Footprint f;
  f.centre = world_from_car.translation().head<2>();
  Eigen::Vector2d forward = world_from_car.linear().col(0).head<2>();
  if (forward.norm() < 1e-9) forward = Eigen::Vector2d::UnitX();  // car standing on its nose
  forward.normalize();
  f.axes = {forward, Eigen::Vector2d(-forward.y(), forward.x())};
  f.half = {0.5 * length + margin, 0.5 * width + margin};
  return f;
}

// Half extent of `f` projected on the unit axis `axis`.
double Radius(const Footprint& f, const Eigen::Vector2d& axis) {
  return f.half[0] * std::abs(f.axes[0].dot(axis)) + f.half[1] * std::abs(f.axes[1].dot(axis));
}

}  // namespace

bool FootprintsOverlap(const Eigen::Isometry3d& world_from_a, const Eigen::Isometry3d& world_from_b,
                       double length, double width, double margin) {
  const Footprint a = MakeFootprint(world_from_a, length, width, margin);
  const Footprint b = MakeFootprint(world_from_b, length, width, margin);
  const Eigen::Vector2d between = b.centre - a.centre;
  for (const Footprint* f : {&a, &b}) {
    for (const Eigen::Vector2d& axis : f->axes) {
      if (std::abs(between.dot(axis)) > Radius(a, axis) + Radius(b, axis)) return false;
    }
  }
  return true;
}

CarOnTrack CarOnTrackAt(const CarOnTrack& pose, const CarOnTrackRate& rate, double t) {
  if (rate.at_rest()) return pose;
  return {pose.s + rate.s * t, pose.d + rate.d * t, pose.yaw + rate.yaw * t};
}

void TimeWindow::Check() const {
  if (!std::isfinite(start_s) || !std::isfinite(end_s) || !(start_s <= 0.0) || !(end_s >= 0.0)) {
    throw std::invalid_argument("TimeWindow: needs finite start_s <= 0 <= end_s");
  }
}

VisibilityModel ParseVisibilityModel(const YamlMap& root) {
  const std::string name = root.Get<std::string>("visibility", "point");
  try {
    return VisibilityModelFromName(name);
  } catch (const std::invalid_argument& e) {
    root.Fail("visibility", e.what());
  }
}

}  // namespace sparksim
