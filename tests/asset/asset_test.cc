#include "sparksim/asset/asset.h"

#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "test_gltf.h"

#include "sparksim/core/error.h"
#include "sparksim/core/file_util.h"
#include "sparksim/eav24_generator.h"

namespace sparksim {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

// A fresh directory per test, removed afterwards.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    path_ = fs::temp_directory_path() / ("sparksim_asset_test_" + std::to_string(::getpid()) + "_" +
                                         info->test_suite_name() + "_" + info->name());
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ignored;
    fs::remove_all(path_, ignored);
  }
  std::string File(const std::string& name) const { return (path_ / name).string(); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  ASSERT_TRUE(out.good()) << path;
}

// Runs `f`, which must throw InputError, and returns the error.
InputError CatchInputError(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected InputError, got: " << e.what();
    return InputError("", 0, "", "");
  }
  ADD_FAILURE() << "expected InputError, nothing was thrown";
  return InputError("", 0, "", "");
}

// Appends an axis-aligned box as one part: 12 triangles, counter-clockwise seen from outside,
// its own 8 vertices in first-use order (the layout the glTF reader produces).
void AddBox(CarAsset& asset, const std::string& name, int material, const Eigen::Vector3f& lo,
            const Eigen::Vector3f& hi) {
  // Corner c has x = hi.x if (c & 1), y = hi.y if (c & 2), z = hi.z if (c & 4).
  static constexpr int kFaces[12][3] = {{0, 4, 6}, {0, 6, 2}, {1, 3, 7}, {1, 7, 5},
                                        {0, 1, 5}, {0, 5, 4}, {2, 6, 7}, {2, 7, 3},
                                        {0, 2, 3}, {0, 3, 1}, {4, 5, 7}, {4, 7, 6}};
  int local[8];
  std::fill(std::begin(local), std::end(local), -1);
  MeshPart part;
  part.name = name;
  part.material = material;
  part.first_triangle = static_cast<std::uint32_t>(asset.mesh.triangles.size());
  part.num_triangles = 12;
  for (const auto& face : kFaces) {
    Eigen::Vector3i triangle;
    for (int k = 0; k < 3; ++k) {
      const int c = face[k];
      if (local[c] < 0) {
        local[c] = static_cast<int>(asset.mesh.vertices.size());
        asset.mesh.vertices.emplace_back((c & 1) ? hi.x() : lo.x(), (c & 2) ? hi.y() : lo.y(),
                                         (c & 4) ? hi.z() : lo.z());
      }
      triangle[k] = local[c];
    }
    asset.mesh.triangles.push_back(triangle);
  }
  asset.parts.push_back(part);
}

// Two boxes (a body with a corner at vehicle (1, 2, 3) and a hoop on top), two materials and
// the 9 keypoints; box bottom centre at the origin.
CarAsset MakeTestAsset() {
  CarAsset asset;
  asset.name = "test_car";
  asset.materials.push_back({"livery", Eigen::Vector3f(0.7f, 0.04f, 0.04f), 0.3f, 0.4f});
  asset.materials.push_back({"carbon", Eigen::Vector3f(0.05f, 0.05f, 0.06f), 0.0f, 0.8f});
  AddBox(asset, "body", 0, Eigen::Vector3f(-1.0f, -2.0f, 0.0f), Eigen::Vector3f(1.0f, 2.0f, 3.0f));
  AddBox(asset, "hoop", 1, Eigen::Vector3f(-0.35f, -0.31f, 3.0f),
         Eigen::Vector3f(0.15f, 0.31f, 3.5f));
  asset.keypoints = {Eigen::Vector3d(0.7, 2.0, 0.31),     Eigen::Vector3d(0.7, -2.0, 0.31),
                     Eigen::Vector3d(-0.7, 2.0, 0.31),    Eigen::Vector3d(-0.7, -2.0, 0.31),
                     Eigen::Vector3d(-0.1, 0.0, 3.5),     Eigen::Vector3d(0.95, 1.9, 0.25),
                     Eigen::Vector3d(0.95, -1.9, 0.25),   Eigen::Vector3d(-0.95, 0.475, 2.95),
                     Eigen::Vector3d(-0.95, -0.475, 2.95)};
  FinalizeCarAsset(asset, "MakeTestAsset");
  return asset;
}

// Rebuilds the vertex array so that each part owns the vertices its triangles use, in
// first-use order (what a glTF round trip preserves).
CarAsset CompactPerPart(const CarAsset& in) {
  CarAsset out = in;
  out.mesh.vertices.clear();
  out.mesh.triangles.clear();
  for (const MeshPart& part : in.parts) {
    std::vector<int> local(in.mesh.vertices.size(), -1);
    for (std::uint32_t t = part.first_triangle; t < part.first_triangle + part.num_triangles; ++t) {
      Eigen::Vector3i triangle;
      for (int k = 0; k < 3; ++k) {
        const int v = in.mesh.triangles[t][k];
        if (local[v] < 0) {
          local[v] = static_cast<int>(out.mesh.vertices.size());
          out.mesh.vertices.push_back(in.mesh.vertices[v]);
        }
        triangle[k] = local[v];
      }
      out.mesh.triangles.push_back(triangle);
    }
  }
  return out;
}

// Field-by-field comparison with readable failures, then the full operator==.
void ExpectSameAsset(const CarAsset& actual, const CarAsset& expected) {
  EXPECT_EQ(actual.name, expected.name);
  ASSERT_EQ(actual.mesh.vertices.size(), expected.mesh.vertices.size());
  ASSERT_EQ(actual.mesh.triangles.size(), expected.mesh.triangles.size());
  for (std::size_t i = 0; i < expected.mesh.vertices.size(); ++i) {
    ASSERT_EQ(actual.mesh.vertices[i], expected.mesh.vertices[i])
        << "vertex " << i << ": " << actual.mesh.vertices[i].transpose() << " vs "
        << expected.mesh.vertices[i].transpose();
  }
  for (std::size_t i = 0; i < expected.mesh.triangles.size(); ++i) {
    ASSERT_EQ(actual.mesh.triangles[i], expected.mesh.triangles[i]) << "triangle " << i;
  }
  ASSERT_EQ(actual.parts.size(), expected.parts.size());
  for (std::size_t i = 0; i < expected.parts.size(); ++i) {
    EXPECT_EQ(actual.parts[i].name, expected.parts[i].name);
    EXPECT_EQ(actual.parts[i].material, expected.parts[i].material) << expected.parts[i].name;
    EXPECT_EQ(actual.parts[i].first_triangle, expected.parts[i].first_triangle);
    EXPECT_EQ(actual.parts[i].num_triangles, expected.parts[i].num_triangles);
  }
  ASSERT_EQ(actual.materials.size(), expected.materials.size());
  for (std::size_t i = 0; i < expected.materials.size(); ++i) {
    EXPECT_EQ(actual.materials[i].name, expected.materials[i].name);
    EXPECT_EQ(actual.materials[i].base_color, expected.materials[i].base_color);
    EXPECT_EQ(actual.materials[i].metallic, expected.materials[i].metallic);
    EXPECT_EQ(actual.materials[i].roughness, expected.materials[i].roughness);
  }
  for (int i = 0; i < kNumKeypoints; ++i) {
    EXPECT_EQ(actual.keypoints[i], expected.keypoints[i])
        << kKeypointNames[i] << ": " << actual.keypoints[i].transpose();
  }
  EXPECT_EQ(actual.dims, expected.dims);
  EXPECT_TRUE(actual == expected);
}

void ExpectNear(const Eigen::Vector3d& actual, const Eigen::Vector3d& expected, double tol,
                const std::string& what) {
  EXPECT_LE((actual - expected).cwiseAbs().maxCoeff(), tol)
      << what << ": " << actual.transpose() << " vs " << expected.transpose();
}

// Every vertex of `a` has one of `b` within `tol` and vice versa.
void ExpectSameVertexSet(const TriangleMesh& a, const TriangleMesh& b, double tol) {
  auto covered = [tol](const TriangleMesh& from, const TriangleMesh& to) {
    for (const Eigen::Vector3f& v : from.vertices) {
      bool found = false;
      for (const Eigen::Vector3f& w : to.vertices) {
        if ((v.cast<double>() - w.cast<double>()).cwiseAbs().maxCoeff() <= tol) {
          found = true;
          break;
        }
      }
      if (!found) return ::testing::AssertionFailure() << "no match for " << v.transpose();
    }
    return ::testing::AssertionSuccess();
  };
  EXPECT_TRUE(covered(a, b));
  EXPECT_TRUE(covered(b, a));
}

// The corners of every triangle are exactly the same points in both meshes.
void ExpectSameTriangles(const TriangleMesh& actual, const TriangleMesh& expected) {
  ASSERT_EQ(actual.triangles.size(), expected.triangles.size());
  for (std::size_t t = 0; t < expected.triangles.size(); ++t) {
    for (int k = 0; k < 3; ++k) {
      ASSERT_EQ(actual.vertices[actual.triangles[t][k]],
                expected.vertices[expected.triangles[t][k]])
          << "triangle " << t << " corner " << k;
    }
  }
}

using testing::ReadGltfModel;

void WriteGltfModel(const tinygltf::Model& model, const std::string& path) {
  tinygltf::TinyGLTF writer;
  const bool binary = fs::path(path).extension() == ".glb";
  ASSERT_TRUE(writer.WriteGltfSceneToFile(&model, path, true, true, !binary, binary));
}

// Writes the test asset, lets `mutate` edit the glTF model and writes it to `out`.
void WriteMutatedGltf(const TempDir& dir, const std::string& out,
                      const std::function<void(tinygltf::Model&)>& mutate) {
  const std::string original = dir.File("original.gltf");
  WriteCarAssetGltf(MakeTestAsset(), original);
  tinygltf::Model model = ReadGltfModel(original);
  mutate(model);
  WriteGltfModel(model, out);
}

tinygltf::Node& NodeNamed(tinygltf::Model& model, const std::string& name) {
  for (tinygltf::Node& node : model.nodes) {
    if (node.name == name) return node;
  }
  ADD_FAILURE() << "no node " << name;
  static tinygltf::Node none;
  return none;
}

std::vector<Eigen::Vector3f> ReadPositions(const tinygltf::Model& model, int accessor_index) {
  const tinygltf::Accessor& accessor = model.accessors.at(accessor_index);
  const tinygltf::BufferView& view = model.bufferViews.at(accessor.bufferView);
  const tinygltf::Buffer& buffer = model.buffers.at(view.buffer);
  const std::size_t stride = view.byteStride ? view.byteStride : 3 * sizeof(float);
  std::vector<Eigen::Vector3f> out(accessor.count);
  for (std::size_t i = 0; i < accessor.count; ++i) {
    std::memcpy(out[i].data(),
                buffer.data.data() + view.byteOffset + accessor.byteOffset + i * stride,
                3 * sizeof(float));
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// Text exports of the test asset for the assimp path.

enum class Axes { kGltf, kVehicle };

Eigen::Vector3d ExportPoint(const Eigen::Vector3d& vehicle, Axes axes, double unit) {
  return (axes == Axes::kGltf ? GltfFromVehicle(vehicle) : vehicle) * unit;
}

std::string Xyz(const Eigen::Vector3d& p, const char* separator = " ") {
  std::ostringstream out;
  out << std::setprecision(17) << p.x() << separator << p.y() << separator << p.z();
  return out.str();
}

std::string ObjText(const CarAsset& asset, Axes axes, double unit) {
  std::string out = "# test car\n";
  for (const Eigen::Vector3f& v : asset.mesh.vertices) {
    out += "v " + Xyz(ExportPoint(v.cast<double>(), axes, unit)) + "\n";
  }
  for (const MeshPart& part : asset.parts) {
    out += "o " + part.name + "\n";
    for (std::uint32_t t = part.first_triangle; t < part.first_triangle + part.num_triangles; ++t) {
      const Eigen::Vector3i& tri = asset.mesh.triangles[t];
      out += "f " + std::to_string(tri[0] + 1) + " " + std::to_string(tri[1] + 1) + " " +
             std::to_string(tri[2] + 1) + "\n";
    }
  }
  return out;
}

std::string StlText(const CarAsset& asset, Axes axes, double unit) {
  std::string out = "solid test_car\n";
  for (const Eigen::Vector3i& tri : asset.mesh.triangles) {
    const Eigen::Vector3d a = ExportPoint(asset.mesh.vertices[tri[0]].cast<double>(), axes, unit);
    const Eigen::Vector3d b = ExportPoint(asset.mesh.vertices[tri[1]].cast<double>(), axes, unit);
    const Eigen::Vector3d c = ExportPoint(asset.mesh.vertices[tri[2]].cast<double>(), axes, unit);
    out += "  facet normal " + Xyz((b - a).cross(c - a).normalized()) + "\n    outer loop\n";
    for (const Eigen::Vector3d& p : {a, b, c}) out += "      vertex " + Xyz(p) + "\n";
    out += "    endloop\n  endfacet\n";
  }
  return out + "endsolid test_car\n";
}

std::string PlyText(const CarAsset& asset, Axes axes, double unit) {
  std::string out = "ply\nformat ascii 1.0\nelement vertex " +
                    std::to_string(asset.mesh.vertices.size()) +
                    "\nproperty float x\nproperty float y\nproperty float z\nelement face " +
                    std::to_string(asset.mesh.triangles.size()) +
                    "\nproperty list uchar int vertex_indices\nend_header\n";
  for (const Eigen::Vector3f& v : asset.mesh.vertices) {
    out += Xyz(ExportPoint(v.cast<double>(), axes, unit)) + "\n";
  }
  for (const Eigen::Vector3i& tri : asset.mesh.triangles) {
    out += "3 " + std::to_string(tri[0]) + " " + std::to_string(tri[1]) + " " +
           std::to_string(tri[2]) + "\n";
  }
  return out;
}

// keypoints.yaml for `asset`; `skip` leaves one keypoint out, `extra` is appended verbatim at
// the top level.
std::string SidecarText(const CarAsset& asset, Axes axes, double unit, const std::string& skip = "",
                        const std::string& extra = "") {
  std::string out = std::string("axes: ") + (axes == Axes::kGltf ? "gltf" : "vehicle") + "\n";
  out += extra;
  out += "keypoints:\n";
  for (int i = 0; i < kNumKeypoints; ++i) {
    if (kKeypointNames[i] == skip) continue;
    out += "  " + std::string(kKeypointNames[i]) + ": [" +
           Xyz(ExportPoint(asset.keypoints[i], axes, unit), ", ") + "]\n";
  }
  return out;
}

// The assimp-loaded asset agrees with the original geometry (up to vertex order and merging).
void ExpectSameGeometry(const CarAsset& actual, const CarAsset& expected) {
  EXPECT_EQ(actual.mesh.triangles.size(), expected.mesh.triangles.size());
  const Eigen::AlignedBox3d a = MeshBounds(actual.mesh);
  const Eigen::AlignedBox3d b = MeshBounds(expected.mesh);
  ExpectNear(a.min(), b.min(), 1e-6, "box min");
  ExpectNear(a.max(), b.max(), 1e-6, "box max");
  for (int i = 0; i < kNumKeypoints; ++i) {
    ExpectNear(actual.keypoints[i], expected.keypoints[i], 1e-9, std::string(kKeypointNames[i]));
  }
  ExpectSameVertexSet(actual.mesh, expected.mesh, 1e-6);
  EXPECT_NEAR(actual.dims.length, expected.dims.length, 1e-6);
  EXPECT_NEAR(actual.dims.width, expected.dims.width, 1e-6);
  EXPECT_NEAR(actual.dims.height, expected.dims.height, 1e-6);
}

// ---------------------------------------------------------------------------------------------
// glTF round trips.

TEST(AssetGltfTest, GlbRoundTripIsExact) {
  TempDir dir;
  const CarAsset asset = MakeTestAsset();
  WriteCarAssetGltf(asset, dir.File("car.glb"));
  ExpectSameAsset(LoadCarAsset(dir.File("car.glb")), asset);
}

TEST(AssetGltfTest, GltfRoundTripIsExact) {
  TempDir dir;
  const CarAsset asset = MakeTestAsset();
  WriteCarAssetGltf(asset, dir.File("car.gltf"));
  ExpectSameAsset(LoadCarAsset(dir.File("car.gltf")), asset);
}

TEST(AssetGltfTest, RoundTripKeepsUnusedMaterialsAndAwkwardNumbers) {
  TempDir dir;
  CarAsset asset = MakeTestAsset();
  asset.materials.push_back({"spare", Eigen::Vector3f(0.1f, 0.2f, 0.3f), 1.0f, 1.0f});
  asset.keypoints[4] = Eigen::Vector3d(-0.1 / 3.0, 1e-17, 3.5 - 1e-13);
  asset.mesh.vertices[0] += Eigen::Vector3f(1e-7f, -3e-8f, 0.0f);
  FinalizeCarAsset(asset, "test");
  for (const std::string name : {"car.glb", "car.gltf"}) {
    WriteCarAssetGltf(asset, dir.File(name));
    ExpectSameAsset(LoadCarAsset(dir.File(name)), asset);
  }
}

TEST(AssetGltfTest, OutputIsDeterministic) {
  TempDir dir;
  const CarAsset asset = MakeTestAsset();
  for (const std::string ext : {".glb", ".gltf"}) {
    WriteCarAssetGltf(asset, dir.File("a" + ext));
    WriteCarAssetGltf(asset, dir.File("b" + ext));
    const std::string first = ReadFile(dir.File("a" + ext));
    EXPECT_FALSE(first.empty());
    EXPECT_EQ(first, ReadFile(dir.File("b" + ext))) << ext;
    WriteCarAssetGltf(asset, dir.File("a" + ext));  // overwrite in place
    EXPECT_EQ(first, ReadFile(dir.File("a" + ext))) << ext;
  }
  // Atomic writes leave no temporary files behind.
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir.path())) {
    EXPECT_NE(entry.path().filename().string().rfind(".tmp", 0), 0u) << entry.path();
    ++files;
  }
  EXPECT_EQ(files, 4);
  EXPECT_EQ(ReadFile(dir.File("a.glb")).substr(0, 4), "glTF");
  EXPECT_THAT(ReadFile(dir.File("a.gltf")), HasSubstr("data:application/octet-stream;base64,"));
}

TEST(AssetGltfTest, FileUsesGltfAxesAndLayout) {
  TempDir dir;
  const CarAsset asset = MakeTestAsset();
  WriteCarAssetGltf(asset, dir.File("car.gltf"));
  tinygltf::Model model = ReadGltfModel(dir.File("car.gltf"));

  EXPECT_EQ(model.asset.generator, "sparksim");
  EXPECT_EQ(model.asset.version, "2.0");
  ASSERT_EQ(model.scenes.size(), 1u);
  ASSERT_EQ(model.scenes[0].nodes.size(), 1u);
  EXPECT_EQ(model.buffers.size(), 1u);
  const tinygltf::Node& root = model.nodes[model.scenes[0].nodes[0]];
  EXPECT_EQ(root.name, "test_car");
  EXPECT_EQ(root.children.size(), 2u + kNumKeypoints);

  // Body: vehicle corner (1, 2, 3) is stored as glTF (x left, y up, z forward) = (2, 3, 1).
  const tinygltf::Node& body = NodeNamed(model, "body");
  ASSERT_GE(body.mesh, 0);
  ASSERT_EQ(model.meshes[body.mesh].primitives.size(), 1u);
  const tinygltf::Primitive& primitive = model.meshes[body.mesh].primitives[0];
  EXPECT_EQ(primitive.mode, TINYGLTF_MODE_TRIANGLES);
  EXPECT_EQ(primitive.material, 0);
  const int position_index = primitive.attributes.at("POSITION");
  const tinygltf::Accessor& positions = model.accessors[position_index];
  EXPECT_EQ(positions.componentType, TINYGLTF_COMPONENT_TYPE_FLOAT);
  EXPECT_EQ(positions.type, TINYGLTF_TYPE_VEC3);
  EXPECT_EQ(positions.count, 8u);  // the part's own vertices only
  EXPECT_EQ(positions.minValues, (std::vector<double>{-2.0, 0.0, -1.0}));
  EXPECT_EQ(positions.maxValues, (std::vector<double>{2.0, 3.0, 1.0}));
  const std::vector<Eigen::Vector3f> stored = ReadPositions(model, position_index);
  EXPECT_NE(std::find(stored.begin(), stored.end(), Eigen::Vector3f(2.0f, 3.0f, 1.0f)),
            stored.end());
  EXPECT_EQ(std::find(stored.begin(), stored.end(), Eigen::Vector3f(1.0f, 2.0f, 3.0f)),
            stored.end());
  const tinygltf::Accessor& indices = model.accessors[primitive.indices];
  EXPECT_EQ(indices.componentType, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT);
  EXPECT_EQ(indices.count, 36u);

  // Keypoint nodes carry their position as translation, in glTF axes.
  const tinygltf::Node& wheel = NodeNamed(model, "kp_wheel_front_left");  // vehicle (0.7, 2, 0.31)
  EXPECT_EQ(wheel.translation, (std::vector<double>{2.0, 0.31, 0.7}));
  const tinygltf::Node& camera = NodeNamed(model, "kp_top_camera");  // vehicle (-0.1, 0, 3.5)
  EXPECT_EQ(camera.translation, (std::vector<double>{0.0, 3.5, -0.1}));

  // Materials in asset order, base colour with alpha 1.
  ASSERT_EQ(model.materials.size(), 2u);
  EXPECT_EQ(model.materials[0].name, "livery");
  EXPECT_EQ(model.materials[0].pbrMetallicRoughness.baseColorFactor,
            (std::vector<double>{0.7f, 0.04f, 0.04f, 1.0}));
  EXPECT_EQ(model.materials[0].pbrMetallicRoughness.metallicFactor, 0.3f);
  EXPECT_EQ(model.materials[1].pbrMetallicRoughness.roughnessFactor, 0.8f);
}

TEST(AssetGltfTest, AxisMappingIsAProperRotation) {
  const Eigen::Vector3d p(1.0, 2.0, 3.0);
  EXPECT_EQ(GltfFromVehicle(p), Eigen::Vector3d(2.0, 3.0, 1.0));
  EXPECT_EQ(VehicleFromGltf(GltfFromVehicle(p)), p);
  Eigen::Matrix3d m;
  for (int i = 0; i < 3; ++i) m.col(i) = GltfFromVehicle(Eigen::Vector3d::Unit(i));
  EXPECT_EQ(m.determinant(), 1.0);
}

TEST(AssetGltfTest, ReaderHandlesIndexTypesStridesAndNonIndexedPrimitives) {
  TempDir dir;
  const CarAsset asset = MakeTestAsset();
  // One primitive per part, written with tinygltf independently of WriteCarAssetGltf.
  for (const int index_type :
       {0, TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE, TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT,
        TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT}) {
    SCOPED_TRACE(index_type);
    tinygltf::Model model;
    model.asset.version = "2.0";
    model.buffers.emplace_back();
    std::vector<unsigned char>& bytes = model.buffers[0].data;
    for (const Material& m : asset.materials) {
      tinygltf::Material material;
      material.name = m.name;
      material.pbrMetallicRoughness.baseColorFactor = {m.base_color.x(), m.base_color.y(),
                                                       m.base_color.z(), 1.0};
      material.pbrMetallicRoughness.metallicFactor = m.metallic;
      material.pbrMetallicRoughness.roughnessFactor = m.roughness;
      model.materials.push_back(material);
    }
    tinygltf::Node root;
    root.name = "hand_made";
    model.nodes.push_back(root);
    for (const MeshPart& part : asset.parts) {
      // Positions with a 16-byte stride (4 bytes of padding), all vertices of the asset.
      std::vector<Eigen::Vector3f> points;
      std::vector<std::uint32_t> indices;
      for (std::uint32_t t = part.first_triangle; t < part.first_triangle + part.num_triangles;
           ++t) {
        for (int k = 0; k < 3; ++k) {
          const int v = asset.mesh.triangles[t][k];
          if (index_type == 0) {
            points.push_back(asset.mesh.vertices[v]);
          } else {
            indices.push_back(static_cast<std::uint32_t>(v));
          }
        }
      }
      if (index_type != 0) points = asset.mesh.vertices;
      const std::size_t offset = bytes.size();
      for (const Eigen::Vector3f& v : points) {
        const Eigen::Vector3f g = GltfFromVehicle(v.cast<double>()).cast<float>();
        const float padded[4] = {g.x(), g.y(), g.z(), -1.0f};
        const auto* p = reinterpret_cast<const unsigned char*>(padded);
        bytes.insert(bytes.end(), p, p + sizeof(padded));
      }
      tinygltf::BufferView view;
      view.buffer = 0;
      view.byteOffset = offset;
      view.byteLength = bytes.size() - offset;
      view.byteStride = 16;
      model.bufferViews.push_back(view);
      tinygltf::Accessor positions;
      positions.bufferView = static_cast<int>(model.bufferViews.size()) - 1;
      positions.componentType = TINYGLTF_COMPONENT_TYPE_FLOAT;
      positions.type = TINYGLTF_TYPE_VEC3;
      positions.count = points.size();
      positions.minValues = {-10, -10, -10};
      positions.maxValues = {10, 10, 10};
      model.accessors.push_back(positions);
      tinygltf::Primitive primitive;
      primitive.attributes["POSITION"] = static_cast<int>(model.accessors.size()) - 1;
      primitive.material = part.material;
      primitive.mode = TINYGLTF_MODE_TRIANGLES;
      if (index_type != 0) {
        const std::size_t index_offset = bytes.size();
        for (std::uint32_t i : indices) {
          if (index_type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE) {
            bytes.push_back(static_cast<unsigned char>(i));
          } else if (index_type == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT) {
            const std::uint16_t v = static_cast<std::uint16_t>(i);
            const auto* p = reinterpret_cast<const unsigned char*>(&v);
            bytes.insert(bytes.end(), p, p + sizeof(v));
          } else {
            const auto* p = reinterpret_cast<const unsigned char*>(&i);
            bytes.insert(bytes.end(), p, p + sizeof(i));
          }
        }
        tinygltf::BufferView index_view;
        index_view.buffer = 0;
        index_view.byteOffset = index_offset;
        index_view.byteLength = bytes.size() - index_offset;
        model.bufferViews.push_back(index_view);
        while (bytes.size() % 4 != 0) bytes.push_back(0);
        tinygltf::Accessor index_accessor;
        index_accessor.bufferView = static_cast<int>(model.bufferViews.size()) - 1;
        index_accessor.componentType = index_type;
        index_accessor.type = TINYGLTF_TYPE_SCALAR;
        index_accessor.count = indices.size();
        model.accessors.push_back(index_accessor);
        primitive.indices = static_cast<int>(model.accessors.size()) - 1;
      }
      tinygltf::Mesh mesh;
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
      node.name = "kp_" + std::string(kKeypointNames[i]);
      const Eigen::Vector3d t = GltfFromVehicle(asset.keypoints[i]);
      node.translation = {t.x(), t.y(), t.z()};
      model.nodes.push_back(node);
      model.nodes[0].children.push_back(static_cast<int>(model.nodes.size()) - 1);
    }
    tinygltf::Scene scene;
    scene.nodes = {0};
    model.scenes.push_back(scene);
    model.defaultScene = 0;
    const std::string path = dir.File("hand_" + std::to_string(index_type) + ".glb");
    WriteGltfModel(model, path);

    const CarAsset loaded = LoadCarAsset(path);
    EXPECT_EQ(loaded.name, "hand_made");
    ExpectSameTriangles(loaded.mesh, asset.mesh);
    EXPECT_EQ(loaded.parts, asset.parts);
    EXPECT_EQ(loaded.materials, asset.materials);
    EXPECT_EQ(loaded.keypoints, asset.keypoints);
    EXPECT_EQ(loaded.dims, asset.dims);
    // Indexed primitives keep only the vertices they use: 8 per box, not the whole array.
    EXPECT_EQ(loaded.mesh.vertices.size(), index_type == 0 ? 72u : 16u);
  }
}

TEST(AssetGltfTest, NodeTransformsAndMirroringAreApplied) {
  TempDir dir;
  const CarAsset asset = MakeTestAsset();
  const std::string path = dir.File("turned.gltf");
  WriteMutatedGltf(dir, path, [](tinygltf::Model& model) {
    // Root turned 180 deg about glTF +Y (up): vehicle (x, y, z) -> (-x, -y, z).
    model.nodes[model.scenes[0].nodes[0]].rotation = {0.0, 1.0, 0.0, 0.0};
    // The body mirrored across glTF x = 0 (vehicle y = 0) by a matrix: negative determinant.
    NodeNamed(model, "body").matrix = {-1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
  });
  const CarAsset loaded = LoadCarAsset(path);
  ASSERT_EQ(loaded.mesh.vertices.size(), asset.mesh.vertices.size());
  for (std::size_t i = 0; i < asset.mesh.vertices.size(); ++i) {
    const Eigen::Vector3d v = asset.mesh.vertices[i].cast<double>();
    const bool body = i < 8;
    const Eigen::Vector3d expected(-v.x(), body ? v.y() : -v.y(), v.z());
    ExpectNear(loaded.mesh.vertices[i].cast<double>(), expected, 1e-6, "vertex");
  }
  for (int i = 0; i < kNumKeypoints; ++i) {
    const Eigen::Vector3d& p = asset.keypoints[i];
    ExpectNear(loaded.keypoints[i], Eigen::Vector3d(-p.x(), -p.y(), p.z()), 1e-12,
               std::string(kKeypointNames[i]));
  }
  // The mirrored body still winds counter-clockwise seen from outside.
  const Eigen::Vector3d centre = MeshBounds(loaded.mesh).center();
  const MeshPart& body = loaded.parts[0];
  for (std::uint32_t t = body.first_triangle; t < body.first_triangle + body.num_triangles; ++t) {
    const Eigen::Vector3i& tri = loaded.mesh.triangles[t];
    const Eigen::Vector3d a = loaded.mesh.vertices[tri[0]].cast<double>();
    const Eigen::Vector3d b = loaded.mesh.vertices[tri[1]].cast<double>();
    const Eigen::Vector3d c = loaded.mesh.vertices[tri[2]].cast<double>();
    EXPECT_GT((b - a).cross(c - a).dot((a + b + c) / 3.0 - centre), 0.0) << "triangle " << t;
  }
}

TEST(AssetGltfTest, Eav24RoundTripsThroughGlb) {
  TempDir dir;
  CarAsset car = CompactPerPart(BuildEav24());
  FinalizeCarAsset(car, "BuildEav24");
  WriteCarAssetGltf(car, dir.File("eav24.glb"));
  ExpectSameAsset(LoadCarAsset(dir.File("eav24.glb")), car);
}

// ---------------------------------------------------------------------------------------------
// Bad glTF input.

TEST(AssetGltfTest, MissingKeypointNodeIsAnInputError) {
  TempDir dir;
  const std::string path = dir.File("bad.gltf");
  WriteMutatedGltf(dir, path,
                   [](tinygltf::Model& model) { NodeNamed(model, "kp_top_camera").name = "cam"; });
  const InputError e = CatchInputError([&] { LoadCarAsset(path); });
  EXPECT_EQ(e.file(), path);
  EXPECT_EQ(e.key(), "kp_top_camera");
  EXPECT_THAT(e.what(), HasSubstr("missing keypoint node kp_top_camera"));
}

TEST(AssetGltfTest, DuplicateKeypointNodeIsAnInputError) {
  TempDir dir;
  const std::string path = dir.File("bad.glb");
  WriteMutatedGltf(dir, path, [](tinygltf::Model& model) {
    NodeNamed(model, "kp_front_wing_left").name = "kp_top_camera";
  });
  const InputError e = CatchInputError([&] { LoadCarAsset(path); });
  EXPECT_EQ(e.file(), path);
  EXPECT_EQ(e.key(), "kp_top_camera");
  EXPECT_THAT(e.what(), HasSubstr("duplicate keypoint node kp_top_camera"));
}

TEST(AssetGltfTest, UnknownKeypointNodeListsTheExpectedNames) {
  TempDir dir;
  const std::string path = dir.File("bad.glb");
  WriteMutatedGltf(dir, path, [](tinygltf::Model& model) {
    NodeNamed(model, "kp_top_camera").name = "kp_nose";
  });
  const InputError e = CatchInputError([&] { LoadCarAsset(path); });
  EXPECT_EQ(e.key(), "kp_nose");
  EXPECT_THAT(e.what(), HasSubstr("kp_wheel_front_left"));
  EXPECT_THAT(e.what(), HasSubstr("kp_rear_wing_right"));
}

TEST(AssetGltfTest, NanVertexIsAnInputError) {
  TempDir dir;
  const std::string path = dir.File("bad.gltf");
  WriteMutatedGltf(dir, path, [](tinygltf::Model& model) {
    // The body's first position comes first in the buffer.
    const float nan = std::numeric_limits<float>::quiet_NaN();
    std::memcpy(model.buffers[0].data.data() + sizeof(float), &nan, sizeof(nan));
  });
  const InputError e = CatchInputError([&] { LoadCarAsset(path); });
  EXPECT_EQ(e.file(), path);
  EXPECT_EQ(e.key(), "body");
  EXPECT_THAT(e.what(), HasSubstr("not finite"));
}

TEST(AssetGltfTest, EmptyMeshIsAnInputError) {
  TempDir dir;
  const std::string path = dir.File("bad.glb");
  WriteMutatedGltf(dir, path, [](tinygltf::Model& model) {
    for (tinygltf::Node& node : model.nodes) node.mesh = -1;
  });
  const InputError e = CatchInputError([&] { LoadCarAsset(path); });
  EXPECT_EQ(e.file(), path);
  EXPECT_THAT(e.what(), HasSubstr("no triangles"));
}

TEST(AssetGltfTest, NonTrianglePrimitivesAloneAreAnInputError) {
  TempDir dir;
  const std::string path = dir.File("lines.glb");
  WriteMutatedGltf(dir, path, [](tinygltf::Model& model) {
    for (tinygltf::Mesh& mesh : model.meshes) mesh.primitives[0].mode = TINYGLTF_MODE_LINE;
  });
  const InputError e = CatchInputError([&] { LoadCarAsset(path); });
  EXPECT_THAT(e.what(), HasSubstr("no triangle primitives"));
}

TEST(AssetGltfTest, MissingOrCorruptFileIsAnInputError) {
  TempDir dir;
  for (const std::string name : {"nothing.glb", "nothing.gltf", "nothing.obj"}) {
    const InputError e = CatchInputError([&] { LoadCarAsset(dir.File(name)); });
    EXPECT_EQ(e.file(), dir.File(name));
  }
  WriteText(dir.File("corrupt.glb"), "glTF this is not a binary glTF");
  EXPECT_EQ(CatchInputError([&] { LoadCarAsset(dir.File("corrupt.glb")); }).file(),
            dir.File("corrupt.glb"));
  WriteText(dir.File("corrupt.gltf"), "{\"asset\": {\"version\": \"2.0\"}, \"nodes\": [");
  EXPECT_EQ(CatchInputError([&] { LoadCarAsset(dir.File("corrupt.gltf")); }).file(),
            dir.File("corrupt.gltf"));
}

TEST(AssetGltfTest, MillimetreGlbIsRefusedWithAHint) {
  TempDir dir;
  CarAsset asset = MakeTestAsset();
  for (Eigen::Vector3f& v : asset.mesh.vertices) v *= 1000.0f;
  for (Eigen::Vector3d& p : asset.keypoints) p *= 1000.0;
  WriteCarAssetGltf(asset, dir.File("mm.glb"));
  const InputError e = CatchInputError([&] { LoadCarAsset(dir.File("mm.glb")); });
  EXPECT_EQ(e.file(), dir.File("mm.glb"));
  EXPECT_THAT(e.what(), HasSubstr("larger than 20 m: probably millimetres; use --scale 0.001"));
  EXPECT_THAT(e.what(), HasSubstr("2000 x 4000 x 3500"));

  AssetLoadOptions options;
  options.scale = 0.001;
  const CarAsset scaled = LoadCarAsset(dir.File("mm.glb"), options);
  ExpectSameGeometry(scaled, MakeTestAsset());
}

TEST(AssetGltfTest, OffCentreMeshIsRefusedUnlessRecentred) {
  TempDir dir;
  const CarAsset asset = MakeTestAsset();
  CarAsset moved = asset;
  const Eigen::Vector3d offset(0.5, -0.25, 0.1);
  for (Eigen::Vector3f& v : moved.mesh.vertices) v += offset.cast<float>();
  for (Eigen::Vector3d& p : moved.keypoints) p += offset;
  WriteCarAssetGltf(moved, dir.File("moved.glb"));

  const InputError e = CatchInputError([&] { LoadCarAsset(dir.File("moved.glb")); });
  EXPECT_THAT(e.what(), HasSubstr("bottom centre"));
  EXPECT_THAT(e.what(), HasSubstr("--recentre"));

  AssetLoadOptions options;
  options.recentre = true;
  const CarAsset recentred = LoadCarAsset(dir.File("moved.glb"), options);
  ASSERT_EQ(recentred.mesh.vertices.size(), asset.mesh.vertices.size());
  for (std::size_t i = 0; i < asset.mesh.vertices.size(); ++i) {
    ExpectNear(recentred.mesh.vertices[i].cast<double>(), asset.mesh.vertices[i].cast<double>(),
               1e-6, "vertex " + std::to_string(i));
  }
  for (int i = 0; i < kNumKeypoints; ++i) {
    ExpectNear(recentred.keypoints[i], asset.keypoints[i], 1e-6, std::string(kKeypointNames[i]));
  }
  EXPECT_NEAR(recentred.dims.height, 3.5, 1e-6);

  // Within the 2 cm tolerance nothing is refused or moved.
  CarAsset nudged = asset;
  for (Eigen::Vector3f& v : nudged.mesh.vertices) v.x() += 0.015f;
  WriteCarAssetGltf(nudged, dir.File("nudged.glb"));
  EXPECT_EQ(LoadCarAsset(dir.File("nudged.glb")).mesh, nudged.mesh);
}

// ---------------------------------------------------------------------------------------------
// FinalizeCarAsset.

TEST(FinalizeCarAssetTest, SetsDimsFromTheBox) {
  CarAsset asset = MakeTestAsset();
  asset.dims = {};
  FinalizeCarAsset(asset, "test");
  EXPECT_EQ(asset.dims, (CarDimensions{2.0, 4.0, 3.5}));
  const Eigen::AlignedBox3d box = MeshBounds(asset.mesh);
  EXPECT_EQ(box.min(), Eigen::Vector3d(-1.0, -2.0, 0.0));
  EXPECT_EQ(box.max(), Eigen::Vector3d(1.0, 2.0, 3.5));
}

TEST(FinalizeCarAssetTest, RejectsBrokenAssets) {
  auto error_of = [](const std::function<void(CarAsset&)>& edit) {
    CarAsset asset = MakeTestAsset();
    edit(asset);
    return CatchInputError([&] { FinalizeCarAsset(asset, "source.glb"); });
  };
  EXPECT_THAT(error_of([](CarAsset& a) { a.parts[1].first_triangle = 11; }).what(),
              HasSubstr("expected 12"));
  EXPECT_THAT(error_of([](CarAsset& a) { a.parts.pop_back(); }).what(),
              HasSubstr("cover 12 of 24"));
  EXPECT_EQ(error_of([](CarAsset& a) { a.parts[1].material = 2; }).key(), "hoop");
  EXPECT_THAT(error_of([](CarAsset& a) { a.mesh.triangles[3][1] = 99; }).what(),
              HasSubstr("vertex 99"));
  EXPECT_THAT(error_of([](CarAsset& a) {
                a.mesh.vertices[2].z() = std::numeric_limits<float>::infinity();
              }).what(),
              HasSubstr("not finite"));
  EXPECT_EQ(error_of([](CarAsset& a) { a.keypoints[6].x() = NAN; }).key(), "front_wing_right");
  // 6 cm outside the box: outside the 5 cm margin.
  EXPECT_EQ(error_of([](CarAsset& a) { a.keypoints[4].z() = 3.56; }).key(), "top_camera");
  EXPECT_THAT(error_of([](CarAsset& a) {
                a.mesh = {};
                a.parts.clear();
              }).what(),
              HasSubstr("no triangles"));
  // A flat mesh: every vertex on z = 0.
  EXPECT_THAT(error_of([](CarAsset& a) {
                for (Eigen::Vector3f& v : a.mesh.vertices) v.z() = 0.0f;
              }).what(),
              HasSubstr("degenerate"));
  // All triangles with zero area, and then more than half of them.
  EXPECT_THAT(error_of([](CarAsset& a) {
                for (Eigen::Vector3i& t : a.mesh.triangles) t = Eigen::Vector3i(t[0], t[0], t[1]);
              }).what(),
              HasSubstr("24 of 24 triangles have zero area"));
  EXPECT_THAT(error_of([](CarAsset& a) {
                for (int i = 0; i < 13; ++i) {
                  Eigen::Vector3i& t = a.mesh.triangles[i];
                  t = Eigen::Vector3i(t[0], t[1], t[0]);
                }
              }).what(),
              HasSubstr("13 of 24 triangles have zero area"));
}

TEST(FinalizeCarAssetTest, AcceptsKeypointsWithinTheMargin) {
  CarAsset asset = MakeTestAsset();
  asset.keypoints[4].z() = 3.54;   // 4 cm above the box
  asset.keypoints[0].y() = 2.049;  // 4.9 cm beside it
  FinalizeCarAsset(asset, "test");
  EXPECT_EQ(asset.keypoints[4].z(), 3.54);
}

TEST(FinalizeCarAssetTest, AcceptsUpToHalfDegenerateTriangles) {
  CarAsset asset = MakeTestAsset();
  for (int i = 0; i < 12; ++i) {
    Eigen::Vector3i& t = asset.mesh.triangles[i];
    t = Eigen::Vector3i(t[0], t[1], t[0]);
  }
  FinalizeCarAsset(asset, "test");
  EXPECT_EQ(asset.dims, (CarDimensions{2.0, 4.0, 3.5}));
}

TEST(FinalizeCarAssetTest, InvalidOptionsAreInputErrors) {
  CarAsset asset = MakeTestAsset();
  AssetLoadOptions options;
  options.scale = 0.0;
  EXPECT_EQ(CatchInputError([&] { FinalizeCarAsset(asset, "x", options); }).key(), "scale");
  options.scale = 1.0;
  options.max_extent_m = NAN;
  EXPECT_EQ(CatchInputError([&] { LoadCarAsset("whatever.glb", options); }).key(), "max_extent_m");
}

TEST(AssetInfoJsonTest, SummarisesTheAsset) {
  const CarAsset asset = MakeTestAsset();
  using Json = nlohmann::ordered_json;
  const Json info = Json::parse(AssetInfoJson(asset));
  EXPECT_EQ(info.begin().key(), "name");
  EXPECT_EQ(info["name"], "test_car");
  EXPECT_EQ(info["dims"]["length_m"], 2.0);
  EXPECT_EQ(info["dims"]["width_m"], 4.0);
  EXPECT_EQ(info["dims"]["height_m"], 3.5);
  EXPECT_EQ(info["box"]["min"], Json::array({-1.0, -2.0, 0.0}));
  EXPECT_EQ(info["box"]["max"], Json::array({1.0, 2.0, 3.5}));
  ASSERT_EQ(info["keypoints"].size(), 9u);
  EXPECT_EQ(info["keypoints"][4]["index"], 4);
  EXPECT_EQ(info["keypoints"][4]["name"], "top_camera");
  EXPECT_EQ(info["keypoints"][4]["vehicle"], Json::array({-0.1, 0.0, 3.5}));
  EXPECT_EQ(info["triangles"], 24);
  EXPECT_EQ(info["vertices"], 16);
  ASSERT_EQ(info["parts"].size(), 2u);
  EXPECT_EQ(info["parts"][1]["name"], "hoop");
  EXPECT_EQ(info["parts"][1]["material"], "carbon");
  EXPECT_EQ(info["parts"][1]["triangles"], 12);
  ASSERT_EQ(info["materials"].size(), 2u);
  EXPECT_EQ(info["materials"][0]["name"], "livery");
  EXPECT_EQ(info["materials"][0]["base_color"], Json::array({0.7, 0.04, 0.04}));
  EXPECT_EQ(info["materials"][0]["metallic"], 0.3);
  EXPECT_EQ(info["materials"][1]["roughness"], 0.8);
}

// ---------------------------------------------------------------------------------------------
// The assimp path with a keypoints.yaml sidecar.

struct MeshFormat {
  const char* extension;
  std::string (*text)(const CarAsset&, Axes, double);
};

void PrintTo(const MeshFormat& format, std::ostream* out) { *out << format.extension; }

class AssimpFormatTest : public ::testing::TestWithParam<MeshFormat> {};

TEST_P(AssimpFormatTest, AgreesWithTheGltfAsset) {
  TempDir dir;
  const CarAsset asset = MakeTestAsset();
  WriteCarAssetGltf(asset, dir.File("car.glb"));
  const CarAsset from_gltf = LoadCarAsset(dir.File("car.glb"));
  const std::string mesh = dir.File(std::string("car.") + GetParam().extension);
  WriteText(mesh, GetParam().text(asset, Axes::kGltf, 1.0));
  WriteText(dir.File("keypoints.yaml"), SidecarText(asset, Axes::kGltf, 1.0));
  const CarAsset from_assimp = LoadCarAsset(mesh);
  ExpectSameGeometry(from_assimp, from_gltf);
}

INSTANTIATE_TEST_SUITE_P(Formats, AssimpFormatTest,
                         ::testing::Values(MeshFormat{"obj", &ObjText}, MeshFormat{"stl", &StlText},
                                           MeshFormat{"ply", &PlyText}),
                         [](const auto& info) { return std::string(info.param.extension); });

TEST(AssimpAssetTest, ObjKeepsPartsAndTheirOrder) {
  TempDir dir;
  const CarAsset asset = MakeTestAsset();
  WriteText(dir.File("car.obj"), ObjText(asset, Axes::kGltf, 1.0));
  WriteText(dir.File("keypoints.yaml"), SidecarText(asset, Axes::kGltf, 1.0));
  const CarAsset loaded = LoadCarAsset(dir.File("car.obj"));
  ASSERT_EQ(loaded.parts.size(), 2u);
  EXPECT_EQ(loaded.parts[0].name, "body");
  EXPECT_EQ(loaded.parts[1].name, "hoop");
  EXPECT_EQ(loaded.parts[1].first_triangle, 12u);
  EXPECT_EQ(loaded.parts[1].num_triangles, 12u);
  EXPECT_EQ(loaded.name, "car");
  // Same triangles in the same order, corner for corner.
  for (std::size_t t = 0; t < asset.mesh.triangles.size(); ++t) {
    for (int k = 0; k < 3; ++k) {
      ExpectNear(loaded.mesh.vertices[loaded.mesh.triangles[t][k]].cast<double>(),
                 asset.mesh.vertices[asset.mesh.triangles[t][k]].cast<double>(), 1e-6,
                 "triangle " + std::to_string(t));
    }
  }
}

TEST(AssimpAssetTest, VehicleAxesAndSidecarScale) {
  TempDir dir;
  const CarAsset asset = MakeTestAsset();
  WriteText(dir.File("car.obj"), ObjText(asset, Axes::kVehicle, 1000.0));
  WriteText(dir.File("keypoints.yaml"),
            SidecarText(asset, Axes::kVehicle, 1000.0, "", "scale: 0.001  # millimetres\n"));
  ExpectSameGeometry(LoadCarAsset(dir.File("car.obj")), asset);
}

TEST(AssimpAssetTest, MillimetreObjNeedsScale) {
  TempDir dir;
  const CarAsset asset = MakeTestAsset();
  WriteText(dir.File("car_mm.obj"), ObjText(asset, Axes::kGltf, 1000.0));
  WriteText(dir.File("kp_mm.yaml"), SidecarText(asset, Axes::kGltf, 1000.0));
  AssetLoadOptions options;
  options.keypoints_yaml = dir.File("kp_mm.yaml");

  const InputError e = CatchInputError([&] { LoadCarAsset(dir.File("car_mm.obj"), options); });
  EXPECT_EQ(e.file(), dir.File("car_mm.obj"));
  EXPECT_THAT(e.what(), HasSubstr("probably millimetres"));
  EXPECT_THAT(e.what(), HasSubstr("--scale 0.001"));

  options.scale = 0.001;
  ExpectSameGeometry(LoadCarAsset(dir.File("car_mm.obj"), options), asset);
}

TEST(AssimpAssetTest, MissingSidecarNamesTheExpectedFile) {
  TempDir dir;
  WriteText(dir.File("car.obj"), ObjText(MakeTestAsset(), Axes::kGltf, 1.0));
  const InputError e = CatchInputError([&] { LoadCarAsset(dir.File("car.obj")); });
  EXPECT_EQ(e.file(), dir.File("keypoints.yaml"));
  EXPECT_THAT(e.what(), HasSubstr("keypoint sidecar not found"));

  AssetLoadOptions options;
  options.keypoints_yaml = dir.File("elsewhere.yaml");
  EXPECT_EQ(CatchInputError([&] { LoadCarAsset(dir.File("car.obj"), options); }).file(),
            dir.File("elsewhere.yaml"));
}

// An ASCII STL cut off between two facets reads in assimp as a smaller, complete mesh: it is
// refused by its missing `endsolid` line. Binary STLs carry their triangle count.
TEST(AssimpAssetTest, TruncatedStlIsRefused) {
  TempDir dir;
  const CarAsset asset = MakeTestAsset();
  const std::string text = StlText(asset, Axes::kGltf, 1.0);
  WriteText(dir.File("keypoints.yaml"), SidecarText(asset, Axes::kGltf, 1.0));
  const std::size_t cut = text.rfind("endfacet");
  ASSERT_NE(cut, std::string::npos);
  WriteText(dir.File("car.stl"), text.substr(0, cut + 9));  // ends after a whole facet
  const InputError e = CatchInputError([&] { LoadCarAsset(dir.File("car.stl")); });
  EXPECT_EQ(e.file(), dir.File("car.stl"));
  EXPECT_THAT(e.what(), HasSubstr("cut off"));
  WriteText(dir.File("car.stl"), text + "\n\n");  // trailing blank lines are fine
  EXPECT_NO_THROW(LoadCarAsset(dir.File("car.stl")));
}

TEST(AssimpAssetTest, SidecarUnknownKeyNamesFileLineAndKey) {
  TempDir dir;
  const CarAsset asset = MakeTestAsset();
  WriteText(dir.File("car.obj"), ObjText(asset, Axes::kGltf, 1.0));
  const std::string sidecar = dir.File("keypoints.yaml");
  WriteText(sidecar, SidecarText(asset, Axes::kGltf, 1.0, "", "colour: red\n"));
  const InputError e = CatchInputError([&] { LoadCarAsset(dir.File("car.obj")); });
  EXPECT_EQ(e.file(), sidecar);
  EXPECT_EQ(e.line(), 2);
  EXPECT_EQ(e.key(), "colour");
  EXPECT_THAT(e.what(), HasSubstr(sidecar + ":2"));
  EXPECT_THAT(e.what(), HasSubstr("colour"));
}

TEST(AssimpAssetTest, SidecarErrorsNameTheKeypoint) {
  TempDir dir;
  const CarAsset asset = MakeTestAsset();
  WriteText(dir.File("car.obj"), ObjText(asset, Axes::kGltf, 1.0));
  const std::string sidecar = dir.File("keypoints.yaml");

  WriteText(sidecar, SidecarText(asset, Axes::kGltf, 1.0, "top_camera"));
  InputError e = CatchInputError([&] { LoadCarAsset(dir.File("car.obj")); });
  EXPECT_EQ(e.file(), sidecar);
  EXPECT_EQ(e.key(), "keypoints.top_camera");
  EXPECT_THAT(e.what(), HasSubstr("missing keypoint top_camera"));

  std::string text = SidecarText(asset, Axes::kGltf, 1.0, "rear_wing_left");
  WriteText(sidecar, text + "  rear_wing_left: [1.0, 2.0]\n");
  e = CatchInputError([&] { LoadCarAsset(dir.File("car.obj")); });
  EXPECT_EQ(e.key(), "keypoints.rear_wing_left");
  EXPECT_EQ(e.line(), 11);
  EXPECT_THAT(e.what(), HasSubstr("[x, y, z]"));

  WriteText(sidecar, text + "  rear_wing_left: [1.0, 2.0, 3.0]\n  nose: [0, 0, 0]\n");
  e = CatchInputError([&] { LoadCarAsset(dir.File("car.obj")); });
  EXPECT_EQ(e.key(), "keypoints.nose");
  EXPECT_THAT(e.what(), HasSubstr("wheel_front_left"));

  WriteText(sidecar, "axes: yup\n" + text.substr(text.find('\n') + 1));
  e = CatchInputError([&] { LoadCarAsset(dir.File("car.obj")); });
  EXPECT_EQ(e.key(), "axes");
  EXPECT_EQ(e.line(), 1);
}

}  // namespace
}  // namespace sparksim
