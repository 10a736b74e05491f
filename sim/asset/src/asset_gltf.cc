// glTF / GLB reading and writing. The only translation unit with the tinygltf implementation.
#define TINYGLTF_IMPLEMENTATION
#include "asset_gltf.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <optional>
#include <span>
#include <stdexcept>
#include <vector>

#include <tiny_gltf.h>

#include "sparksim/asset/gltf_util.h"
#include "sparksim/core/error.h"

namespace sparksim {
namespace {

static_assert(std::endian::native == std::endian::little,
              "glTF buffers are little-endian; this code copies them as they are");

constexpr char kKeypointPrefix[] = "kp_";

std::string ExpectedKeypointNodes() {
  std::string out;
  for (int i = 0; i < kNumKeypoints; ++i) {
    if (i > 0) out += ", ";
    out += kKeypointPrefix + std::string(kKeypointNames[i]);
  }
  return out;
}

// Tinygltf calls this for embedded images: textures are not part of the car asset.
bool IgnoreImage(tinygltf::Image*, const int, std::string*, std::string*, int, int,
                 const unsigned char*, int, void*) {
  return true;
}

// ---------------------------------------------------------------------------------------------
// Reading.

// A validated, strided view of an accessor's elements inside its buffer.
struct AccessorView {
  const unsigned char* data = nullptr;
  std::size_t stride = 0;
  std::size_t count = 0;
  int component_type = 0;
};

class GltfReader {
 public:
  GltfReader(const tinygltf::Model& model, const std::string& path, double scale)
      : model_(model), path_(path), scale_(scale), on_path_(model.nodes.size(), false) {}

  CarAsset Read() {
    // Compressed or quantized geometry is not float POSITION data.
    for (const char* extension :
         {"KHR_draco_mesh_compression", "EXT_meshopt_compression", "KHR_mesh_quantization"}) {
      const auto& used = model_.extensionsUsed;
      if (std::find(used.begin(), used.end(), extension) != used.end()) {
        Fail(extension, std::string("glTF extension ") + extension +
                            " is not supported; export the mesh without compression");
      }
    }
    ReadMaterials();
    for (int root : SceneRoots()) Visit(root, Eigen::Matrix4d::Identity(), "");
    if (asset_.mesh.triangles.empty() && skipped_primitives_ > 0) {
      Fail("", "no triangle primitives in the scene (" + std::to_string(skipped_primitives_) +
                   " primitives of other modes skipped: points, lines or strips); export "
                   "the mesh as triangles");
    }
    for (int i = 0; i < kNumKeypoints; ++i) {
      const std::string node = kKeypointPrefix + std::string(kKeypointNames[i]);
      if (!keypoints_[i]) {
        Fail(node, "missing keypoint node " + node +
                       " (the scene needs one node per keypoint: " + ExpectedKeypointNodes() + ")");
      }
      asset_.keypoints[i] = *keypoints_[i];
    }
    asset_.name = AssetName();
    return std::move(asset_);
  }

 private:
  [[noreturn]] void Fail(const std::string& key, const std::string& message) const {
    throw InputError(path_, 0, key, message);
  }

  int DefaultScene() const {
    if (model_.scenes.empty()) return -1;
    if (model_.defaultScene >= 0 && model_.defaultScene < static_cast<int>(model_.scenes.size())) {
      return model_.defaultScene;
    }
    return 0;
  }

  std::vector<int> SceneRoots() const {
    const int scene = DefaultScene();
    if (scene >= 0) return model_.scenes[scene].nodes;
    // No scene: every node that is nobody's child.
    std::vector<bool> is_child(model_.nodes.size(), false);
    for (const tinygltf::Node& node : model_.nodes) {
      for (int child : node.children) {
        if (child >= 0 && child < static_cast<int>(is_child.size())) is_child[child] = true;
      }
    }
    std::vector<int> roots;
    for (std::size_t i = 0; i < is_child.size(); ++i) {
      if (!is_child[i]) roots.push_back(static_cast<int>(i));
    }
    return roots;
  }

  std::string AssetName() const {
    const int scene = DefaultScene();
    if (scene >= 0) {
      if (!model_.scenes[scene].name.empty()) return model_.scenes[scene].name;
      const std::vector<int>& roots = model_.scenes[scene].nodes;
      if (roots.size() == 1 && roots[0] >= 0 && roots[0] < static_cast<int>(model_.nodes.size()) &&
          !model_.nodes[roots[0]].name.empty()) {
        return model_.nodes[roots[0]].name;
      }
    }
    return std::filesystem::path(path_).stem().string();
  }

  void ReadMaterials() {
    for (const tinygltf::Material& in : model_.materials) {
      Material material;
      material.name = in.name;
      const auto& pbr = in.pbrMetallicRoughness;
      if (pbr.baseColorFactor.size() != 4) Fail(in.name, "baseColorFactor needs 4 values");
      material.base_color = Eigen::Vector3f(static_cast<float>(pbr.baseColorFactor[0]),
                                            static_cast<float>(pbr.baseColorFactor[1]),
                                            static_cast<float>(pbr.baseColorFactor[2]));
      material.metallic = static_cast<float>(pbr.metallicFactor);
      material.roughness = static_cast<float>(pbr.roughnessFactor);
      if (!material.base_color.allFinite() || !std::isfinite(material.metallic) ||
          !std::isfinite(material.roughness)) {
        Fail(in.name, "material factors must be finite");
      }
      asset_.materials.push_back(material);
    }
  }

  int MaterialIndex(int gltf_material, const std::string& key) {
    if (gltf_material >= 0) {
      if (gltf_material >= static_cast<int>(model_.materials.size())) {
        Fail(key, "material index " + std::to_string(gltf_material) + " is out of range");
      }
      return gltf_material;
    }
    if (default_material_ < 0) {
      Material material;
      material.name = "default";
      default_material_ = static_cast<int>(asset_.materials.size());
      asset_.materials.push_back(material);
    }
    return default_material_;
  }

  Eigen::Matrix4d LocalTransform(const tinygltf::Node& node, const std::string& key) const {
    Eigen::Matrix4d local = Eigen::Matrix4d::Identity();
    if (!node.matrix.empty()) {
      if (node.matrix.size() != 16) Fail(key, "node matrix needs 16 values");
      for (int i = 0; i < 16; ++i) local(i % 4, i / 4) = node.matrix[i];  // column-major
    } else {
      Eigen::Matrix3d linear = Eigen::Matrix3d::Identity();
      if (!node.rotation.empty()) {
        if (node.rotation.size() != 4) Fail(key, "node rotation needs 4 values (x, y, z, w)");
        const Eigen::Quaterniond q(node.rotation[3], node.rotation[0], node.rotation[1],
                                   node.rotation[2]);
        if (!(q.norm() > 0.0)) Fail(key, "node rotation is not a unit quaternion");
        linear = q.normalized().toRotationMatrix();
      }
      if (!node.scale.empty()) {
        if (node.scale.size() != 3) Fail(key, "node scale needs 3 values");
        linear = linear * Eigen::Vector3d(node.scale[0], node.scale[1], node.scale[2]).asDiagonal();
      }
      local.topLeftCorner<3, 3>() = linear;
      if (!node.translation.empty()) {
        if (node.translation.size() != 3) Fail(key, "node translation needs 3 values");
        local.topRightCorner<3, 1>() =
            Eigen::Vector3d(node.translation[0], node.translation[1], node.translation[2]);
      }
    }
    if (!local.allFinite()) Fail(key, "node transform is not finite");
    return local;
  }

  void Visit(int index, const Eigen::Matrix4d& parent, const std::string& parent_key) {
    if (index < 0 || index >= static_cast<int>(model_.nodes.size())) {
      Fail(parent_key, "node index " + std::to_string(index) + " is out of range");
    }
    const tinygltf::Node& node = model_.nodes[index];
    const std::string key = node.name.empty() ? "nodes[" + std::to_string(index) + "]" : node.name;
    if (on_path_[index]) Fail(key, "the node hierarchy has a cycle");
    on_path_[index] = true;

    const Eigen::Matrix4d local = LocalTransform(node, key);
    const Eigen::Matrix4d global =
        local == Eigen::Matrix4d::Identity() ? parent : Eigen::Matrix4d(parent * local);

    if (node.name.rfind(kKeypointPrefix, 0) == 0) {
      AddKeypoint(node.name, global);
    } else if (node.mesh >= 0) {
      AddMesh(node, global, key);
    }
    for (int child : node.children) Visit(child, global, key);
    on_path_[index] = false;
  }

  void AddKeypoint(const std::string& node_name, const Eigen::Matrix4d& global) {
    const std::string name = node_name.substr(std::strlen(kKeypointPrefix));
    const std::optional<int> index = KeypointIndex(name);
    if (!index) {
      Fail(node_name,
           "unknown keypoint node " + node_name + "; expected one of " + ExpectedKeypointNodes());
    }
    if (keypoints_[*index]) Fail(node_name, "duplicate keypoint node " + node_name);
    // The node's world position: its global transform applied to the origin.
    const Eigen::Vector3d position = global.topRightCorner<3, 1>();
    keypoints_[*index] = VehicleFromGltf(position) * scale_;
  }

  AccessorView ViewAccessor(int index, const std::string& key, const char* what) const {
    if (index < 0 || index >= static_cast<int>(model_.accessors.size())) {
      Fail(key,
           std::string(what) + " accessor index " + std::to_string(index) + " is out of range");
    }
    const tinygltf::Accessor& accessor = model_.accessors[index];
    if (accessor.sparse.isSparse) {
      Fail(key, std::string("sparse ") + what + " accessors are not supported");
    }
    if (accessor.bufferView < 0 ||
        accessor.bufferView >= static_cast<int>(model_.bufferViews.size())) {
      Fail(key, std::string(what) + " accessor has no valid bufferView");
    }
    const tinygltf::BufferView& view = model_.bufferViews[accessor.bufferView];
    if (view.buffer < 0 || view.buffer >= static_cast<int>(model_.buffers.size())) {
      Fail(key, std::string(what) + " bufferView has no valid buffer");
    }
    const tinygltf::Buffer& buffer = model_.buffers[view.buffer];
    const int component_size = tinygltf::GetComponentSizeInBytes(accessor.componentType);
    const int num_components = tinygltf::GetNumComponentsInType(accessor.type);
    if (component_size <= 0 || num_components <= 0) {
      Fail(key, std::string(what) + " accessor has an invalid type");
    }
    const std::size_t element_size = static_cast<std::size_t>(component_size) * num_components;
    const std::size_t stride = view.byteStride > 0 ? view.byteStride : element_size;
    if (stride < element_size) Fail(key, std::string(what) + " byteStride is too small");
    if (view.byteOffset > buffer.data.size() ||
        view.byteLength > buffer.data.size() - view.byteOffset) {
      Fail(key, std::string(what) + " bufferView exceeds its buffer");
    }
    if (accessor.count > 0) {
      const std::size_t span = accessor.byteOffset + stride * (accessor.count - 1) + element_size;
      if (accessor.byteOffset > view.byteLength || span > view.byteLength ||
          (accessor.count - 1) > view.byteLength / stride) {
        Fail(key, std::string(what) + " accessor exceeds its bufferView");
      }
    }
    AccessorView out;
    out.data = buffer.data.data() + view.byteOffset + accessor.byteOffset;
    out.stride = stride;
    out.count = accessor.count;
    out.component_type = accessor.componentType;
    return out;
  }

  std::vector<std::uint32_t> ReadIndices(int accessor_index, std::size_t num_vertices,
                                         const std::string& key) const {
    std::vector<std::uint32_t> indices;
    if (accessor_index < 0) {
      indices.resize(num_vertices);
      for (std::size_t i = 0; i < num_vertices; ++i) indices[i] = static_cast<std::uint32_t>(i);
    } else {
      const AccessorView view = ViewAccessor(accessor_index, key, "index");
      if (model_.accessors[accessor_index].type != TINYGLTF_TYPE_SCALAR ||
          (view.component_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
           view.component_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
           view.component_type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)) {
        Fail(key, "indices must be SCALAR unsigned byte, short or int");
      }
      indices.resize(view.count);
      for (std::size_t i = 0; i < view.count; ++i) {
        const unsigned char* p = view.data + i * view.stride;
        switch (view.component_type) {
          case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
            indices[i] = *p;
            break;
          case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
            std::uint16_t v;
            std::memcpy(&v, p, sizeof(v));
            indices[i] = v;
            break;
          }
          default:  // TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT
            std::memcpy(&indices[i], p, sizeof(std::uint32_t));
            break;
        }
        if (indices[i] >= num_vertices) {
          Fail(key, "index " + std::to_string(indices[i]) + " is out of range (" +
                        std::to_string(num_vertices) + " vertices)");
        }
      }
    }
    if (indices.size() % 3 != 0) {
      Fail(key, "triangle primitive has " + std::to_string(indices.size()) +
                    " indices, not a multiple of 3");
    }
    return indices;
  }

  void AddMesh(const tinygltf::Node& node, const Eigen::Matrix4d& global, const std::string& key) {
    if (node.mesh >= static_cast<int>(model_.meshes.size())) {
      Fail(key, "mesh index " + std::to_string(node.mesh) + " is out of range");
    }
    const tinygltf::Mesh& mesh = model_.meshes[node.mesh];
    const Eigen::Matrix3d linear = global.topLeftCorner<3, 3>();
    const Eigen::Vector3d translation = global.topRightCorner<3, 1>();
    const bool identity = global == Eigen::Matrix4d::Identity();
    const bool flip = linear.determinant() < 0.0;

    for (std::size_t p = 0; p < mesh.primitives.size(); ++p) {
      const tinygltf::Primitive& primitive = mesh.primitives[p];
      if (primitive.mode != TINYGLTF_MODE_TRIANGLES && primitive.mode != -1) {
        ++skipped_primitives_;
        continue;
      }
      std::string name = !node.name.empty() ? node.name : mesh.name;
      if (name.empty()) name = std::string("part_").append(std::to_string(asset_.parts.size()));
      if (mesh.primitives.size() > 1) name.append("_").append(std::to_string(p + 1));

      const auto position = primitive.attributes.find("POSITION");
      if (position == primitive.attributes.end()) Fail(key, "triangle primitive has no POSITION");
      const AccessorView positions = ViewAccessor(position->second, key, "POSITION");
      const tinygltf::Accessor& position_accessor = model_.accessors[position->second];
      if (position_accessor.componentType != TINYGLTF_COMPONENT_TYPE_FLOAT ||
          position_accessor.type != TINYGLTF_TYPE_VEC3) {
        Fail(key, "POSITION must be float VEC3");
      }
      const std::vector<std::uint32_t> indices =
          ReadIndices(primitive.indices, positions.count, key);
      if (indices.empty()) continue;

      // This primitive's vertices, in first-use order.
      const std::size_t first_vertex = asset_.mesh.vertices.size();
      std::vector<std::int64_t> local(positions.count, -1);
      std::vector<int> remapped(indices.size());
      for (std::size_t i = 0; i < indices.size(); ++i) {
        const std::uint32_t source = indices[i];
        if (local[source] < 0) {
          float xyz[3];
          std::memcpy(xyz, positions.data + source * positions.stride, sizeof(xyz));
          Eigen::Vector3d p_gltf(xyz[0], xyz[1], xyz[2]);
          if (!p_gltf.allFinite()) {
            Fail(key, "POSITION " + std::to_string(source) + " is not finite");
          }
          if (!identity) p_gltf = linear * p_gltf + translation;
          const Eigen::Vector3f vertex = (VehicleFromGltf(p_gltf) * scale_).cast<float>();
          if (!vertex.allFinite()) {
            Fail(key, "POSITION " + std::to_string(source) +
                          " is not finite after the node transform and scale");
          }
          local[source] = static_cast<std::int64_t>(asset_.mesh.vertices.size() - first_vertex);
          asset_.mesh.vertices.push_back(vertex);
        }
        remapped[i] = static_cast<int>(first_vertex + local[source]);
      }

      MeshPart part;
      part.name = name;
      part.material = MaterialIndex(primitive.material, key);
      part.first_triangle = static_cast<std::uint32_t>(asset_.mesh.triangles.size());
      part.num_triangles = static_cast<std::uint32_t>(remapped.size() / 3);
      for (std::size_t t = 0; t < remapped.size(); t += 3) {
        if (flip) {
          asset_.mesh.triangles.emplace_back(remapped[t], remapped[t + 2], remapped[t + 1]);
        } else {
          asset_.mesh.triangles.emplace_back(remapped[t], remapped[t + 1], remapped[t + 2]);
        }
      }
      asset_.parts.push_back(part);
    }
  }

  const tinygltf::Model& model_;
  const std::string& path_;
  double scale_;
  std::vector<bool> on_path_;
  CarAsset asset_;
  std::array<std::optional<Eigen::Vector3d>, kNumKeypoints> keypoints_;
  int default_material_ = -1;
  int skipped_primitives_ = 0;
};

// ---------------------------------------------------------------------------------------------
// Writing.

// Throws std::invalid_argument when `asset` cannot be written (broken part ranges or indices).
void CheckWritable(const CarAsset& asset) {
  std::size_t next = 0;
  for (const MeshPart& part : asset.parts) {
    if (part.first_triangle != next || part.num_triangles == 0 ||
        next + part.num_triangles > asset.mesh.triangles.size()) {
      throw std::invalid_argument("WriteCarAssetGltf: part '" + part.name +
                                  "' does not continue the previous part or is empty");
    }
    if (part.material < 0 || part.material >= static_cast<int>(asset.materials.size())) {
      throw std::invalid_argument("WriteCarAssetGltf: part '" + part.name +
                                  "' has an invalid material index");
    }
    next += part.num_triangles;
  }
  if (next != asset.mesh.triangles.size()) {
    throw std::invalid_argument("WriteCarAssetGltf: the parts do not cover all triangles");
  }
  const int num_vertices = static_cast<int>(asset.mesh.vertices.size());
  for (const Eigen::Vector3i& t : asset.mesh.triangles) {
    if ((t.array() < 0).any() || (t.array() >= num_vertices).any()) {
      throw std::invalid_argument("WriteCarAssetGltf: a triangle index is out of range");
    }
  }
}

tinygltf::Model BuildModel(const CarAsset& asset) {
  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "sparksim";
  tinygltf::Buffer buffer;
  std::vector<unsigned char>& bytes = buffer.data;

  for (const Material& in : asset.materials) {
    model.materials.push_back(
        internal::PbrMaterial(in.name, in.base_color, in.metallic, in.roughness));
  }

  tinygltf::Node root;
  root.name = asset.name;
  model.nodes.push_back(root);  // node 0; its children are filled in below

  for (const MeshPart& part : asset.parts) {
    const internal::TriangleAccessors accessors = internal::AddTriangleAccessors(
        model, bytes, asset.mesh.vertices,
        std::span(asset.mesh.triangles).subspan(part.first_triangle, part.num_triangles));
    tinygltf::Primitive primitive;
    primitive.attributes["POSITION"] = accessors.positions;
    primitive.indices = accessors.indices;
    primitive.material = part.material;
    primitive.mode = TINYGLTF_MODE_TRIANGLES;
    tinygltf::Mesh mesh;
    mesh.name = part.name;
    mesh.primitives.push_back(primitive);
    model.meshes.push_back(mesh);

    tinygltf::Node node;
    node.name = part.name;
    node.mesh = static_cast<int>(model.meshes.size()) - 1;
    model.nodes.push_back(node);
    model.nodes[0].children.push_back(static_cast<int>(model.nodes.size()) - 1);
  }

  for (int i = 0; i < kNumKeypoints; ++i) {
    tinygltf::Node node;
    node.name = kKeypointPrefix + std::string(kKeypointNames[i]);
    const Eigen::Vector3d t = GltfFromVehicle(asset.keypoints[i]);
    node.translation = {t.x(), t.y(), t.z()};
    model.nodes.push_back(node);
    model.nodes[0].children.push_back(static_cast<int>(model.nodes.size()) - 1);
  }

  // The box dimensions (vehicle frame, metres) for viewers and scripts; the reader ignores it.
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  if (!asset.mesh.vertices.empty()) size = MeshBounds(asset.mesh).sizes();
  tinygltf::Value::Object dims;
  dims["l"] = tinygltf::Value(size.x());
  dims["w"] = tinygltf::Value(size.y());
  dims["h"] = tinygltf::Value(size.z());
  tinygltf::Value::Object extras;
  extras["dims"] = tinygltf::Value(dims);
  model.nodes[0].extras = tinygltf::Value(extras);

  tinygltf::Scene scene;
  scene.name = asset.name;
  scene.nodes = {0};
  model.scenes.push_back(scene);
  model.defaultScene = 0;
  model.buffers.push_back(std::move(buffer));
  return model;
}

}  // namespace

namespace internal {

CarAsset ReadCarAssetGltf(const std::string& path, const AssetLoadOptions& options) {
  tinygltf::TinyGLTF loader;
  loader.SetImageLoader(&IgnoreImage, nullptr);
  tinygltf::Model model;
  std::string error;
  std::string warning;
  const bool binary = internal::LowerGltfExtension(path) == ".glb";
  const bool ok = binary ? loader.LoadBinaryFromFile(&model, &error, &warning, path)
                         : loader.LoadASCIIFromFile(&model, &error, &warning, path);
  if (!ok) {
    std::string message = std::string("cannot read ") + (binary ? "GLB" : "glTF") + ": ";
    message += error.empty() ? "unknown error" : error;
    if (!warning.empty()) message += " (warnings: " + warning + ")";
    while (!message.empty() && message.back() == '\n') message.pop_back();
    throw InputError(path, 0, "", message);
  }
  return GltfReader(model, path, options.scale).Read();
}

}  // namespace internal

void WriteCarAssetGltf(const CarAsset& asset, const std::string& path) {
  const std::string ext = internal::LowerGltfExtension(path);
  if (ext != ".glb" && ext != ".gltf") {
    throw InputError(path, 0, "", "the output must be a .glb or .gltf file");
  }
  const bool binary = ext == ".glb";
  CheckWritable(asset);
  internal::WriteGltfModel(BuildModel(asset), path, binary);
}

}  // namespace sparksim
