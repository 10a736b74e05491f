#include "sparksim/stage.h"

#include <stdexcept>

namespace sparksim {

void StageOptions::Check() const {
  geometry.Check();
  world.Check();
}

Lighting LightingFromScene(const Scene& scene) { return LightingFromScene(scene, scene.sun); }

Lighting LightingFromScene(const Scene& scene, const Sun& sun) {
  Lighting l;
  l.sun_direction = sun.DirectionToSun().cast<float>();
  l.sun_radiance = sun.color * sun.intensity;
  l.sun_angular_radius = static_cast<float>(0.5 * sun.angular_diameter);
  l.sky_zenith = scene.sky.zenith_color * scene.sky.intensity;
  l.sky_horizon = scene.sky.horizon_color * scene.sky.intensity;
  l.ground_below_horizon = scene.ground.color * 0.5f;
  l.haze_per_m = scene.sky.haze_density;
  return l;
}

Stage::Stage(Scene scene, CarAsset car, const StageOptions& options)
    : scene_(std::move(scene)),
      car_(std::move(car)),
      geometry_(BuildTrackGeometry(scene_, options.geometry)),
      world_(geometry_.mesh, car_.mesh, options.world),
      lighting_(LightingFromScene(scene_)) {
  options.Check();
  for (const SceneMaterial& m : geometry_.materials) {
    shading_.static_materials.push_back(
        ShadingMaterial::FromPbr(m.base_color, 0.08f * m.specular, m.roughness));
  }
  shading_.static_triangle_material = geometry_.triangle_material;
  for (std::size_t i = 0; i < car_.materials.size(); ++i) {
    const Material& m = car_.materials[i];
    car_materials_.push_back(
        ShadingMaterial::FromMetallicRoughness(m.base_color, m.metallic, m.roughness));
    if (m.name == "livery_primary") livery_material_ = static_cast<int>(i);
  }
  shading_.car_triangle_material.assign(car_.mesh.triangles.size(), 0);
  for (const MeshPart& part : car_.parts) {
    for (std::uint32_t t = 0; t < part.num_triangles; ++t) {
      shading_.car_triangle_material[part.first_triangle + t] =
          static_cast<std::uint16_t>(part.material);
    }
  }
  shading_.car_materials = {car_materials_};
}

void Stage::SetCars(const std::vector<CarPlacement>& cars) {
  std::vector<Eigen::Isometry3d> poses;
  shading_.car_materials.clear();
  for (const CarPlacement& c : cars) {
    poses.push_back(c.world_from_car);
    std::vector<ShadingMaterial> materials = car_materials_;
    if (c.livery && livery_material_ >= 0) {
      const Material& m = car_.materials[livery_material_];
      materials[livery_material_] =
          ShadingMaterial::FromMetallicRoughness(*c.livery, m.metallic, m.roughness);
    }
    shading_.car_materials.push_back(std::move(materials));
  }
  if (shading_.car_materials.empty()) shading_.car_materials = {car_materials_};
  world_.SetCars(poses);
}

Eigen::Isometry3d Stage::WorldFromCarOnTrack(double s, double d, double yaw) const {
  Eigen::Isometry3d pose = scene_.track.WorldFromTrack(s, d);
  pose.linear() =
      pose.linear() * Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return pose;
}

PlacedFrame PlaceFrame(Stage& stage, const FramePlan& plan, const CameraConfig& camera) {
  PlacedFrame placed;
  placed.world_from_ego = stage.WorldFromCarOnTrack(plan.ego.s, plan.ego.d, plan.ego.yaw);
  placed.world_from_cam = placed.world_from_ego * camera.vehicle_from_cam;
  for (const PlannedCar& car : plan.cars) {
    placed.cars.push_back(
        {stage.WorldFromCarOnTrack(car.pose.s, car.pose.d, car.pose.yaw), car.livery});
  }
  stage.SetCars(placed.cars);
  placed.lighting = plan.sun ? LightingFromScene(stage.scene(), *plan.sun) : stage.lighting();
  return placed;
}

}  // namespace sparksim
