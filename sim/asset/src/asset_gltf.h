// glTF 2.0 / GLB reading through tinygltf (private to sparksim_asset; WriteCarAssetGltf is the
// public writer in asset.h).
//
// What is read:
// - The default scene (scene 0 when none is marked; every root node when the file has no
//   scene), depth first in node order, with each node's transform (matrix, or translation *
//   rotation * scale) composed as parent * child in double precision.
// - Every primitive of mode TRIANGLES (indexed with u8/u16/u32 indices, or non-indexed) with a
//   float VEC3 POSITION attribute, byteStride respected. Other modes are skipped; a file with
//   no triangles at all is an error. Each primitive becomes one MeshPart named after its node
//   (suffixed _1, _2, ... by primitive index when the node's mesh has several primitives; the
//   mesh name, or part_<i>, when the node has no name). Its vertices are the ones its
//   triangles use, in first-use order. A transform with negative determinant flips the
//   winding back to counter-clockwise.
// - Materials: all of the file's materials in file order (name, baseColorFactor rgb (linear),
//   metallicFactor, roughnessFactor; textures are ignored), plus one "default" Material{} for
//   primitives without a material.
// - Keypoints: nodes named kp_<keypoint name>; the keypoint is the node's world position (its
//   global transform applied to the origin). A keypoint node's own mesh, if any, is a marker
//   and not part of the car.
// - The asset name: the scene's name, else the name of its single root node, else the file
//   stem.
// Coordinates are mapped from glTF axes to the vehicle frame (VehicleFromGltf) and multiplied
// by options.scale. Malformed files, missing, duplicate or unknown keypoint nodes and
// non-finite vertices are InputErrors naming the file and the node; FinalizeCarAsset (called
// by LoadCarAsset) checks the rest.
#pragma once

#include <string>

#include "sparksim/asset/asset.h"

namespace sparksim::internal {

CarAsset ReadCarAssetGltf(const std::string& path, const AssetLoadOptions& options);

}  // namespace sparksim::internal
