#include "sparksim/render/coverage.h"

#include <tbb/parallel_for.h>

#include <cmath>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "sparksim/io/camera_io.h"
#include "sparksim/render/world.h"

namespace sparksim {

CoverageOptions CoverageOptions::Default() {
  CoverageOptions o;
  for (int h = 0; h < 360; h += 5) o.heading_deg.push_back(h);
  o.range_m = {5, 7.5, 10, 15, 20, 30, 40, 60, 80, 100, 120};
  o.lateral_m = {-3, -2, -1, 0, 1, 2, 3};
  o.camera_height_m = {0.4, 0.66, 0.9, 1.2};
  return o;
}

void CoverageOptions::Check() const {
  const auto all = [](const std::vector<double>& v, auto ok) {
    for (double x : v) {
      if (!ok(x)) return false;
    }
    return !v.empty();
  };
  if (!all(heading_deg, [](double x) { return std::isfinite(x); })) {
    throw std::invalid_argument("coverage: heading_deg must be finite values, at least one");
  }
  if (!all(range_m, [](double x) { return x > 0.0 && x <= 1000.0; })) {
    throw std::invalid_argument("coverage: range_m must be in (0, 1000] m, at least one");
  }
  if (!all(lateral_m, [](double x) { return std::abs(x) <= 100.0; })) {
    throw std::invalid_argument("coverage: lateral_m must be within 100 m, at least one");
  }
  if (!all(camera_height_m, [](double x) { return x > 0.0 && x <= 10.0; })) {
    throw std::invalid_argument("coverage: camera_height_m must be in (0, 10] m, at least one");
  }
  if (!(std::abs(camera_pitch_rad) < 1.0)) {
    throw std::invalid_argument("coverage: camera_pitch_rad must be within 1 rad");
  }
  if (min_visible < 1 || min_visible > kNumKeypoints) {
    throw std::invalid_argument("coverage: min_visible must be in 1..9");
  }
}

std::vector<CoveragePose> MeasureCoverage(const CarAsset& car, const CameraIntrinsics& intrinsics,
                                          const LabelOptions& label_options,
                                          const CoverageOptions& options) {
  options.Check();
  TriangleMesh ground;  // flat, just below the tyres' contact
  const float g = 2000.0f, z = -0.001f;
  ground.vertices = {{-g, -g, z}, {g, -g, z}, {g, g, z}, {-g, g, z}};
  ground.triangles = {{0, 1, 2}, {0, 2, 3}};
  const World shared(ground, car.mesh);
  const Labeler labeler(car, label_options);
  const Camera camera(intrinsics);
  const std::size_t n_heading = options.heading_deg.size(), n_range = options.range_m.size(),
                    n_lateral = options.lateral_m.size(), n_height = options.camera_height_m.size();
  std::vector<CoveragePose> poses(n_heading * n_range * n_lateral * n_height);
  tbb::parallel_for(std::size_t{0}, n_height * n_lateral, [&](std::size_t block) {
    World world(shared, World::ShareGeometry{});
    const double height = options.camera_height_m[block / n_lateral];
    const double lateral = options.lateral_m[block % n_lateral];
    Eigen::Isometry3d world_from_cam = Eigen::Isometry3d::Identity();
    world_from_cam.linear() = VehicleFromCamRotation(0.0, options.camera_pitch_rad, 0.0);
    world_from_cam.translation() = Eigen::Vector3d(0.0, 0.0, height);
    for (std::size_t r = 0; r < n_range; ++r) {
      for (std::size_t h = 0; h < n_heading; ++h) {
        const double yaw = options.heading_deg[h] * std::numbers::pi / 180.0;
        Eigen::Isometry3d world_from_car = Eigen::Isometry3d::Identity();
        world_from_car.linear() =
            Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
        world_from_car.translation() = Eigen::Vector3d(options.range_m[r], lateral, 0.0);
        world.SetCars(std::vector<Eigen::Isometry3d>{world_from_car});
        const CarLabel label = labeler.Label(world, camera, world_from_cam).cars[0];
        // block = height * n_lateral + lateral: the order of the header.
        CoveragePose& pose = poses[(block * n_range + r) * n_heading + h];
        pose = {options.heading_deg[h], options.range_m[r], lateral, height,
                label.num_in_image,     label.num_visible,  0};
        for (int k = 0; k < kNumKeypoints; ++k) {
          if (label.keypoints[k].vis == kVisible) pose.visible_mask |= std::uint16_t(1u << k);
        }
      }
    }
  });
  return poses;
}

std::string CoverageCsv(const std::vector<CoveragePose>& poses, VisibilityModel model) {
  std::ostringstream out;
  out << "model,camera_height_m,range_m,lateral_m,heading_deg,in_image,visible";
  for (int k = 0; k < kNumKeypoints; ++k) out << "," << kKeypointNames[k];
  out << "\n";
  for (const CoveragePose& p : poses) {
    out << VisibilityModelName(model) << "," << p.camera_height_m << "," << p.range_m << ","
        << p.lateral_m << "," << p.heading_deg << "," << p.in_image << "," << p.visible;
    for (int k = 0; k < kNumKeypoints; ++k) out << "," << ((p.visible_mask >> k) & 1);
    out << "\n";
  }
  return out.str();
}

}  // namespace sparksim
