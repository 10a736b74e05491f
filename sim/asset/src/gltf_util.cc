#include "sparksim/asset/gltf_util.h"

#include <algorithm>
#include <bit>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <tiny_gltf.h>

#include "sparksim/asset/asset.h"
#include "sparksim/core/file_util.h"

namespace sparksim::internal {
namespace {

static_assert(std::endian::native == std::endian::little,
              "glTF buffers are little-endian; this code copies values as they are");

template <typename T>
void Append(std::vector<unsigned char>& bytes, const T& value) {
  const auto* p = reinterpret_cast<const unsigned char*>(&value);
  bytes.insert(bytes.end(), p, p + sizeof(T));
}

int AddBufferView(tinygltf::Model& model, std::size_t offset, std::size_t length, int target) {
  tinygltf::BufferView view;
  view.buffer = 0;
  view.byteOffset = offset;
  view.byteLength = length;
  view.target = target;
  model.bufferViews.push_back(view);
  return static_cast<int>(model.bufferViews.size()) - 1;
}

}  // namespace

std::string LowerGltfExtension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

TriangleAccessors AddTriangleAccessors(tinygltf::Model& model, std::vector<unsigned char>& bytes,
                                       const std::vector<Eigen::Vector3f>& vertices,
                                       std::span<const Eigen::Vector3i> triangles) {
  // The vertices used, compacted in first-use order.
  std::vector<std::int64_t> local(vertices.size(), -1);
  std::vector<int> used;
  std::vector<std::uint32_t> indices;
  indices.reserve(3 * triangles.size());
  for (const Eigen::Vector3i& triangle : triangles) {
    for (int k = 0; k < 3; ++k) {
      const int v = triangle[k];
      if (local[v] < 0) {
        local[v] = static_cast<std::int64_t>(used.size());
        used.push_back(v);
      }
      indices.push_back(static_cast<std::uint32_t>(local[v]));
    }
  }

  TriangleAccessors out;
  tinygltf::Accessor positions;
  positions.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
  positions.type = TINYGLTF_TYPE_VEC3;
  positions.count = used.size();
  positions.minValues.assign(3, 0.0);
  positions.maxValues.assign(3, 0.0);
  const std::size_t positions_offset = bytes.size();
  for (std::size_t i = 0; i < used.size(); ++i) {
    const Eigen::Vector3f p = GltfFromVehicle(vertices[used[i]].cast<double>()).cast<float>();
    for (int k = 0; k < 3; ++k) {
      Append(bytes, p[k]);
      if (i == 0 || p[k] < positions.minValues[k]) positions.minValues[k] = p[k];
      if (i == 0 || p[k] > positions.maxValues[k]) positions.maxValues[k] = p[k];
    }
  }
  positions.bufferView = AddBufferView(model, positions_offset, bytes.size() - positions_offset,
                                       TINYGLTF_TARGET_ARRAY_BUFFER);
  model.accessors.push_back(positions);
  out.positions = static_cast<int>(model.accessors.size()) - 1;

  tinygltf::Accessor index_accessor;
  index_accessor.componentType = TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT;
  index_accessor.type = TINYGLTF_TYPE_SCALAR;
  index_accessor.count = indices.size();
  const std::size_t indices_offset = bytes.size();
  for (std::uint32_t i : indices) Append(bytes, i);
  index_accessor.bufferView = AddBufferView(model, indices_offset, bytes.size() - indices_offset,
                                            TINYGLTF_TARGET_ELEMENT_ARRAY_BUFFER);
  model.accessors.push_back(index_accessor);
  out.indices = static_cast<int>(model.accessors.size()) - 1;
  return out;
}

tinygltf::Material PbrMaterial(const std::string& name, const Eigen::Vector3f& base_color,
                               float metallic, float roughness) {
  tinygltf::Material material;
  material.name = name;
  material.pbrMetallicRoughness.baseColorFactor = {base_color.x(), base_color.y(), base_color.z(),
                                                   1.0};
  material.pbrMetallicRoughness.metallicFactor = metallic;
  material.pbrMetallicRoughness.roughnessFactor = roughness;
  return material;
}

void WriteGltfModel(const tinygltf::Model& model, const std::string& path, bool binary) {
  std::ostringstream out(std::ios::binary);
  tinygltf::TinyGLTF writer;
  if (!writer.WriteGltfSceneToStream(&model, out, /*prettyPrint=*/!binary, binary)) {
    throw std::runtime_error("cannot serialise glTF for " + path);
  }
  WriteTextAtomically(path, out.view());
}

}  // namespace sparksim::internal
