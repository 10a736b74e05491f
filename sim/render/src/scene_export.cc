#include "sparksim/render/scene_export.h"

#include <algorithm>
#include <climits>
#include <cmath>
#include <numbers>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include <tiny_gltf.h>

#include "sparksim/asset/gltf_util.h"
#include "sparksim/core/error.h"
#include "sparksim/shading/lights.h"

namespace sparksim {
namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;
// The asset material a livery override replaces (as Stage::SetCars does).
constexpr char kLiveryMaterial[] = "livery_primary";
// The sun node stands this far from the centre of the track's bounding box, towards the sun.
constexpr double kSunNodeDistance = 100.0;  // m

// A: world (or vehicle) axes to glTF axes, (x, y, z) -> (y, z, x), as a homogeneous matrix.
Eigen::Matrix4d GltfFromWorldAxes() {
  Eigen::Matrix4d a = Eigen::Matrix4d::Zero();
  a(0, 1) = 1.0;
  a(1, 2) = 1.0;
  a(2, 0) = 1.0;
  a(3, 3) = 1.0;
  return a;
}

// glTF node matrices are column-major.
std::vector<double> ColumnMajor(const Eigen::Matrix4d& m) {
  std::vector<double> out;
  out.reserve(16);
  for (int c = 0; c < 4; ++c) {
    for (int r = 0; r < 4; ++r) out.push_back(m(r, c));
  }
  return out;
}

tinygltf::Value NumberArray(const std::vector<double>& values) {
  tinygltf::Value::Array array;
  array.reserve(values.size());
  for (double v : values) array.emplace_back(v);
  return tinygltf::Value(std::move(array));
}

// Row-major, like the matrices of labels.json.
tinygltf::Value RowMajor(const Eigen::MatrixXd& m) {
  std::vector<double> values;
  values.reserve(m.size());
  for (int r = 0; r < m.rows(); ++r) {
    for (int c = 0; c < m.cols(); ++c) values.push_back(m(r, c));
  }
  return NumberArray(values);
}

tinygltf::Value Rgb(const Eigen::Vector3f& color) {
  return NumberArray({color.x(), color.y(), color.z()});
}

// A JSON number when it fits in an int (tinygltf's integer type), else a decimal string, so
// that no seed is rounded.
tinygltf::Value SeedValue(std::uint64_t seed) {
  if (seed <= static_cast<std::uint64_t>(INT_MAX)) return tinygltf::Value(static_cast<int>(seed));
  return tinygltf::Value(std::to_string(seed));
}

int AddNode(tinygltf::Model& model, tinygltf::Node node, int parent = -1) {
  model.nodes.push_back(std::move(node));
  const int index = static_cast<int>(model.nodes.size()) - 1;
  if (parent >= 0) model.nodes[parent].children.push_back(index);
  return index;
}

int AddMesh(tinygltf::Model& model, tinygltf::Mesh mesh) {
  model.meshes.push_back(std::move(mesh));
  return static_cast<int>(model.meshes.size()) - 1;
}

int AddMaterial(tinygltf::Model& model, tinygltf::Material material) {
  model.materials.push_back(std::move(material));
  return static_cast<int>(model.materials.size()) - 1;
}

tinygltf::Primitive TrianglePrimitive(const internal::TriangleAccessors& accessors, int material) {
  tinygltf::Primitive primitive;
  primitive.attributes["POSITION"] = accessors.positions;
  primitive.indices = accessors.indices;
  primitive.material = material;
  primitive.mode = TINYGLTF_MODE_TRIANGLES;
  return primitive;
}

void UseExtension(tinygltf::Model& model, const std::string& name) {
  if (std::find(model.extensionsUsed.begin(), model.extensionsUsed.end(), name) ==
      model.extensionsUsed.end()) {
    model.extensionsUsed.push_back(name);
  }
}

// What the renderer adds to a material's metallic-roughness parameters: a clear coat
// (KHR_materials_clearcoat) and the light it gives off, when it does under `lighting`
// (emissiveFactor, scaled into [0, 1], times KHR_materials_emissive_strength).
tinygltf::Material WithShading(tinygltf::Model& model, tinygltf::Material material,
                               const ShadingMaterial& shading, const Lighting& lighting) {
  if (shading.clearcoat > 0.0f) {
    tinygltf::Value::Object coat;
    coat["clearcoatFactor"] = tinygltf::Value(static_cast<double>(shading.clearcoat));
    coat["clearcoatRoughnessFactor"] =
        tinygltf::Value(static_cast<double>(shading.clearcoat_roughness));
    material.extensions["KHR_materials_clearcoat"] = tinygltf::Value(std::move(coat));
    UseExtension(model, "KHR_materials_clearcoat");
  }
  const float peak = shading.emission.maxCoeff();
  if (peak > 0.0f && (!shading.night_only || lighting.night)) {
    const Eigen::Vector3f factor = shading.emission / peak;
    material.emissiveFactor = {factor.x(), factor.y(), factor.z()};
    if (peak != 1.0f) {
      tinygltf::Value::Object strength;
      strength["emissiveStrength"] = tinygltf::Value(static_cast<double>(peak));
      material.extensions["KHR_materials_emissive_strength"] = tinygltf::Value(std::move(strength));
      UseExtension(model, "KHR_materials_emissive_strength");
    }
  }
  return material;
}

// The node "track": one child per scene material that has triangles.
int AddTrack(tinygltf::Model& model, std::vector<unsigned char>& bytes,
             const StaticGeometry& geometry, const ShadingTables& shading,
             const Lighting& lighting) {
  const std::size_t num_triangles = geometry.mesh.triangles.size();
  if (geometry.triangle_material.size() != num_triangles) {
    throw std::invalid_argument("ExportSceneGltf: one material per static triangle expected");
  }
  std::vector<std::vector<Eigen::Vector3i>> by_material(geometry.materials.size());
  for (std::size_t t = 0; t < num_triangles; ++t) {
    const std::size_t m = geometry.triangle_material[t];
    if (m >= by_material.size()) {
      throw std::invalid_argument("ExportSceneGltf: a static material index is out of range");
    }
    by_material[m].push_back(geometry.mesh.triangles[t]);
  }

  tinygltf::Node track;
  track.name = "track";
  const int track_node = AddNode(model, std::move(track));
  for (std::size_t m = 0; m < geometry.materials.size(); ++m) {
    const SceneMaterial& in = geometry.materials[m];
    tinygltf::Material pbr = internal::PbrMaterial(in.name, in.base_color, 0.0f, in.roughness);
    if (m < shading.static_materials.size()) {
      pbr = WithShading(model, std::move(pbr), shading.static_materials[m], lighting);
    }
    const int material = AddMaterial(model, std::move(pbr));
    if (by_material[m].empty()) continue;
    tinygltf::Mesh mesh;
    mesh.name = "track_" + in.name;
    mesh.primitives.push_back(TrianglePrimitive(
        internal::AddTriangleAccessors(model, bytes, geometry.mesh.vertices, by_material[m]),
        material));
    tinygltf::Node node;
    node.name = mesh.name;
    node.mesh = AddMesh(model, std::move(mesh));
    AddNode(model, std::move(node), track_node);
  }
  return track_node;
}

// The nodes "car_<id>" with their mesh and keypoint children.
std::vector<int> AddCars(tinygltf::Model& model, std::vector<unsigned char>& bytes,
                         const CarAsset& car, const std::vector<CarPlacement>& cars,
                         const ShadingTables& shading, const Lighting& lighting) {
  const int first_material = static_cast<int>(model.materials.size());
  int livery = -1;  // the asset's livery material; the last one of that name, as Stage
  const std::vector<ShadingMaterial> none;
  const std::vector<ShadingMaterial>& own =
      shading.car_materials.empty() ? none : shading.car_materials[0];
  for (std::size_t i = 0; i < car.materials.size(); ++i) {
    const Material& in = car.materials[i];
    tinygltf::Material pbr =
        internal::PbrMaterial(in.name, in.base_color, in.metallic, in.roughness);
    if (i < own.size()) pbr = WithShading(model, std::move(pbr), own[i], lighting);
    AddMaterial(model, std::move(pbr));
    if (in.name == kLiveryMaterial) livery = static_cast<int>(i);
  }

  tinygltf::Mesh shared;
  shared.name = car.name;
  for (const MeshPart& part : car.parts) {
    if (part.material < 0 || part.material >= static_cast<int>(car.materials.size()) ||
        std::size_t{part.first_triangle} + part.num_triangles > car.mesh.triangles.size()) {
      throw std::invalid_argument("ExportSceneGltf: car part '" + part.name + "' is invalid");
    }
    shared.primitives.push_back(TrianglePrimitive(
        internal::AddTriangleAccessors(
            model, bytes, car.mesh.vertices,
            std::span(car.mesh.triangles).subspan(part.first_triangle, part.num_triangles)),
        first_material + part.material));
  }
  const tinygltf::Mesh shared_copy = shared;
  const int shared_mesh = AddMesh(model, std::move(shared));

  const Eigen::Matrix4d a = GltfFromWorldAxes();
  const Eigen::Matrix4d a_inv = a.transpose();
  std::vector<int> roots;
  for (std::size_t i = 0; i < cars.size(); ++i) {
    const CarPlacement& placement = cars[i];
    const std::string name = "car_" + std::to_string(i + 1);

    int mesh = shared_mesh;
    if (placement.livery && livery >= 0) {
      const Material& base = car.materials[livery];
      tinygltf::Material pbr =
          internal::PbrMaterial(std::string(kLiveryMaterial) + "_" + name, *placement.livery,
                                base.metallic, base.roughness);
      if (static_cast<std::size_t>(livery) < own.size()) {
        ShadingMaterial coated = own[static_cast<std::size_t>(livery)];
        coated.emission.setZero();
        pbr = WithShading(model, std::move(pbr), coated, lighting);
      }
      const int material = AddMaterial(model, std::move(pbr));
      tinygltf::Mesh own = shared_copy;
      own.name = car.name + "_" + name;
      for (tinygltf::Primitive& primitive : own.primitives) {
        if (primitive.material == first_material + livery) primitive.material = material;
      }
      mesh = AddMesh(model, std::move(own));
    }

    tinygltf::Node root;
    root.name = name;
    root.matrix = ColumnMajor(a * placement.world_from_car.matrix() * a_inv);
    tinygltf::Value::Object extras;
    extras["id"] = tinygltf::Value(static_cast<int>(i + 1));
    extras["world_from_car"] = RowMajor(placement.world_from_car.matrix());
    if (placement.livery) extras["livery"] = Rgb(*placement.livery);
    root.extras = tinygltf::Value(std::move(extras));
    const int root_index = AddNode(model, std::move(root));
    roots.push_back(root_index);

    tinygltf::Node body;
    body.name = name + "_mesh";
    body.mesh = mesh;
    AddNode(model, std::move(body), root_index);
    for (int k = 0; k < kNumKeypoints; ++k) {
      tinygltf::Node keypoint;
      keypoint.name = name + "_kp_" + std::string(kKeypointNames[k]);
      const Eigen::Vector3d t = GltfFromVehicle(car.keypoints[k]);
      keypoint.translation = {t.x(), t.y(), t.z()};
      AddNode(model, std::move(keypoint), root_index);
    }
  }
  return roots;
}

// The node "camera" with a perspective camera.
int AddCamera(tinygltf::Model& model, const CameraConfig& config,
              const Eigen::Isometry3d& world_from_cam) {
  const CameraIntrinsics& in = config.intrinsics;
  tinygltf::Camera camera;
  camera.type = "perspective";
  camera.name = config.name;
  camera.perspective.yfov = 2.0 * std::atan(in.height / (2.0 * in.fy));
  camera.perspective.aspectRatio = static_cast<double>(in.width) / in.height;
  camera.perspective.znear = kCameraZnear;
  camera.perspective.zfar = kCameraZfar;
  model.cameras.push_back(camera);

  // glTF camera axes (x right, y up, looking down -z) to the OpenCV camera frame.
  const Eigen::Matrix4d cam_from_gltf_camera = Eigen::Vector4d(1.0, -1.0, -1.0, 1.0).asDiagonal();
  tinygltf::Node node;
  node.name = "camera";
  node.camera = static_cast<int>(model.cameras.size()) - 1;
  node.matrix = ColumnMajor(GltfFromWorldAxes() * world_from_cam.matrix() * cam_from_gltf_camera);
  tinygltf::Value::Object extras;
  extras["name"] = tinygltf::Value(config.name);
  extras["width"] = tinygltf::Value(in.width);
  extras["height"] = tinygltf::Value(in.height);
  extras["K"] = RowMajor(in.K());
  extras["dist"] = NumberArray(in.dist);
  extras["world_from_cam"] = RowMajor(world_from_cam.matrix());
  extras["vehicle_from_cam"] = RowMajor(config.vehicle_from_cam.matrix());
  node.extras = tinygltf::Value(std::move(extras));
  return AddNode(model, std::move(node));
}

// A node for the last light of `model` at world point `position`, shining along the world
// direction `travel` (unit) down its local -z, under `parent` (-1: a root node).
int AddLightNode(tinygltf::Model& model, const std::string& name, const Eigen::Vector3d& travel,
                 const Eigen::Vector3d& position, int parent = -1) {
  const Eigen::Vector3d z = GltfFromVehicle(-travel);
  const Eigen::Vector3d helper =
      std::abs(z.y()) < 0.9 ? Eigen::Vector3d::UnitY() : Eigen::Vector3d::UnitX();
  const Eigen::Vector3d x = helper.cross(z).normalized();
  Eigen::Matrix4d matrix = Eigen::Matrix4d::Identity();
  matrix.block<3, 1>(0, 0) = x;
  matrix.block<3, 1>(0, 1) = z.cross(x);
  matrix.block<3, 1>(0, 2) = z;
  matrix.block<3, 1>(0, 3) = GltfFromVehicle(position);
  tinygltf::Node node;
  node.name = name;
  node.matrix = ColumnMajor(matrix);
  tinygltf::Value::Object light_ref;
  light_ref["light"] = tinygltf::Value(static_cast<int>(model.lights.size()) - 1);
  node.extensions["KHR_lights_punctual"] = tinygltf::Value(std::move(light_ref));
  return AddNode(model, std::move(node), parent);
}

// The node "sun" with a directional light shining from the sun onto the scene (intensity 0 at
// night).
int AddSun(tinygltf::Model& model, const Scene& scene, const StaticGeometry& geometry, bool night) {
  tinygltf::Light light;
  light.name = "sun";
  light.type = "directional";
  light.color = {scene.sun.color.x(), scene.sun.color.y(), scene.sun.color.z()};
  light.intensity = night ? 0.0 : scene.sun.intensity;
  model.lights.push_back(light);
  UseExtension(model, "KHR_lights_punctual");

  const Eigen::Vector3d to_sun = scene.sun.DirectionToSun().normalized();
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  if (!geometry.mesh.vertices.empty()) centre = MeshBounds(geometry.mesh).center();
  return AddLightNode(model, "sun", -to_sun, centre + kSunNodeDistance * to_sun);
}

// The node "floodlights": one child "floodlight_<k>" per spot light of `sampler`, a
// KHR_lights_punctual spot shining down its local -Z, its intensity I / pi in the units of the
// sun's (whose irradiance is pi times its intensity in the renderer), its colour I's.
int AddFloodlights(tinygltf::Model& model, const LightSampler& sampler) {
  tinygltf::Node group;
  group.name = "floodlights";
  const int group_node = AddNode(model, std::move(group));
  const std::vector<SpotLight>& spots = sampler.lights();
  for (std::size_t k = 0; k < spots.size(); ++k) {
    const SpotLight& spot = spots[k];
    tinygltf::Light light;
    light.name = "floodlight_" + std::to_string(k);
    light.type = "spot";
    const float peak = spot.intensity.maxCoeff();
    const Eigen::Vector3f colour =
        peak > 0.0f ? Eigen::Vector3f(spot.intensity / peak) : Eigen::Vector3f::Ones();
    light.color = {colour.x(), colour.y(), colour.z()};
    light.intensity = peak / std::numbers::pi;
    light.spot.innerConeAngle = std::acos(std::clamp(spot.cos_inner, -1.0f, 1.0f));
    light.spot.outerConeAngle = std::acos(std::clamp(spot.cos_outer, -1.0f, 1.0f));
    model.lights.push_back(light);
    AddLightNode(model, light.name, spot.axis.cast<double>(), spot.position.cast<double>(),
                 group_node);
  }
  UseExtension(model, "KHR_lights_punctual");
  return group_node;
}

tinygltf::Value FrameExtras(const Stage& stage, const CameraConfig& camera,
                            const Eigen::Isometry3d& world_from_cam,
                            const SceneExportOptions& options) {
  tinygltf::Value::Object extras;
  extras["scene"] = tinygltf::Value(stage.scene().name);
  extras["seed"] = SeedValue(options.seed);
  const Eigen::Isometry3d world_from_ego = world_from_cam * camera.vehicle_from_cam.inverse();
  extras["world_from_ego"] = RowMajor(world_from_ego.matrix());
  extras["world_from_cam"] = RowMajor(world_from_cam.matrix());
  if (options.ego_on_track) {
    tinygltf::Value::Object ego;
    ego["s"] = tinygltf::Value(options.ego_on_track->s);
    ego["d"] = tinygltf::Value(options.ego_on_track->d);
    ego["yaw_deg"] = tinygltf::Value(options.ego_on_track->yaw * kRadToDeg);
    extras["ego"] = tinygltf::Value(std::move(ego));
  }
  return tinygltf::Value(std::move(extras));
}

tinygltf::Model BuildSceneModel(const Stage& stage, const CameraConfig& camera,
                                const Eigen::Isometry3d& world_from_cam,
                                const std::vector<CarPlacement>& cars,
                                const SceneExportOptions& options) {
  tinygltf::Model model;
  model.asset.version = "2.0";
  model.asset.generator = "sparksim";
  tinygltf::Buffer buffer;

  tinygltf::Scene scene;
  scene.name = stage.scene().name;
  const Lighting& lighting = stage.lighting();
  scene.nodes.push_back(AddTrack(model, buffer.data, stage.geometry(), stage.shading(), lighting));
  for (int car : AddCars(model, buffer.data, stage.car(), cars, stage.shading(), lighting)) {
    scene.nodes.push_back(car);
  }
  scene.nodes.push_back(AddCamera(model, camera, world_from_cam));
  scene.nodes.push_back(AddSun(model, stage.scene(), stage.geometry(), lighting.night));
  if (lighting.night && lighting.floodlights) {
    scene.nodes.push_back(AddFloodlights(model, *lighting.floodlights));
  }

  model.extras = FrameExtras(stage, camera, world_from_cam, options);
  scene.extras = model.extras;
  model.scenes.push_back(std::move(scene));
  model.defaultScene = 0;
  model.buffers.push_back(std::move(buffer));
  return model;
}

}  // namespace

void ExportSceneGltf(const Stage& stage, const CameraConfig& camera,
                     const Eigen::Isometry3d& world_from_cam, const std::vector<CarPlacement>& cars,
                     const std::string& path, const SceneExportOptions& options) {
  const std::string ext = internal::LowerGltfExtension(path);
  CheckInput(ext == ".glb" || ext == ".gltf", path, 0, "",
             "the output must be a .glb or .gltf file");
  CheckInput(world_from_cam.matrix().allFinite(), "", 0, "world_from_cam", "is not finite");
  for (std::size_t i = 0; i < cars.size(); ++i) {
    CheckInput(cars[i].world_from_car.matrix().allFinite(), "", 0,
               "car " + std::to_string(i + 1) + " world_from_car", "is not finite");
  }
  camera.intrinsics.Check();
  const tinygltf::Model model = BuildSceneModel(stage, camera, world_from_cam, cars, options);
  internal::WriteGltfModel(model, path, /*binary=*/ext == ".glb");
}

}  // namespace sparksim
