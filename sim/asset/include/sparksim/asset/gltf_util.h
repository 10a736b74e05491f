// glTF writing helpers shared by the car asset writer (asset_gltf.cc) and the scene export
// (sim/render/src/scene_export.cc); internal to the simulator. All geometry goes into one
// buffer (buffer 0), little-endian, positions as float VEC3 in glTF axes and indices as uint32.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

// Declared only: asset_gltf.cc includes <tiny_gltf.h> with the implementation, and a second
// inclusion there would define it twice. Users include <tiny_gltf.h> themselves.
namespace tinygltf {
class Model;
struct Material;
}  // namespace tinygltf

namespace sparksim::internal {

// The extension of `path`, lower case, with the dot (".glb").
std::string LowerGltfExtension(const std::string& path);

// The accessors of one triangle primitive.
struct TriangleAccessors {
  int positions = -1;  // float VEC3 with min and max
  int indices = -1;    // uint32 SCALAR
};

// Appends the vertices `triangles` use (compacted in first-use order and mapped from the
// vehicle or world frame to glTF axes by GltfFromVehicle) and the triangles' indices to
// `bytes`, the data of buffer 0, adding one bufferView and one accessor for each (positions
// first). `triangles` index into `vertices`; they are not checked.
TriangleAccessors AddTriangleAccessors(tinygltf::Model& model, std::vector<unsigned char>& bytes,
                                       const std::vector<Eigen::Vector3f>& vertices,
                                       std::span<const Eigen::Vector3i> triangles);

// A metallic-roughness material with a linear RGB base colour (alpha 1), no textures.
tinygltf::Material PbrMaterial(const std::string& name, const Eigen::Vector3f& base_color,
                               float metallic, float roughness);

// Serialises `model` to `path` atomically: GLB when `binary`, else pretty-printed glTF with
// the buffer embedded. Throws std::runtime_error when the file cannot be written.
void WriteGltfModel(const tinygltf::Model& model, const std::string& path, bool binary);

}  // namespace sparksim::internal
