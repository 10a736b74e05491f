// A stage: one track scene and one car asset made ready to render and label. It owns the
// static geometry (built once), the Embree world (the car mesh instanced per car), the
// shading tables and the lighting; a frame only moves the cars.
#pragma once

#include <memory>
#include <optional>
#include <vector>

#include "sparksim/asset/asset.h"
#include "sparksim/geometry/trajectory.h"
#include "sparksim/io/camera_io.h"
#include "sparksim/render/renderer.h"
#include "sparksim/render/world.h"
#include "sparksim/scene/frame_plan.h"
#include "sparksim/scene/track.h"
#include "sparksim/scene/track_geometry.h"

namespace sparksim {

struct StageOptions {
  TrackGeometryOptions geometry;
  WorldOptions world;

  void Check() const;
};

// A car placed on the stage.
struct CarPlacement {
  CarPlacement() = default;
  CarPlacement(const Eigen::Isometry3d& world_from_car,
               std::optional<Eigen::Vector3f> livery = std::nullopt,
               std::optional<PoseTrajectory> motion = std::nullopt)
      : world_from_car(world_from_car), livery(std::move(livery)), motion(std::move(motion)) {}

  Eigen::Isometry3d world_from_car = Eigen::Isometry3d::Identity();  // at the timestamp
  std::optional<Eigen::Vector3f> livery;  // replaces the asset's `livery_primary` colour
  // Its poses over the frame's window when it moves (World::SetCars); unset: at rest.
  std::optional<PoseTrajectory> motion;
};

class Stage {
 public:
  Stage(Scene scene, CarAsset car, const StageOptions& options = {});
  // A stage on the same scene and car that shares `other`'s track geometry and BVHs (built
  // once) and places cars of its own: one stage per thread.
  struct ShareGeometry {};
  Stage(const Stage& other, ShareGeometry);

  const Scene& scene() const { return scene_; }
  const CarAsset& car() const { return car_; }
  const StaticGeometry& geometry() const { return *geometry_; }
  const World& world() const { return world_; }
  const ShadingTables& shading() const { return shading_; }
  // Each static material's texture by its role (ShadingTables::static_texture when the scene
  // has textures on; a frame's appearance may turn them on).
  const std::vector<std::uint8_t>& texture_roles() const { return texture_roles_; }
  const Lighting& lighting() const { return lighting_; }

  void SetCars(const std::vector<CarPlacement>& cars);

  // The pose of a car standing on the track at (s, d), turned by `yaw` about the surface
  // normal relative to the direction of travel (banking and grade included).
  Eigen::Isometry3d WorldFromCarOnTrack(double s, double d, double yaw) const;

 private:
  Scene scene_;
  CarAsset car_;
  std::shared_ptr<const StaticGeometry> geometry_;  // shared by the stages made from this one
  World world_;
  ShadingTables shading_;
  std::vector<ShadingMaterial> car_materials_;  // the asset's own
  int livery_material_ = -1;                    // index of `livery_primary`, if any
  std::vector<std::uint8_t> texture_roles_;     // per static material
  Lighting lighting_;
};

// Stages for parallel work over several scenes: for each scene, one stage built on first use
// (its track geometry and BVHs, once for all threads) and, for each thread, a stage sharing it
// that places the thread's own cars. Local() is safe to call from any thread.
class StagePool {
 public:
  StagePool(const std::vector<Scene>& scenes, const CarAsset& car);
  ~StagePool();
  StagePool(const StagePool&) = delete;
  StagePool& operator=(const StagePool&) = delete;

  // Builds every scene's shared stage now, the scenes in parallel (else each is built by the
  // first Local() that asks for it).
  void BuildAll();
  // The calling thread's stage for scene `scene` (an index into the constructor's list).
  Stage& Local(int scene);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Lighting of a scene (sun, sky, haze; at night its floodlights) for the renderer; the second
// form with another sun, the third also by day or at night (`night`: as if the scene had a
// night: block, its own settings or their defaults).
Lighting LightingFromScene(const Scene& scene);
Lighting LightingFromScene(const Scene& scene, const Sun& sun);
Lighting LightingFromScene(const Scene& scene, const Sun& sun, bool night);
// The same under another sky (its model, turbidity and shading model in place of the scene's).
Lighting LightingFromScene(const Scene& scene, const Sun& sun, bool night, const Sky& sky);

// A FramePlan realised on a stage: the cars are set, the poses and the light are known.
struct PlacedFrame {
  Eigen::Isometry3d world_from_ego = Eigen::Isometry3d::Identity();  // at the timestamp
  Eigen::Isometry3d world_from_cam = Eigen::Isometry3d::Identity();  // at the timestamp
  PoseTrajectory world_from_cam_motion;  // over the window (one pose when the ego is at rest)
  std::vector<CarPlacement> cars;
  Lighting lighting;
  // The shading tables of a frame with its own appearance (FramePlan::appearance: its
  // textures); null: the stage's.
  std::shared_ptr<const ShadingTables> shading;
};

// Poses sampled over a window that is not a still: kMotionSamples equally spaced times from
// start_s to end_s (the ray tracer's motion-blur time steps).
inline constexpr int kMotionSamples = 9;

// Places the plan's ego and cars on `stage` (Stage::SetCars) with the camera mounted on the
// ego car: world_from_cam = world_from_ego * camera.vehicle_from_cam. Over a window that is
// not a still, every car with a non-zero rate and the camera (when the ego moves) get their
// poses at kMotionSamples times (FramePlan: constant rates in track coordinates, on the
// track's surface). Throws std::out_of_range for a car off an open track.
PlacedFrame PlaceFrame(Stage& stage, const FramePlan& plan, const CameraConfig& camera);

}  // namespace sparksim
