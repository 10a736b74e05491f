// The car asset: one triangle mesh in the vehicle frame, its parts and materials, the 9
// keypoints and the box dimensions.
//
// Vehicle frame (ISO 8855, DESIGN.md): x forward, y left, z up, metres; origin at the bottom
// centre of the car's 3D box (ground contact plane, box centre in x and y).
//
// Loading:
// - glTF / GLB (tinygltf): meshes under the default scene with their node transforms,
//   base-colour materials, and keypoints as nodes named `kp_<name>`. The file uses glTF axes
//   (+Y up, +Z forward, +X left); the loader maps them to the vehicle frame
//   (vehicle x = glTF z, y = glTF x, z = glTF y).
// - Every other mesh format assimp reads (OBJ, STL, PLY, FBX, ...): with a sidecar
//   `keypoints.yaml` beside the mesh (or given explicitly); see docs/asset.md for its keys.
// Loaders do not move the mesh: the file must already put the origin at the bottom centre of
// the car's box (within 2 cm), or AssetLoadOptions::recentre must be set (CLI `--recentre`),
// which translates mesh and keypoints so that it does.
// Bad input (missing or duplicate keypoints, empty or degenerate meshes, NaN vertices, a car
// larger than 20 m, a mesh off the origin convention) is an InputError naming the file.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sparksim/geometry/keypoints.h"

namespace sparksim {

// A base-colour material (glTF metallic-roughness, no textures).
struct Material {
  std::string name;
  Eigen::Vector3f base_color = Eigen::Vector3f(0.8f, 0.8f, 0.8f);  // linear RGB, 0..1
  float metallic = 0.0f;
  float roughness = 0.5f;

  bool operator==(const Material&) const = default;
};

// A named, contiguous range of the mesh's triangles drawn with one material.
struct MeshPart {
  std::string name;
  int material = 0;  // index into CarAsset::materials
  std::uint32_t first_triangle = 0;
  std::uint32_t num_triangles = 0;

  bool operator==(const MeshPart&) const = default;
};

struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices;   // vehicle frame, metres
  std::vector<Eigen::Vector3i> triangles;  // counter-clockwise seen from outside

  bool operator==(const TriangleMesh&) const = default;
};

// Outer dimensions of the car's 3D box, metres.
struct CarDimensions {
  double length = 0.0;  // along vehicle x
  double width = 0.0;   // along vehicle y
  double height = 0.0;  // along vehicle z

  bool operator==(const CarDimensions&) const = default;
};

struct CarAsset {
  std::string name;
  TriangleMesh mesh;
  std::vector<MeshPart> parts;  // cover the triangles in order, without gaps
  std::vector<Material> materials;
  std::array<Eigen::Vector3d, kNumKeypoints> keypoints;  // vehicle frame, label order
  CarDimensions dims;                                    // of the mesh's bounding box

  bool operator==(const CarAsset&) const = default;
};

struct AssetLoadOptions {
  // Multiplies every coordinate (e.g. 0.001 for CAD exported in millimetres).
  double scale = 1.0;
  // Sidecar with the keypoints for non-glTF meshes; empty: `keypoints.yaml` beside the mesh.
  std::string keypoints_yaml;
  // Largest plausible car extent, metres; a larger mesh is refused (probably millimetres).
  double max_extent_m = 20.0;
  // Translate mesh and keypoints so that the bottom centre of the mesh's box is the origin.
  // When false, a mesh whose box bottom is off z = 0 or whose box centre is off x = y = 0 by
  // more than 2 cm is refused (the vehicle-frame convention, DESIGN.md).
  bool recentre = false;

  void Check() const;
};

// Loads a car asset (format chosen by extension). Throws InputError on bad input.
CarAsset LoadCarAsset(const std::string& path, const AssetLoadOptions& options = {});

// Writes `asset` as glTF (.gltf, embedded buffer) or GLB (.glb), glTF axes, atomically. Each
// part becomes a node with its own mesh and material; each keypoint a node `kp_<name>`.
// The output is deterministic: the same asset gives the same bytes.
void WriteCarAssetGltf(const CarAsset& asset, const std::string& path);

// Bounding box of the mesh's vertices.
Eigen::AlignedBox3d MeshBounds(const TriangleMesh& mesh);

// Checks the asset and sets `asset.dims` from the mesh bounds: parts cover the triangles in
// order without gaps, material and vertex indices are valid, the mesh is non-empty, finite,
// not degenerate and at most `options.max_extent_m` large, its box bottom centre is the
// origin (within 2 cm; with `options.recentre` the mesh and keypoints are translated there
// first), and the keypoints are finite and inside the box enlarged by 5 cm. Does not apply
// `options.scale`. Throws InputError (naming `source`) on the first violation.
void FinalizeCarAsset(CarAsset& asset, const std::string& source,
                      const AssetLoadOptions& options = {});

// The axis change between glTF axes (+X left, +Y up, +Z forward) and the vehicle frame.
inline Eigen::Vector3d VehicleFromGltf(const Eigen::Vector3d& p) { return {p.z(), p.x(), p.y()}; }
inline Eigen::Vector3d GltfFromVehicle(const Eigen::Vector3d& p) { return {p.y(), p.z(), p.x()}; }

// The asset summary printed by `sparksim asset info`: dims, keypoints (vehicle frame),
// triangle and vertex counts, parts with their materials and triangle counts. JSON text.
std::string AssetInfoJson(const CarAsset& asset);

}  // namespace sparksim
