#include "sparksim/render/scene_export.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <memory>
#include <numbers>
#include <string>
#include <string_view>
#include <vector>

#include <gtest/gtest.h>

#include "test_gltf.h"

#include "sparksim/core/error.h"
#include "sparksim/core/file_util.h"
#include "sparksim/io/camera_io.h"
#include "sparksim/render/stage.h"
#include "sparksim/scene/track.h"
#include "sparksim/shading/lights.h"

namespace sparksim {
namespace {

namespace fs = std::filesystem;

constexpr double kDegToRad = std::numbers::pi / 180.0;

std::string SourcePath(const std::string& relative) {
  return std::string(SPARKSIM_SOURCE_DIR) + "/" + relative;
}

// World (or vehicle) axes to glTF axes, written out independently of the code under test.
Eigen::Vector3d ToGltf(const Eigen::Vector3d& p) { return {p.y(), p.z(), p.x()}; }

tinygltf::Model LoadGltf(const std::string& path) { return testing::ReadGltfModel(path); }

int NodeIndex(const tinygltf::Model& model, const std::string& name) {
  for (std::size_t i = 0; i < model.nodes.size(); ++i) {
    if (model.nodes[i].name == name) return static_cast<int>(i);
  }
  ADD_FAILURE() << "no node named " << name;
  return -1;
}

Eigen::Matrix4d LocalMatrix(const tinygltf::Node& node) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  if (!node.matrix.empty()) {
    for (int i = 0; i < 16; ++i) m(i % 4, i / 4) = node.matrix[i];
    return m;
  }
  EXPECT_TRUE(node.rotation.empty() && node.scale.empty()) << node.name;
  if (!node.translation.empty()) {
    m.topRightCorner<3, 1>() =
        Eigen::Vector3d(node.translation[0], node.translation[1], node.translation[2]);
  }
  return m;
}

// The node's global transform: the product of the local transforms from the scene root.
Eigen::Matrix4d GlobalMatrix(const tinygltf::Model& model, int index) {
  std::map<int, int> parent;
  for (std::size_t i = 0; i < model.nodes.size(); ++i) {
    for (int child : model.nodes[i].children) parent[child] = static_cast<int>(i);
  }
  Eigen::Matrix4d m = LocalMatrix(model.nodes[index]);
  for (auto it = parent.find(index); it != parent.end(); it = parent.find(it->second)) {
    m = LocalMatrix(model.nodes[it->second]) * m;
  }
  return m;
}

Eigen::Vector3d Apply(const Eigen::Matrix4d& m, const Eigen::Vector3d& p) {
  return m.topLeftCorner<3, 3>() * p + m.topRightCorner<3, 1>();
}

std::vector<double> Numbers(const tinygltf::Value& value) {
  std::vector<double> out;
  for (std::size_t i = 0; i < value.ArrayLen(); ++i)
    out.push_back(value.Get(int(i)).GetNumberAsDouble());
  return out;
}

// Triangles of every primitive of the meshes in the subtree of `index`.
std::size_t SubtreeTriangles(const tinygltf::Model& model, int index) {
  const tinygltf::Node& node = model.nodes[index];
  std::size_t count = 0;
  if (node.mesh >= 0) {
    for (const tinygltf::Primitive& primitive : model.meshes[node.mesh].primitives) {
      count += model.accessors[primitive.indices].count / 3;
    }
  }
  for (int child : node.children) count += SubtreeTriangles(model, child);
  return count;
}

Eigen::Vector3d Position(const tinygltf::Model& model, int accessor_index, std::uint32_t i) {
  const tinygltf::Accessor& accessor = model.accessors[accessor_index];
  EXPECT_EQ(accessor.componentType, TINYGLTF_COMPONENT_TYPE_FLOAT);
  const tinygltf::BufferView& view = model.bufferViews[accessor.bufferView];
  float xyz[3];
  std::memcpy(
      xyz, model.buffers[view.buffer].data.data() + view.byteOffset + accessor.byteOffset + 12 * i,
      sizeof(xyz));
  return Eigen::Vector3d(xyz[0], xyz[1], xyz[2]);
}

std::uint32_t Index(const tinygltf::Model& model, int accessor_index, std::size_t i) {
  const tinygltf::Accessor& accessor = model.accessors[accessor_index];
  EXPECT_EQ(accessor.componentType, TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT);
  const tinygltf::BufferView& view = model.bufferViews[accessor.bufferView];
  std::uint32_t v;
  std::memcpy(
      &v, model.buffers[view.buffer].data.data() + view.byteOffset + accessor.byteOffset + 4 * i,
      sizeof(v));
  return v;
}

// One exported frame of yas_marina_straight with two cars (the second in the hairpin, with
// a livery), built once.
class SceneExportTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    stage_ = new Stage(LoadScene(SourcePath("scenes/yas_marina_straight.yaml")),
                       LoadCarAsset(SourcePath("assets/eav24/eav24.glb")));
    camera_ = new CameraConfig(LoadCameraYaml(SourcePath("assets/cameras/eav24_front_left.yaml")));
    world_from_cam_ =
        stage_->WorldFromCarOnTrack(10.0, 1.0, 5.0 * kDegToRad) * camera_->vehicle_from_cam;
    cars_ = new std::vector<CarPlacement>(2);
    (*cars_)[0].world_from_car = stage_->WorldFromCarOnTrack(40.0, -2.0, 10.0 * kDegToRad);
    (*cars_)[1].world_from_car = stage_->WorldFromCarOnTrack(1128.0, 3.0, -150.0 * kDegToRad);
    (*cars_)[1].livery = Eigen::Vector3f(0.1f, 0.6f, 0.2f);
    dir_ = new fs::path(fs::temp_directory_path() /
                        ("sparksim_scene_export_test_" + std::to_string(::getpid())));
    fs::create_directories(*dir_);
    path_ = new std::string((*dir_ / "scene.glb").string());
    SceneExportOptions options;
    options.seed = 7;
    options.ego_on_track = EgoOnTrack{10.0, 1.0, 5.0 * kDegToRad};
    ExportSceneGltf(*stage_, *camera_, world_from_cam_, *cars_, *path_, options);
    model_ = new tinygltf::Model(LoadGltf(*path_));
  }
  static void TearDownTestSuite() {
    std::error_code ignored;
    fs::remove_all(*dir_, ignored);
    delete model_;
    delete path_;
    delete dir_;
    delete cars_;
    delete camera_;
    delete stage_;
  }

  const tinygltf::Node& Node(const std::string& name) const {
    return model_->nodes.at(NodeIndex(*model_, name));
  }
  Eigen::Matrix4d Global(const std::string& name) const {
    return GlobalMatrix(*model_, NodeIndex(*model_, name));
  }

  static Stage* stage_;
  static CameraConfig* camera_;
  static Eigen::Isometry3d world_from_cam_;
  static std::vector<CarPlacement>* cars_;
  static fs::path* dir_;
  static std::string* path_;
  static tinygltf::Model* model_;
};

Stage* SceneExportTest::stage_ = nullptr;
CameraConfig* SceneExportTest::camera_ = nullptr;
Eigen::Isometry3d SceneExportTest::world_from_cam_ = Eigen::Isometry3d::Identity();
std::vector<CarPlacement>* SceneExportTest::cars_ = nullptr;
fs::path* SceneExportTest::dir_ = nullptr;
std::string* SceneExportTest::path_ = nullptr;
tinygltf::Model* SceneExportTest::model_ = nullptr;

TEST_F(SceneExportTest, HasTheNamedNodes) {
  EXPECT_EQ(model_->asset.generator, "sparksim");
  ASSERT_EQ(model_->scenes.size(), 1u);
  std::vector<std::string> roots;
  for (int n : model_->scenes[0].nodes) roots.push_back(model_->nodes[n].name);
  EXPECT_EQ(roots, (std::vector<std::string>{"track", "car_1", "car_2", "camera", "sun"}));
  for (const std::string car : {"car_1", "car_2"}) {
    std::vector<std::string> children;
    for (int n : Node(car).children) children.push_back(model_->nodes[n].name);
    std::vector<std::string> expected = {car + "_mesh"};
    for (std::string_view name : kKeypointNames)
      expected.push_back(car + "_kp_" + std::string(name));
    EXPECT_EQ(children, expected);
  }
  EXPECT_FALSE(Node("track").children.empty());
  EXPECT_GE(Node("camera").camera, 0);
  EXPECT_NE(std::find(model_->extensionsUsed.begin(), model_->extensionsUsed.end(),
                      "KHR_lights_punctual"),
            model_->extensionsUsed.end());
}

TEST_F(SceneExportTest, CarNodesPlaceCarPointsLikeTheStage) {
  const CarAsset& car = stage_->car();
  for (int i = 0; i < 2; ++i) {
    const Eigen::Matrix4d global = Global("car_" + std::to_string(i + 1));
    const Eigen::Isometry3d& world_from_car = (*cars_)[i].world_from_car;
    std::vector<Eigen::Vector3d> points(car.keypoints.begin(), car.keypoints.end());
    points.push_back(car.mesh.vertices.front().cast<double>());
    points.push_back(car.mesh.vertices.back().cast<double>());
    for (const Eigen::Vector3d& p : points) {
      EXPECT_LT((Apply(global, ToGltf(p)) - ToGltf(world_from_car * p)).norm(), 1e-9)
          << "car " << i + 1;
    }
  }
}

TEST_F(SceneExportTest, KeypointEmptiesSitAtTheWorldKeypoints) {
  const CarAsset& car = stage_->car();
  for (int i = 0; i < 2; ++i) {
    for (int k = 0; k < kNumKeypoints; ++k) {
      const std::string name =
          "car_" + std::to_string(i + 1) + "_kp_" + std::string(kKeypointNames[k]);
      const Eigen::Vector3d position = Global(name).topRightCorner<3, 1>();
      const Eigen::Vector3d expected = ToGltf((*cars_)[i].world_from_car * car.keypoints[k]);
      EXPECT_LT((position - expected).norm(), 1e-6) << name;
    }
  }
}

TEST_F(SceneExportTest, CarMeshIsTheAssetWithPerCarLivery) {
  const CarAsset& car = stage_->car();
  const int mesh_1 = Node("car_1_mesh").mesh;
  const int mesh_2 = Node("car_2_mesh").mesh;
  ASSERT_GE(mesh_1, 0);
  ASSERT_GE(mesh_2, 0);
  EXPECT_NE(mesh_1, mesh_2);  // car 2 has its own livery
  const tinygltf::Mesh& shared = model_->meshes[mesh_1];
  const tinygltf::Mesh& own = model_->meshes[mesh_2];
  ASSERT_EQ(shared.primitives.size(), car.parts.size());
  ASSERT_EQ(own.primitives.size(), car.parts.size());
  EXPECT_EQ(SubtreeTriangles(*model_, NodeIndex(*model_, "car_1")), car.mesh.triangles.size());

  for (std::size_t p = 0; p < car.parts.size(); ++p) {
    const MeshPart& part = car.parts[p];
    const Material& material = car.materials[part.material];
    const tinygltf::Primitive& a = shared.primitives[p];
    const tinygltf::Primitive& b = own.primitives[p];
    EXPECT_EQ(a.indices, b.indices);  // the same accessors
    EXPECT_EQ(a.attributes.at("POSITION"), b.attributes.at("POSITION"));
    const tinygltf::Material& ma = model_->materials[a.material];
    const tinygltf::Material& mb = model_->materials[b.material];
    EXPECT_EQ(ma.name, material.name);
    EXPECT_NEAR(ma.pbrMetallicRoughness.baseColorFactor[0], material.base_color.x(), 1e-6);
    EXPECT_NEAR(ma.pbrMetallicRoughness.roughnessFactor, material.roughness, 1e-6);
    if (material.name == "livery_primary") {
      EXPECT_EQ(mb.name, "livery_primary_car_2");
      EXPECT_NEAR(mb.pbrMetallicRoughness.baseColorFactor[1], 0.6, 1e-6);
    } else {
      EXPECT_EQ(a.material, b.material) << part.name;
    }

    // The part's first triangle, in the car frame, glTF axes.
    const Eigen::Vector3i& t = car.mesh.triangles[part.first_triangle];
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d v =
          Position(*model_, a.attributes.at("POSITION"), Index(*model_, a.indices, k));
      EXPECT_LT((v - ToGltf(car.mesh.vertices[t[k]].cast<double>())).norm(), 1e-6) << part.name;
    }
  }
  EXPECT_EQ(Numbers(Node("car_2").extras.Get("livery")), (std::vector<double>{0.1f, 0.6f, 0.2f}));
  EXPECT_FALSE(Node("car_1").extras.Has("livery"));
}

TEST_F(SceneExportTest, CameraNodeLooksAlongTheOpticalAxis) {
  const Eigen::Matrix4d global = Global("camera");
  const Eigen::Matrix3d r = global.topLeftCorner<3, 3>();
  const Eigen::Matrix3d world_r = world_from_cam_.linear();
  // glTF cameras look down local -Z, +Y up; ours look down z with y down.
  EXPECT_LT((r * Eigen::Vector3d(0, 0, -1) - ToGltf(world_r * Eigen::Vector3d::UnitZ())).norm(),
            1e-12);
  EXPECT_LT((r * Eigen::Vector3d(0, 1, 0) - ToGltf(-(world_r * Eigen::Vector3d::UnitY()))).norm(),
            1e-12);
  EXPECT_LT((r * Eigen::Vector3d(1, 0, 0) - ToGltf(world_r * Eigen::Vector3d::UnitX())).norm(),
            1e-12);
  EXPECT_LT((global.topRightCorner<3, 1>() - ToGltf(world_from_cam_.translation())).norm(), 1e-12);

  const tinygltf::Camera& camera = model_->cameras.at(Node("camera").camera);
  EXPECT_EQ(camera.type, "perspective");
  EXPECT_NEAR(camera.perspective.yfov, 2.0 * std::atan(1080.0 / (2.0 * 1371.0)), 1e-12);
  EXPECT_NEAR(camera.perspective.aspectRatio, 1920.0 / 1080.0, 1e-12);
  EXPECT_DOUBLE_EQ(camera.perspective.znear, 0.05);
  EXPECT_DOUBLE_EQ(camera.perspective.zfar, 2000.0);

  const tinygltf::Value& extras = Node("camera").extras;
  EXPECT_EQ(extras.Get("width").GetNumberAsInt(), 1920);
  EXPECT_EQ(extras.Get("height").GetNumberAsInt(), 1080);
  EXPECT_EQ(Numbers(extras.Get("dist")), camera_->intrinsics.dist);
  const std::vector<double> k = Numbers(extras.Get("K"));
  ASSERT_EQ(k.size(), 9u);
  EXPECT_DOUBLE_EQ(k[0], 1371.0);
  EXPECT_DOUBLE_EQ(k[2], 959.5);
  EXPECT_DOUBLE_EQ(k[5], 539.5);
}

// A camera rolled, pitched and yawed arbitrarily: the same mapping holds for every axis.
TEST_F(SceneExportTest, CameraNodeFollowsAnyCameraRotation) {
  Eigen::Isometry3d world_from_cam = Eigen::Isometry3d::Identity();
  world_from_cam.linear() = (Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(-0.3, Eigen::Vector3d::UnitY()) *
                             Eigen::AngleAxisd(1.9, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix();
  world_from_cam.translation() = Eigen::Vector3d(12.0, -3.0, 1.5);
  const std::string path = (*dir_ / "rotated.glb").string();
  ExportSceneGltf(*stage_, *camera_, world_from_cam, {}, path);
  const tinygltf::Model model = LoadGltf(path);
  const Eigen::Matrix4d global = GlobalMatrix(model, NodeIndex(model, "camera"));
  // A point on the optical axis 10 m ahead is at glTF camera-local (0, 0, -10); a point 1 m
  // below the axis (camera y = +1) at local y = -1.
  for (const Eigen::Vector3d& cv :
       {Eigen::Vector3d(0, 0, 10), Eigen::Vector3d(0, 1, 10), Eigen::Vector3d(2, 0, 5)}) {
    const Eigen::Vector3d local(cv.x(), -cv.y(), -cv.z());
    EXPECT_LT((Apply(global, local) - ToGltf(world_from_cam * cv)).norm(), 1e-9);
  }
  for (const tinygltf::Node& node : model.nodes) EXPECT_NE(node.name, "car_1") << "no cars given";
}

TEST_F(SceneExportTest, SunShinesFromTheSun) {
  const tinygltf::Node& node = Node("sun");
  ASSERT_TRUE(node.extensions.count("KHR_lights_punctual"));
  const int light = node.extensions.at("KHR_lights_punctual").Get("light").GetNumberAsInt();
  ASSERT_EQ(model_->lights.size(), 1u);
  ASSERT_EQ(light, 0);
  EXPECT_EQ(model_->lights[0].type, "directional");
  EXPECT_NEAR(model_->lights[0].intensity, stage_->scene().sun.intensity, 1e-6);
  // Light travels down the node's -Z: from the sun towards the scene.
  const Eigen::Vector3d travel = Global("sun").topLeftCorner<3, 3>() * Eigen::Vector3d(0, 0, -1);
  EXPECT_LT((travel - ToGltf(-stage_->scene().sun.DirectionToSun())).norm(), 1e-9);
  const Eigen::Matrix3d r = Global("sun").topLeftCorner<3, 3>();
  EXPECT_LT((r.transpose() * r - Eigen::Matrix3d::Identity()).norm(), 1e-12);
  EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
}

// The paint carries its clear coat; by day nothing glows and there are no floodlights. At
// night the sun is off, the lamp heads and rain light glow, and every floodlight is a spot at
// its place shining along its axis.
TEST_F(SceneExportTest, MaterialsAndNightLightsAreTheRenderersOwn) {
  const auto material = [](const tinygltf::Model& m, const std::string& name) {
    for (const tinygltf::Material& mat : m.materials) {
      if (mat.name.rfind(name, 0) == 0) return mat;
    }
    ADD_FAILURE() << "no material " << name;
    return tinygltf::Material{};
  };
  const tinygltf::Material paint = material(*model_, "livery_primary_car_2");
  ASSERT_TRUE(paint.extensions.count("KHR_materials_clearcoat"));
  EXPECT_EQ(
      paint.extensions.at("KHR_materials_clearcoat").Get("clearcoatFactor").GetNumberAsDouble(),
      1.0);
  EXPECT_EQ(material(*model_, "lamp_").emissiveFactor, (std::vector<double>{0, 0, 0}));
  for (const tinygltf::Node& node : model_->nodes) EXPECT_NE(node.name, "floodlights");

  Scene night = stage_->scene();
  night.night.on = true;
  const Stage night_stage(night, stage_->car());
  const std::string path = (*dir_ / "night.glb").string();
  ExportSceneGltf(night_stage, *camera_, world_from_cam_, *cars_, path);
  const tinygltf::Model m = LoadGltf(path);
  EXPECT_EQ(m.lights[0].intensity, 0.0);  // the sun
  const tinygltf::Material lamp = material(m, "lamp_");
  EXPECT_GT(lamp.emissiveFactor[0], 0.9);
  ASSERT_TRUE(lamp.extensions.count("KHR_materials_emissive_strength"));
  EXPECT_NEAR(lamp.extensions.at("KHR_materials_emissive_strength")
                  .Get("emissiveStrength")
                  .GetNumberAsDouble(),
              40.0, 1e-4);
  EXPECT_GT(material(m, "rain_light").emissiveFactor[0], 0.9);
  const int group = NodeIndex(m, "floodlights");
  ASSERT_GE(group, 0);
  const std::vector<SpotLight>& spots = night_stage.lighting().floodlights->lights();
  ASSERT_EQ(m.nodes[group].children.size(), spots.size());
  for (std::size_t k = 0; k < spots.size(); ++k) {
    const int node = m.nodes[group].children[k];
    const tinygltf::Light& light = m.lights.at(
        m.nodes[node].extensions.at("KHR_lights_punctual").Get("light").GetNumberAsInt());
    EXPECT_EQ(light.type, "spot");
    EXPECT_NEAR(light.intensity, spots[k].intensity.maxCoeff() / std::numbers::pi, 1e-3);
    EXPECT_NEAR(std::cos(light.spot.outerConeAngle), spots[k].cos_outer, 1e-6);
    const Eigen::Matrix4d g = GlobalMatrix(m, node);
    EXPECT_LT((g.block<3, 1>(0, 3) - ToGltf(spots[k].position.cast<double>())).norm(), 1e-4);
    const Eigen::Vector3d shine = g.topLeftCorner<3, 3>() * Eigen::Vector3d(0, 0, -1);
    EXPECT_LT((shine - ToGltf(spots[k].axis.cast<double>())).norm(), 1e-6);
  }
}

TEST_F(SceneExportTest, TrackHasEveryStaticTriangle) {
  const StaticGeometry& geometry = stage_->geometry();
  const int track = NodeIndex(*model_, "track");
  EXPECT_EQ(SubtreeTriangles(*model_, track), geometry.mesh.triangles.size());
  EXPECT_EQ(Global("track"), Eigen::Matrix4d::Identity());

  // Each child holds the triangles of one material, in order, in world coordinates.
  std::map<std::string, int> material_index;
  for (std::size_t m = 0; m < geometry.materials.size(); ++m) {
    material_index[geometry.materials[m].name] = static_cast<int>(m);
  }
  for (int child : model_->nodes[track].children) {
    const tinygltf::Mesh& mesh = model_->meshes.at(model_->nodes[child].mesh);
    ASSERT_EQ(mesh.primitives.size(), 1u);
    const tinygltf::Primitive& primitive = mesh.primitives[0];
    const tinygltf::Material& material = model_->materials.at(primitive.material);
    ASSERT_TRUE(material_index.count(material.name)) << material.name;
    const int m = material_index[material.name];
    EXPECT_EQ(model_->nodes[child].name, "track_" + material.name);
    const SceneMaterial& in = geometry.materials[m];
    for (int c = 0; c < 3; ++c) {
      EXPECT_NEAR(material.pbrMetallicRoughness.baseColorFactor[c], in.base_color[c], 1e-7);
    }
    EXPECT_NEAR(material.pbrMetallicRoughness.roughnessFactor, in.roughness, 1e-7);
    EXPECT_EQ(material.pbrMetallicRoughness.metallicFactor, 0.0);

    std::size_t first = 0;
    while (geometry.triangle_material[first] != m) ++first;
    const Eigen::Vector3i& t = geometry.mesh.triangles[first];
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d v = Position(*model_, primitive.attributes.at("POSITION"),
                                         Index(*model_, primitive.indices, k));
      EXPECT_LT((v - ToGltf(geometry.mesh.vertices[t[k]].cast<double>())).norm(), 1e-9)
          << material.name;
    }
  }
}

TEST_F(SceneExportTest, RootExtrasDescribeTheFrame) {
  EXPECT_EQ(model_->extras.Get("scene").Get<std::string>(), "yas_marina_straight");
  EXPECT_EQ(model_->extras.Get("seed").GetNumberAsInt(), 7);
  EXPECT_NEAR(model_->extras.Get("ego").Get("yaw_deg").GetNumberAsDouble(), 5.0, 1e-12);
  const std::vector<double> world_from_ego = Numbers(model_->extras.Get("world_from_ego"));
  ASSERT_EQ(world_from_ego.size(), 16u);
  const Eigen::Isometry3d expected = stage_->WorldFromCarOnTrack(10.0, 1.0, 5.0 * kDegToRad);
  for (int i = 0; i < 16; ++i) {
    EXPECT_NEAR(world_from_ego[i], expected.matrix()(i / 4, i % 4), 1e-12) << i;
  }
  EXPECT_EQ(model_->scenes[0].extras.Get("scene").Get<std::string>(), "yas_marina_straight");
}

TEST_F(SceneExportTest, BytesAreDeterministic) {
  const std::string again = (*dir_ / "again.glb").string();
  SceneExportOptions options;
  options.seed = 7;
  options.ego_on_track = EgoOnTrack{10.0, 1.0, 5.0 * kDegToRad};
  ExportSceneGltf(*stage_, *camera_, world_from_cam_, *cars_, again, options);
  EXPECT_EQ(ReadFile(again), ReadFile(*path_));
}

TEST_F(SceneExportTest, WritesTextGltfToo) {
  const std::string path = (*dir_ / "scene.gltf").string();
  ExportSceneGltf(*stage_, *camera_, world_from_cam_, *cars_, path);
  const tinygltf::Model model = LoadGltf(path);
  EXPECT_EQ(SubtreeTriangles(model, NodeIndex(model, "track")),
            stage_->geometry().mesh.triangles.size());
}

TEST_F(SceneExportTest, RejectsOtherExtensions) {
  EXPECT_THROW(
      ExportSceneGltf(*stage_, *camera_, world_from_cam_, *cars_, (*dir_ / "scene.obj").string()),
      InputError);
  EXPECT_FALSE(fs::exists(*dir_ / "scene.obj"));
}

// The command line places ego and cars in track coordinates exactly like `render`.
TEST_F(SceneExportTest, CommandLineExportsTheFrame) {
  const std::string out = (*dir_ / "cli" / "frame.glb").string();
  const std::string command = std::string("\"") + SPARKSIM_BINARY + "\" export-scene --scene \"" +
                              SourcePath("scenes/yas_marina_straight.yaml") + "\" --camera \"" +
                              SourcePath("assets/cameras/eav24_front_left.yaml") + "\" --asset \"" +
                              SourcePath("assets/eav24/eav24.glb") +
                              "\" --ego s=10,d=1,yaw_deg=5 --car s=40,d=-2,yaw_deg=10 "
                              "--car s=1128,d=3,yaw_deg=-150,livery=green --out \"" +
                              out + "\" 2>/dev/null";
  ASSERT_EQ(std::system(command.c_str()), 0) << command;
  const tinygltf::Model model = LoadGltf(out);
  for (int i = 0; i < 2; ++i) {
    const std::string name = "car_" + std::to_string(i + 1);
    EXPECT_LT((GlobalMatrix(model, NodeIndex(model, name)) - Global(name)).norm(), 1e-12) << name;
  }
  EXPECT_LT((GlobalMatrix(model, NodeIndex(model, "camera")) - Global("camera")).norm(), 1e-12);
  EXPECT_NEAR(model.extras.Get("ego").Get("s").GetNumberAsDouble(), 10.0, 1e-12);
}

}  // namespace
}  // namespace sparksim
