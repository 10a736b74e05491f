#include "sparksim/asset/wheels.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <string_view>

namespace sparksim {
namespace {

// The wheel a part belongs to, from its name ("" for none).
std::string WheelOfPart(std::string_view part) {
  for (std::string_view prefix : {"tyre_", "tire_", "rim_", "spokes_", "hub_", "wheel_"}) {
    if (part.size() > prefix.size() && part.substr(0, prefix.size()) == prefix) {
      return std::string(part.substr(prefix.size()));
    }
  }
  return {};
}

// A wheel's side view may differ from a circle by this share of its diameter; it must come
// down to this share of its height above the ground.
constexpr double kRoundTolerance = 0.1;
constexpr double kGroundTolerance = 0.05;

// The distance rolled at time t, linear between samples (as the translation is).
double RolledAt(const std::vector<double>& times, const std::vector<double>& rolled, double t) {
  if (!(t > times.front())) return rolled.front();
  if (!(t < times.back())) return rolled.back();
  const std::size_t i =
      static_cast<std::size_t>(std::upper_bound(times.begin(), times.end(), t) - times.begin()) - 1;
  const double f = (t - times[i]) / (times[i + 1] - times[i]);
  return rolled[i] + f * (rolled[i + 1] - rolled[i]);
}

}  // namespace

std::vector<Wheel> FindWheels(const CarAsset& asset) {
  std::map<std::string, std::vector<const MeshPart*>> groups;
  for (const MeshPart& part : asset.parts) {
    std::string name = WheelOfPart(part.name);
    if (!name.empty()) groups[std::move(name)].push_back(&part);
  }
  std::vector<Wheel> wheels;
  for (const auto& [name, parts] : groups) {
    Wheel wheel;
    wheel.name = name;
    Eigen::AlignedBox3d box;
    for (const MeshPart* part : parts) {
      for (std::uint32_t t = part->first_triangle; t < part->first_triangle + part->num_triangles;
           ++t) {
        wheel.triangles.push_back(t);
        for (int k = 0; k < 3; ++k) {
          box.extend(asset.mesh.vertices[asset.mesh.triangles[t][k]].cast<double>());
        }
      }
    }
    if (box.isEmpty()) continue;
    const Eigen::Vector3d size = box.sizes();
    const double diameter = std::max(size.x(), size.z());
    if (!(diameter > 0.0) || std::abs(size.x() - size.z()) > kRoundTolerance * diameter ||
        box.min().z() > kGroundTolerance * size.z()) {
      continue;
    }
    std::sort(wheel.triangles.begin(), wheel.triangles.end());
    wheel.hub = box.center();
    wheel.radius = 0.5 * size.z();
    wheels.push_back(std::move(wheel));
  }
  return wheels;
}

std::vector<double> DistanceRolled(const PoseTrajectory& world_from_car) {
  const std::vector<double>& times = world_from_car.times();
  const std::vector<Eigen::Isometry3d>& poses = world_from_car.poses();
  const std::size_t n = times.size();
  std::vector<double> rolled(n, 0.0);
  for (std::size_t k = 0; k + 1 < n; ++k) {
    const Eigen::Vector3d heading =
        (poses[k].linear().col(0) + poses[k + 1].linear().col(0)).normalized();
    rolled[k + 1] = rolled[k] + (poses[k + 1].translation() - poses[k].translation()).dot(heading);
  }
  const double at_timestamp = RolledAt(times, rolled, 0.0);
  for (double& r : rolled) r -= at_timestamp;
  return rolled;
}

PoseTrajectory WorldFromWheel(const PoseTrajectory& world_from_car, const Wheel& wheel,
                              double max_step_rad) {
  const Eigen::Isometry3d car_from_hub(Eigen::Translation3d(wheel.hub));
  if (!world_from_car.moving()) return PoseTrajectory(world_from_car.At(0.0) * car_from_hub);
  const std::vector<double>& times = world_from_car.times();
  const std::size_t n = times.size();
  const std::vector<double> rolled = DistanceRolled(world_from_car);
  double largest_step = 0.0;
  for (std::size_t k = 0; k + 1 < n; ++k) {
    largest_step = std::max(largest_step, std::abs(rolled[k + 1] - rolled[k]));
  }
  const int refine =
      std::max(1, static_cast<int>(std::ceil(largest_step / wheel.radius / max_step_rad)));
  std::vector<double> wheel_times;
  std::vector<Eigen::Isometry3d> wheel_poses;
  wheel_times.reserve((n - 1) * refine + 1);
  wheel_poses.reserve((n - 1) * refine + 1);
  for (std::size_t k = 0; k < n; ++k) {
    for (int j = 0; j < (k + 1 < n ? refine : 1); ++j) {
      const double t = j == 0
                           ? times[k]
                           : times[k] + (times[k + 1] - times[k]) * j / static_cast<double>(refine);
      const double turn = RolledAt(times, rolled, t) / wheel.radius;
      wheel_times.push_back(t);
      wheel_poses.push_back(world_from_car.At(t) * car_from_hub *
                            Eigen::AngleAxisd(turn, Eigen::Vector3d::UnitY()));
    }
  }
  return PoseTrajectory(std::move(wheel_times), std::move(wheel_poses));
}

}  // namespace sparksim
