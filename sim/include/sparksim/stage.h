// A stage: one track scene and one car asset made ready to render and label. It owns the
// static geometry (built once), the Embree world (the car mesh instanced per car), the
// shading tables and the lighting; a frame only moves the cars.
#pragma once

#include <optional>
#include <vector>

#include "sparksim/asset.h"
#include "sparksim/renderer.h"
#include "sparksim/track.h"
#include "sparksim/track_geometry.h"
#include "sparksim/world.h"

namespace sparksim {

struct StageOptions {
  TrackGeometryOptions geometry;
  WorldOptions world;

  void Check() const;
};

// A car placed on the stage.
struct CarPlacement {
  Eigen::Isometry3d world_from_car = Eigen::Isometry3d::Identity();
  std::optional<Eigen::Vector3f> livery;  // replaces the asset's `livery_primary` colour
};

class Stage {
 public:
  Stage(Scene scene, CarAsset car, const StageOptions& options = {});

  const Scene& scene() const { return scene_; }
  const CarAsset& car() const { return car_; }
  const StaticGeometry& geometry() const { return geometry_; }
  const World& world() const { return world_; }
  const ShadingTables& shading() const { return shading_; }
  const Lighting& lighting() const { return lighting_; }

  void SetCars(const std::vector<CarPlacement>& cars);

  // The pose of a car standing on the track at (s, d), turned by `yaw` about the surface
  // normal relative to the direction of travel (banking and grade included).
  Eigen::Isometry3d WorldFromCarOnTrack(double s, double d, double yaw) const;

 private:
  Scene scene_;
  CarAsset car_;
  StaticGeometry geometry_;
  World world_;
  ShadingTables shading_;
  std::vector<ShadingMaterial> car_materials_;  // the asset's own
  int livery_material_ = -1;                    // index of `livery_primary`, if any
  Lighting lighting_;
};

// Lighting of a scene (sun, sky, haze) for the renderer.
Lighting LightingFromScene(const Scene& scene);

}  // namespace sparksim
