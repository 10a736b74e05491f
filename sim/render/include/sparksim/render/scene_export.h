// Export of one frame (track, cars, camera, sun) as glTF 2.0, so that the frame can be
// opened in Blender or any glTF viewer.
//
// Axes: like the car asset, the file uses glTF axes (+Y up): a world point (x, y, z) is
// written as (y, z, x) (GltfFromVehicle applied to world points; A below is that
// permutation), so Blender shows the world's z up.
//
// Contents (node names are fixed; scripts may rely on them):
// - "track": one child node "track_<material>" per scene material with triangles, each with
//   one mesh of one primitive; the static geometry's vertices in world coordinates (glTF
//   axes). Materials are metallic-roughness: baseColorFactor = SceneMaterial::base_color
//   (linear RGB), roughnessFactor = SceneMaterial::roughness, metallicFactor 0.
// - The car mesh once: one glTF mesh named after the asset with one primitive per MeshPart
//   and the asset's materials. A car with a livery override gets its own mesh sharing the
//   same accessors, whose `livery_primary` primitives use a copy of that material with the
//   livery colour ("livery_primary_car_<id>").
// - "car_<id>" (ids 1..N in `cars` order): matrix = A * world_from_car * A^-1; children
//   "car_<id>_mesh" (the car mesh) and one empty "car_<id>_kp_<name>" per keypoint, in label
//   order, translated to the keypoint (vehicle frame in glTF axes). extras: id,
//   world_from_car (4x4 row-major, world frame), livery (linear RGB, when overridden).
// - "camera": a perspective camera with yfov = 2 atan(height / (2 fy)), aspectRatio =
//   width / height, znear kCameraZnear, zfar kCameraZfar. glTF cameras look down their local
//   -Z with +Y up, the camera frame is OpenCV's (x right, y down, z forward), so the node's
//   matrix is A * world_from_cam * diag(1, -1, -1). glTF has no lens distortion and no
//   principal point offset: extras hold name, width, height, K (3x3 row-major), dist
//   (OpenCV order), world_from_cam and vehicle_from_cam (4x4 row-major).
// - "sun": a KHR_lights_punctual directional light (colour and intensity of Scene::sun; 0 at
//   night) whose local -Z points along -Sun::DirectionToSun(), placed above the track.
// - At night (the stage's Lighting::night, a scene's night: block): "floodlights", one child
//   "floodlight_<k>" per floodlight, a KHR_lights_punctual spot (cone angles of its inner and
//   outer cones, intensity I / pi in the sun's units, colour I's) shining down its local -Z.
// - Materials as the renderer shades them: KHR_materials_clearcoat where it has a clear coat
//   (the livery paint), and emissiveFactor (with KHR_materials_emissive_strength above 1)
//   where it gives off light (lit lamp heads and rain lights at night).
// - asset.generator "sparksim"; the root object and the scene carry the same extras: scene
//   (name), seed (a number, or a decimal string when above 2^31 - 1), world_from_ego and
//   world_from_cam (4x4 row-major, world frame), and ego {s, d, yaw_deg} when known.
// The bytes depend only on the inputs.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "sparksim/io/camera_io.h"
#include "sparksim/render/stage.h"

namespace sparksim {

inline constexpr double kCameraZnear = 0.05;   // m, near plane of the exported camera
inline constexpr double kCameraZfar = 2000.0;  // m, far plane of the exported camera

// Where the ego car stands in track coordinates (recorded in the extras only).
struct EgoOnTrack {
  double s = 0.0;    // m
  double d = 0.0;    // m, positive left
  double yaw = 0.0;  // rad, relative to the direction of travel
};

struct SceneExportOptions {
  std::uint64_t seed = 0;                  // recorded in the extras
  std::optional<EgoOnTrack> ego_on_track;  // recorded in the extras when set
};

// Writes the frame as glTF (.gltf, buffer embedded) or GLB (.glb), chosen by the extension
// of `path`, atomically. `camera` gives the intrinsics and the mount (vehicle_from_cam, for
// the ego pose in the extras); `cars` are the placements the frame uses (Stage does not keep
// them). Throws InputError for another extension or a non-finite pose, std::runtime_error
// when the file cannot be written.
void ExportSceneGltf(const Stage& stage, const CameraConfig& camera,
                     const Eigen::Isometry3d& world_from_cam, const std::vector<CarPlacement>& cars,
                     const std::string& path, const SceneExportOptions& options = {});

}  // namespace sparksim
