#include "sparksim/detector/annotation_noise.h"

#include <cmath>
#include <numbers>
#include <optional>

#include "sparksim/geometry/camera.h"
#include "sparksim/geometry/option_error.h"
#include "sparksim/geometry/random.h"

namespace sparksim {
namespace {

constexpr AnnotationField kFields[] = {
    {"time_offset_bias_ms", &AnnotationOptions::time_offset_bias_ms, false},
    {"time_offset_jitter_ms", &AnnotationOptions::time_offset_jitter_ms, true},
    {"relative_speed_mean_mps", &AnnotationOptions::relative_speed_mean_mps, false},
    {"relative_speed_sigma_mps", &AnnotationOptions::relative_speed_sigma_mps, true},
    {"lateral_speed_sigma_mps", &AnnotationOptions::lateral_speed_sigma_mps, true},
    {"position_sigma_long_m", &AnnotationOptions::position_sigma_long_m, true},
    {"position_sigma_lat_m", &AnnotationOptions::position_sigma_lat_m, true},
    {"position_sigma_per_range", &AnnotationOptions::position_sigma_per_range, true},
    {"yaw_sigma_rad", &AnnotationOptions::yaw_sigma_rad, true},
    {"pixel_sigma_px", &AnnotationOptions::pixel_sigma_px, true},
};

// Bearing of a camera-frame point from the optical axis, left > 0 (the labels' azimuth).
double Bearing(const Eigen::Vector3d& p) { return std::atan2(-p.x(), p.z()); }

}  // namespace

std::span<const AnnotationField> AnnotationFields() { return kFields; }

bool AnnotationOptions::exact() const {
  for (const AnnotationField& f : kFields) {
    if (this->*f.value != 0.0) return false;
  }
  return true;
}

void AnnotationOptions::Check() const {
  for (const AnnotationField& f : kFields) {
    const double v = this->*f.value;
    if (!std::isfinite(v)) throw OptionError(f.key, "must be finite");
    if (f.non_negative && v < 0.0) throw OptionError(f.key, "must be >= 0");
  }
}

Eigen::Isometry3d CarFromAnnotated(const AnnotationOptions& o, std::uint64_t seed,
                                   std::int64_t frame, int car_id, double range_m) {
  CounterRng rng(seed, static_cast<std::uint64_t>(frame),
                 "annotation/car/" + std::to_string(car_id));
  const double dt_s =
      1e-3 * (o.time_offset_bias_ms + o.time_offset_jitter_ms * rng.Uniform(-1.0, 1.0));
  const double v_long = o.relative_speed_mean_mps + o.relative_speed_sigma_mps * rng.Normal();
  const double v_lat = o.lateral_speed_sigma_mps * rng.Normal();
  const double by_range = o.position_sigma_per_range * range_m;
  const double e_long = (o.position_sigma_long_m + by_range) * rng.Normal();
  const double e_lat = (o.position_sigma_lat_m + by_range) * rng.Normal();
  const double e_yaw = o.yaw_sigma_rad * rng.Normal();
  Eigen::Isometry3d car_from_annotated = Eigen::Isometry3d::Identity();
  car_from_annotated.linear() = Eigen::AngleAxisd(e_yaw, Eigen::Vector3d::UnitZ()).matrix();
  car_from_annotated.translation() = Eigen::Vector3d(v_long * dt_s + e_long, v_lat * dt_s + e_lat, 0);
  return car_from_annotated;
}

FrameLabels AnnotateLabels(FrameLabels labels, const AnnotationOptions& options,
                           std::uint64_t seed) {
  options.Check();
  if (options.exact()) return labels;
  std::optional<Camera> camera;  // built on the first occluded keypoint
  for (CarLabel& car : labels.cars) {
    if (!car.in_view) continue;
    const Eigen::Isometry3d car_from_annotated = CarFromAnnotated(options, seed, labels.frame, car.id, car.distance_m);
    const Eigen::Isometry3d cam_from_exact = car.cam_from_car;
    car.cam_from_car = cam_from_exact * car_from_annotated;
    car.world_from_car = car.world_from_car * car_from_annotated;
    // The box's distance, heading and bearing follow it.
    const Eigen::Vector3d centre(0, 0, car.height / 2);
    const Eigen::Vector3d old_centre = cam_from_exact * centre;
    const Eigen::Vector3d new_centre = car.cam_from_car * centre;
    car.distance_m = new_centre.norm();
    car.azimuth += Bearing(new_centre) - Bearing(old_centre);
    const double yaw = std::atan2(car_from_annotated.linear()(1, 0), car_from_annotated.linear()(0, 0));
    car.heading = std::fmod(car.heading + yaw + 2 * std::numbers::pi, 2 * std::numbers::pi);
    if (car.heading >= 2 * std::numbers::pi) car.heading = 0.0;

    CounterRng rng(seed, static_cast<std::uint64_t>(labels.frame),
                   "annotation/keypoints/" + std::to_string(car.id));
    const Eigen::Isometry3d annotated_from_exact_cam = car.cam_from_car * cam_from_exact.inverse();
    for (KeypointLabel& k : car.keypoints) {
      const double nx = rng.Normal(), ny = rng.Normal();
      if (k.vis == kVisible) {
        k.uv += options.pixel_sigma_px * Eigen::Vector2d(nx, ny);
      } else if (k.vis == kOccluded) {
        if (!camera) camera.emplace(labels.camera);
        const std::optional<Eigen::Vector3d> ray = camera->PixelRay(k.uv.x(), k.uv.y());
        if (!ray) continue;
        const Eigen::Vector3d moved = annotated_from_exact_cam * (*ray * k.depth_m);
        const Projection p = camera->Project(moved);
        if (!p.in_front || !p.in_model) continue;
        k.uv = p.uv;
        k.depth_m = moved.z();
      }
    }
  }
  return labels;
}

}  // namespace sparksim
