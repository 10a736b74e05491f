// Mesh formats other than glTF (OBJ, STL, PLY, FBX, ...) through assimp, with the keypoints
// in a sidecar YAML file (private to sparksim_asset; docs/asset.md mirrors this comment).
//
// The mesh is imported with aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
// aiProcess_SortByPType (points and lines dropped) and nothing that reorders it. The node
// hierarchy is walked depth first with each node's transform (parent * child, double). Each
// (node, mesh) pair becomes one MeshPart named after the node (suffixed _1, _2, ... when the
// node holds several meshes; the mesh name, or part_<i>, when the node has no name), with the
// vertices its triangles use in first-use order. Materials are all of the scene's materials in
// order: name, base colour (AI_MATKEY_BASE_COLOR, else AI_MATKEY_COLOR_DIFFUSE), metallic and
// roughness factors when present.
//
// Sidecar `keypoints.yaml` (default: beside the mesh; AssetLoadOptions::keypoints_yaml, CLI
// `--keypoints`, to use another file). Read strictly: an unknown key is an error naming the
// file, line and key.
//
//   axes: gltf       # gltf (+Y up, +Z forward, +X left; the default) or vehicle
//                    # (x forward, y left, z up): the axes of the mesh file
//   scale: 1.0       # optional, default 1; multiplies mesh and keypoints (on top of
//                    # AssetLoadOptions::scale, CLI --scale)
//   keypoints:       # all 9 required, [x, y, z] in the mesh's axes and units
//     wheel_front_left: [0.895, 0.31, 1.7165]
//     wheel_front_right: [-0.895, 0.31, 1.7165]
//     wheel_rear_left: [0.95, 0.31, -1.3985]
//     wheel_rear_right: [-0.95, 0.31, -1.3985]
//     top_camera: [0.0, 0.96, -0.35]
//     front_wing_left: [0.9, 0.25, 2.6]
//     front_wing_right: [-0.9, 0.25, 2.6]
//     rear_wing_left: [0.475, 0.95, -2.6]
//     rear_wing_right: [-0.475, 0.95, -2.6]
//
// "The mesh's axes and units" are those of the mesh's world coordinates, i.e. after the
// file's node transforms: the coordinates a viewer shows.
#pragma once

#include <array>
#include <string>

#include <Eigen/Core>

#include "sparksim/asset/asset.h"

namespace sparksim::internal {

struct KeypointSidecar {
  bool vehicle_axes = false;  // false: glTF axes
  double scale = 1.0;
  std::array<Eigen::Vector3d, kNumKeypoints> keypoints;  // file axes and units, label order
};

// Parses a keypoints.yaml (format above). Throws InputError on any deviation.
KeypointSidecar ReadKeypointSidecar(const std::string& path);

// Loads a mesh through assimp with its sidecar; vehicle frame, scaled. Does not finalize.
CarAsset ReadCarAssetAssimp(const std::string& path, const AssetLoadOptions& options);

}  // namespace sparksim::internal
