#include "sparksim/render/stage.h"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <numbers>
#include <stdexcept>
#include <string>
#include <string_view>

#include "sparksim/render/sky_light.h"
#include "sparksim/scene/track_geometry.h"
#include "sparksim/shading/lights.h"
#include "sparksim/shading/sky.h"

namespace sparksim {

void StageOptions::Check() const {
  geometry.Check();
  world.Check();
}

namespace {

// The radiance of a lit lamp head and of a lit rain light, times their colour: far above any
// lit surface's, so that they read as light sources (white and red) through the tone curve.
constexpr float kLampHeadRadiance = 40.0f;
constexpr float kRainLightRadiance = 25.0f;

// A car material's shading in `color`; paint (the `livery_*` materials) under a clear coat; the
// rain light lit at night when `rain_lights`.
ShadingMaterial CarMaterial(const Material& m, const Eigen::Vector3f& color, bool rain_lights) {
  ShadingMaterial s = ShadingMaterial::FromMetallicRoughness(color, m.metallic, m.roughness);
  if (m.name.rfind("livery_", 0) == 0) {
    s.clearcoat = 1.0f;
    s.clearcoat_roughness = 0.05f;
  }
  if (m.name == "rain_light" && rain_lights) {
    s.emission = kRainLightRadiance * Eigen::Vector3f(1.0f, 0.02f, 0.01f);
    s.night_only = true;
  }
  return s;
}

// The scene's floodlights as spot lights: Night::intensity on the axis, full out to 0.6 of the
// beam's half-angle, fading to none at its edge.
std::shared_ptr<const LightSampler> FloodlightSampler(const Scene& scene) {
  std::vector<SpotLight> spots;
  for (const Floodlight& f : SceneFloodlights(scene)) {
    SpotLight s;
    s.position = f.position.cast<float>();
    s.axis = f.axis.cast<float>();
    s.cos_outer = static_cast<float>(std::cos(scene.night.beam));
    s.cos_inner = static_cast<float>(std::cos(0.6 * scene.night.beam));
    s.intensity = scene.night.color * scene.night.intensity;
    spots.push_back(s);
  }
  return spots.empty() ? nullptr : std::make_shared<const LightSampler>(std::move(spots));
}

}  // namespace

Lighting LightingFromScene(const Scene& scene) { return LightingFromScene(scene, scene.sun); }

Lighting LightingFromScene(const Scene& scene, const Sun& sun) {
  return LightingFromScene(scene, sun, scene.night.on);
}

Lighting LightingFromScene(const Scene& scene, const Sun& sun, bool night) {
  return LightingFromScene(scene, sun, night, scene.sky);
}

Lighting LightingFromScene(const Scene& scene, const Sun& sun, bool night, const Sky& sky) {
  Lighting l;
  l.sun_direction = sun.DirectionToSun().cast<float>();
  l.sun_radiance = sun.color * sun.intensity;
  l.sun_angular_radius = static_cast<float>(0.5 * sun.angular_diameter);
  l.sky_zenith = sky.zenith_color * sky.intensity;
  l.sky_horizon = sky.horizon_color * sky.intensity;
  l.ground_below_horizon = scene.ground.color * 0.5f;
  l.haze_per_m = sky.haze_density;
  l.shading = sky.pbr ? ShadingModel::kPbr : ShadingModel::kFlat;
  if (night) {
    // No sun; the night's sky (Preetham's is a daylight sky), the ground below the horizon in
    // its light; the lamps lit.
    l.sun_radiance.setZero();
    l.sky_zenith = scene.night.zenith_color;
    l.sky_horizon = scene.night.horizon_color;
    l.ground_below_horizon = scene.ground.color.cwiseProduct(scene.night.horizon_color);
    l.night = true;
    l.floodlights = FloodlightSampler(scene);
  } else if (sky.preetham) {
    // Preetham's sky and its sun's colour at the scene's sun intensity (luminance); the flat
    // model sees it as its zenith and its horizon, averaged over the azimuth.
    l.sky_model = SkyModel::kPreetham;
    l.turbidity = sky.turbidity;
    SkyOptions o;
    o.turbidity = l.turbidity;
    o.sun_direction = l.sun_direction;
    o.sun_direction.z() = std::max(o.sun_direction.z(), 0.0f);
    if (o.sun_direction.norm() < 1e-6f) o.sun_direction = Eigen::Vector3f::UnitZ();
    const PreethamSky unit(o);
    const auto luminance = [](const Eigen::Vector3f& c) {
      return 0.2126f * c.x() + 0.7152f * c.y() + 0.0722f * c.z();
    };
    const float y_sun = luminance(unit.SunIrradiance());
    const float scale = y_sun > 0.0f ? luminance(l.sun_radiance) / y_sun : 0.0f;
    l.sun_radiance = unit.SunIrradiance() * scale;  // E_sun / pi, the flat model's convention
    const float sky_scale = std::numbers::pi_v<float> * scale;  // SkyLight's s
    l.sky_zenith = unit.SkyRadiance(Eigen::Vector3f::UnitZ()) * sky_scale;
    Eigen::Vector3f horizon = Eigen::Vector3f::Zero();
    constexpr int kAzimuths = 32;
    for (int k = 0; k < kAzimuths; ++k) {
      const float phi = 2.0f * std::numbers::pi_v<float> * (k + 0.5f) / kAzimuths;
      horizon += unit.SkyRadiance(Eigen::Vector3f(std::cos(phi), std::sin(phi), 0.0f));
    }
    l.sky_horizon = horizon * (sky_scale / kAzimuths);
  }
  if (l.shading == ShadingModel::kPbr) l.sky_light = BuildSkyLight(l);
  return l;
}

Stage::Stage(Scene scene, CarAsset car, const StageOptions& options)
    : scene_(std::move(scene)),
      car_(std::move(car)),
      geometry_(
          std::make_shared<const StaticGeometry>(BuildTrackGeometry(scene_, options.geometry))),
      world_(geometry_->mesh, car_.mesh, options.world, FindWheels(car_)),
      lighting_(LightingFromScene(scene_)) {
  options.Check();
  for (const SceneMaterial& m : geometry_->materials) {
    shading_.static_materials.push_back(
        ShadingMaterial::FromPbr(m.base_color, 0.08f * m.specular, m.roughness));
  }
  for (std::size_t i = 0; i < geometry_->materials.size(); ++i) {
    if (geometry_->materials[i].name.rfind("lamp_", 0) != 0) continue;  // a lamp head
    shading_.static_materials[i].emission = kLampHeadRadiance * scene_.night.color;
    shading_.static_materials[i].night_only = true;
  }
  shading_.static_triangle_material = geometry_->triangle_material;
  // A material's role is its name before the colour ("asphalt_505052": asphalt).
  for (const SceneMaterial& m : geometry_->materials) {
    const std::string_view name = m.name;
    const std::size_t cut = name.rfind('_');
    texture_roles_.push_back(static_cast<std::uint8_t>(
        TextureOfRole(cut == std::string_view::npos ? name : name.substr(0, cut))));
  }
  if (scene_.surfaces.textures) {
    shading_.static_texture = texture_roles_;
    shading_.texture.strength = scene_.surfaces.strength;
    shading_.texture.wear = scene_.surfaces.wear;
    shading_.texture.stain = scene_.surfaces.stain;
    shading_.texture.Check();
    shading_.texture_seed = scene_.surfaces.seed;
  }
  for (std::size_t i = 0; i < car_.materials.size(); ++i) {
    const Material& m = car_.materials[i];
    car_materials_.push_back(CarMaterial(m, m.base_color, scene_.night.rain_lights));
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

Stage::Stage(const Stage& other, ShareGeometry)
    : scene_(other.scene_),
      car_(other.car_),
      geometry_(other.geometry_),
      world_(other.world_, World::ShareGeometry{}),
      shading_(other.shading_),
      car_materials_(other.car_materials_),
      livery_material_(other.livery_material_),
      texture_roles_(other.texture_roles_),
      lighting_(other.lighting_) {
  shading_.car_materials = {car_materials_};
}

struct StagePool::Impl {
  std::vector<Scene> scenes;
  CarAsset car;
  std::vector<std::once_flag> built;
  std::vector<std::unique_ptr<Stage>> shared;
  tbb::enumerable_thread_specific<std::vector<std::unique_ptr<Stage>>> local;
};

StagePool::StagePool(const std::vector<Scene>& scenes, const CarAsset& car)
    : impl_(new Impl{scenes,
                     car,
                     std::vector<std::once_flag>(scenes.size()),
                     std::vector<std::unique_ptr<Stage>>(scenes.size()),
                     {}}) {}

StagePool::~StagePool() = default;

namespace {

// Builds pool.shared[i] once. Isolated: while Embree's parallel build runs, this thread takes
// none of the caller's other tasks (which could ask for the same stage and wait on it).
template <typename Impl>
void BuildShared(Impl& p, std::size_t i) {
  std::call_once(p.built[i], [&] {
    tbb::this_task_arena::isolate(
        [&] { p.shared[i] = std::make_unique<Stage>(p.scenes[i], p.car); });
  });
}

}  // namespace

void StagePool::BuildAll() {
  tbb::parallel_for(std::size_t{0}, impl_->scenes.size(),
                    [&](std::size_t i) { BuildShared(*impl_, i); });
}

Stage& StagePool::Local(int scene) {
  Impl& p = *impl_;
  const auto i = static_cast<std::size_t>(scene);
  if (i >= p.scenes.size()) throw std::out_of_range("StagePool: no scene " + std::to_string(scene));
  std::vector<std::unique_ptr<Stage>>& mine = p.local.local();
  if (mine.empty()) mine.resize(p.scenes.size());
  if (!mine[i]) {
    BuildShared(p, i);
    mine[i] = std::make_unique<Stage>(*p.shared[i], Stage::ShareGeometry{});
  }
  return *mine[i];
}

void Stage::SetCars(const std::vector<CarPlacement>& cars) {
  std::vector<Eigen::Isometry3d> poses;
  shading_.car_materials.clear();
  bool moving = false;
  for (const CarPlacement& c : cars) {
    poses.push_back(c.world_from_car);
    moving = moving || c.motion.has_value();
    std::vector<ShadingMaterial> materials = car_materials_;
    if (c.livery && livery_material_ >= 0) {
      const Material& m = car_.materials[livery_material_];
      materials[livery_material_] = CarMaterial(m, *c.livery, scene_.night.rain_lights);
    }
    shading_.car_materials.push_back(std::move(materials));
  }
  if (shading_.car_materials.empty()) shading_.car_materials = {car_materials_};
  if (!moving) {
    world_.SetCars(poses);
    return;
  }
  std::vector<PoseTrajectory> motions;
  for (const CarPlacement& c : cars) {
    motions.push_back(c.motion ? *c.motion : PoseTrajectory(c.world_from_car));
  }
  world_.SetCars(motions);
}

Eigen::Isometry3d Stage::WorldFromCarOnTrack(double s, double d, double yaw) const {
  Eigen::Isometry3d pose = scene_.track.WorldFromTrack(s, d);
  pose.linear() =
      pose.linear() * Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return pose;
}

namespace {

// The poses over `window` of a car at `pose` moving at `rate`; unset when it does not move
// within it.
std::optional<PoseTrajectory> MotionOnTrack(const Stage& stage, const CarOnTrack& pose,
                                            const CarOnTrackRate& rate, const TimeWindow& window) {
  if (window.still() || rate.at_rest()) return std::nullopt;
  std::vector<double> times;
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < kMotionSamples; ++i) {
    const double f = i / (kMotionSamples - 1.0);
    const double t = window.start_s * (1.0 - f) + window.end_s * f;  // both ends exact
    const CarOnTrack at = CarOnTrackAt(pose, rate, t);
    times.push_back(t);
    poses.push_back(stage.WorldFromCarOnTrack(at.s, at.d, at.yaw));
  }
  return PoseTrajectory(std::move(times), std::move(poses));
}

}  // namespace

PlacedFrame PlaceFrame(Stage& stage, const FramePlan& plan, const CameraConfig& camera) {
  plan.window.Check();
  PlacedFrame placed;
  placed.world_from_ego = stage.WorldFromCarOnTrack(plan.ego.s, plan.ego.d, plan.ego.yaw);
  placed.world_from_cam = placed.world_from_ego * camera.vehicle_from_cam;
  const std::optional<PoseTrajectory> ego_motion =
      MotionOnTrack(stage, plan.ego, plan.ego_rate, plan.window);
  placed.world_from_cam_motion =
      ego_motion ? *ego_motion * camera.vehicle_from_cam : PoseTrajectory(placed.world_from_cam);
  for (const PlannedCar& car : plan.cars) {
    placed.cars.push_back({stage.WorldFromCarOnTrack(car.pose.s, car.pose.d, car.pose.yaw),
                           car.livery, MotionOnTrack(stage, car.pose, car.rate, plan.window)});
  }
  stage.SetCars(placed.cars);
  // The frame's light: the stage's, unless the plan sets its own sun, night or look (its
  // shading model and sky, and its textures in a copy of the stage's tables).
  const Scene& scene = stage.scene();
  Sky sky = scene.sky;
  if (plan.appearance) {
    sky.pbr = sky.preetham = plan.appearance->pbr;
    sky.turbidity = plan.appearance->turbidity;
    auto shading = std::make_shared<ShadingTables>(stage.shading());
    shading->static_texture =
        plan.appearance->textures ? stage.texture_roles() : std::vector<std::uint8_t>{};
    shading->texture_seed = plan.appearance->texture_seed;
    placed.shading = std::move(shading);
  }
  placed.lighting = plan.sun || plan.night || plan.appearance
                        ? LightingFromScene(scene, plan.sun ? *plan.sun : scene.sun,
                                            plan.night || scene.night.on, sky)
                        : stage.lighting();
  return placed;
}

}  // namespace sparksim
