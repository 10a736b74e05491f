#include "asset_assimp.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/Importer.hpp>

#include "sparksim/core/error.h"
#include "sparksim/core/yaml_reader.h"

namespace sparksim::internal {
namespace {

std::string KeypointList() {
  std::string out;
  for (int i = 0; i < kNumKeypoints; ++i) {
    if (i > 0) out += ", ";
    out += kKeypointNames[i];
  }
  return out;
}

Eigen::Matrix4d ToEigen(const aiMatrix4x4& m) {
  Eigen::Matrix4d out;
  out << m.a1, m.a2, m.a3, m.a4,  //
      m.b1, m.b2, m.b3, m.b4,     //
      m.c1, m.c2, m.c3, m.c4,     //
      m.d1, m.d2, m.d3, m.d4;
  return out;
}

Material ReadMaterial(const aiMaterial& in) {
  Material material;
  aiString name;
  if (in.Get(AI_MATKEY_NAME, name) == AI_SUCCESS) material.name = name.C_Str();
  aiColor4D base;
  aiColor3D diffuse;
  if (in.Get(AI_MATKEY_BASE_COLOR, base) == AI_SUCCESS) {
    material.base_color = Eigen::Vector3f(base.r, base.g, base.b);
  } else if (in.Get(AI_MATKEY_COLOR_DIFFUSE, diffuse) == AI_SUCCESS) {
    material.base_color = Eigen::Vector3f(diffuse.r, diffuse.g, diffuse.b);
  }
  float value = 0.0f;
  if (in.Get(AI_MATKEY_METALLIC_FACTOR, value) == AI_SUCCESS) material.metallic = value;
  if (in.Get(AI_MATKEY_ROUGHNESS_FACTOR, value) == AI_SUCCESS) material.roughness = value;
  return material;
}

class AssimpReader {
 public:
  AssimpReader(const aiScene& scene, const std::string& path, bool vehicle_axes, double scale)
      : scene_(scene), path_(path), vehicle_axes_(vehicle_axes), scale_(scale) {}

  CarAsset Read() {
    for (unsigned i = 0; i < scene_.mNumMaterials; ++i) {
      asset_.materials.push_back(ReadMaterial(*scene_.mMaterials[i]));
      if (!asset_.materials.back().base_color.allFinite()) {
        throw InputError(path_, 0, asset_.materials.back().name, "material colour is not finite");
      }
    }
    Visit(*scene_.mRootNode, Eigen::Matrix4d::Identity(), 0);
    asset_.name = std::filesystem::path(path_).stem().string();
    return std::move(asset_);
  }

  Eigen::Vector3d ToVehicle(const Eigen::Vector3d& p) const {
    return (vehicle_axes_ ? p : VehicleFromGltf(p)) * scale_;
  }

 private:
  void Visit(const aiNode& node, const Eigen::Matrix4d& parent, int depth) {
    // Assimp builds trees, but a corrupt importer result must not recurse forever.
    CheckInput(depth < 1000, path_, 0, node.mName.C_Str(), "the node hierarchy is too deep");
    const Eigen::Matrix4d local = ToEigen(node.mTransformation);
    const Eigen::Matrix4d global =
        local == Eigen::Matrix4d::Identity() ? parent : Eigen::Matrix4d(parent * local);
    CheckInput(global.allFinite(), path_, 0, node.mName.C_Str(), "node transform is not finite");
    for (unsigned k = 0; k < node.mNumMeshes; ++k) {
      std::string name = node.mName.C_Str();
      const aiMesh& mesh = *scene_.mMeshes[node.mMeshes[k]];
      if (name.empty()) name = mesh.mName.C_Str();
      if (name.empty()) name = std::string("part_").append(std::to_string(asset_.parts.size()));
      if (node.mNumMeshes > 1) name.append("_").append(std::to_string(k + 1));
      AddMesh(mesh, global, name);
    }
    for (unsigned c = 0; c < node.mNumChildren; ++c) Visit(*node.mChildren[c], global, depth + 1);
  }

  void AddMesh(const aiMesh& mesh, const Eigen::Matrix4d& global, const std::string& name) {
    const Eigen::Matrix3d linear = global.topLeftCorner<3, 3>();
    const Eigen::Vector3d translation = global.topRightCorner<3, 1>();
    const bool identity = global == Eigen::Matrix4d::Identity();
    const bool flip = linear.determinant() < 0.0;

    const std::size_t first_vertex = asset_.mesh.vertices.size();
    const std::size_t first_triangle = asset_.mesh.triangles.size();
    std::vector<std::int64_t> local(mesh.mNumVertices, -1);
    auto vertex_index = [&](unsigned source) {
      CheckInput(source < mesh.mNumVertices, path_, 0, name,
                 "face index " + std::to_string(source) + " is out of range");
      if (local[source] < 0) {
        const aiVector3D& v = mesh.mVertices[source];
        Eigen::Vector3d p(v.x, v.y, v.z);
        CheckInput(p.allFinite(), path_, 0, name,
                   "vertex " + std::to_string(source) + " is not finite");
        if (!identity) p = linear * p + translation;
        const Eigen::Vector3f vertex = ToVehicle(p).cast<float>();
        CheckInput(vertex.allFinite(), path_, 0, name,
                   "vertex " + std::to_string(source) + " is not finite after its transform");
        local[source] = static_cast<std::int64_t>(asset_.mesh.vertices.size() - first_vertex);
        asset_.mesh.vertices.push_back(vertex);
      }
      return static_cast<int>(first_vertex + local[source]);
    };
    for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
      const aiFace& face = mesh.mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines
      const int a = vertex_index(face.mIndices[0]);
      const int b = vertex_index(face.mIndices[1]);
      const int c = vertex_index(face.mIndices[2]);
      if (flip) {
        asset_.mesh.triangles.emplace_back(a, c, b);
      } else {
        asset_.mesh.triangles.emplace_back(a, b, c);
      }
    }
    const std::size_t num_triangles = asset_.mesh.triangles.size() - first_triangle;
    if (num_triangles == 0) return;
    CheckInput(mesh.mMaterialIndex < asset_.materials.size(), path_, 0, name,
               "material index is out of range");
    MeshPart part;
    part.name = name;
    part.material = static_cast<int>(mesh.mMaterialIndex);
    part.first_triangle = static_cast<std::uint32_t>(first_triangle);
    part.num_triangles = static_cast<std::uint32_t>(num_triangles);
    asset_.parts.push_back(part);
  }

  const aiScene& scene_;
  const std::string& path_;
  bool vehicle_axes_ = false;
  double scale_ = 1.0;
  CarAsset asset_;
};

// assimp reads an ASCII STL cut off between two facets as a complete, smaller mesh. A binary
// STL has exactly 84 + 50 n bytes (n in bytes 80-83), which assimp checks; an ASCII one must end
// in its `endsolid` line.
void CheckStlComplete(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext != ".stl") return;
  std::ifstream in(path, std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (text.size() >= 84) {
    const auto* b = reinterpret_cast<const unsigned char*>(text.data()) + 80;
    const std::uint64_t n = b[0] | (b[1] << 8) | (b[2] << 16) | (std::uint64_t{b[3]} << 24);
    if (text.size() == 84 + 50 * n) return;  // binary
  }
  if (text.rfind("solid", 0) != 0) return;  // neither: assimp's own error
  std::size_t end = text.find_last_not_of(" \t\r\n");
  const std::size_t line = text.find_last_of('\n', end == std::string::npos ? 0 : end);
  const std::string last = text.substr(line == std::string::npos ? 0 : line + 1);
  std::size_t first = last.find_first_not_of(" \t");
  if (first == std::string::npos || last.compare(first, 8, "endsolid") != 0) {
    throw InputError(path, 0, "",
                     "ASCII STL does not end in an 'endsolid' line: the file is cut off (its "
                     "last line is '" + last.substr(0, 60) + "')");
  }
}

}  // namespace

KeypointSidecar ReadKeypointSidecar(const std::string& path) {
  YamlFile file = YamlFile::Load(path);
  YamlMap root = file.Root();
  KeypointSidecar out;
  const std::string axes = root.Get<std::string>("axes", "gltf");
  root.Check(axes == "gltf" || axes == "vehicle", "axes",
             "expected gltf (+Y up, +Z forward, +X left) or vehicle (x forward, y left, z up), "
             "got '" +
                 axes + "'");
  out.vehicle_axes = axes == "vehicle";
  out.scale = root.Get<double>("scale", 1.0);
  root.Check(out.scale > 0.0, "scale", "must be positive");
  const YamlMap keypoints = root.Map("keypoints");
  for (const std::string& key : keypoints.Keys()) {
    keypoints.Check(KeypointIndex(key).has_value(), key,
                    "unknown keypoint; expected one of " + KeypointList());
  }
  for (int i = 0; i < kNumKeypoints; ++i) {
    const std::string name(kKeypointNames[i]);
    keypoints.Check(keypoints.Has(name), name,
                    "missing keypoint " + name + " (all 9 are required: " + KeypointList() + ")");
    const std::vector<double> xyz = keypoints.Require<std::vector<double>>(name);
    keypoints.Check(xyz.size() == 3, name,
                    "expected [x, y, z], got " + std::to_string(xyz.size()) + " values");
    out.keypoints[i] = Eigen::Vector3d(xyz[0], xyz[1], xyz[2]);
  }
  file.Finish();
  return out;
}

CarAsset ReadCarAssetAssimp(const std::string& path, const AssetLoadOptions& options) {
  namespace fs = std::filesystem;
  const std::string sidecar_path = options.keypoints_yaml.empty()
                                       ? (fs::path(path).parent_path() / "keypoints.yaml").string()
                                       : options.keypoints_yaml;
  std::error_code error;
  if (!fs::is_regular_file(sidecar_path, error)) {
    throw InputError(sidecar_path, 0, "",
                     "keypoint sidecar not found: " + path +
                         " is not glTF, so its keypoints are read from " + sidecar_path +
                         (options.keypoints_yaml.empty()
                              ? " (beside the mesh; pass --keypoints FILE to use another file)"
                              : "") +
                         "; see docs/asset.md for the format");
  }
  const KeypointSidecar sidecar = ReadKeypointSidecar(sidecar_path);

  CheckStlComplete(path);
  Assimp::Importer importer;
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE,
                              aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  const aiScene* scene = importer.ReadFile(
      path, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_SortByPType);
  if (scene == nullptr || scene->mRootNode == nullptr ||
      (scene->mFlags & AI_SCENE_FLAGS_INCOMPLETE) != 0) {
    const std::string reason = importer.GetErrorString();
    throw InputError(
        path, 0, "",
        "cannot read mesh: " + (reason.empty() ? std::string("incomplete scene") : reason));
  }

  AssimpReader reader(*scene, path, sidecar.vehicle_axes, options.scale * sidecar.scale);
  CarAsset asset = reader.Read();
  for (int i = 0; i < kNumKeypoints; ++i)
    asset.keypoints[i] = reader.ToVehicle(sidecar.keypoints[i]);
  return asset;
}

}  // namespace sparksim::internal
