// `sparksim asset build|info|project`.
#include <cmath>
#include <iomanip>
#include <iostream>
#include <numbers>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "sparksim/asset/asset.h"
#include "sparksim/eav24_generator.h"
#include "sparksim/io/camera_io.h"

namespace sparksim {

void RegisterAssetCommands(CLI::App& app, int& exit_code) {
  CLI::App* asset = app.add_subcommand("asset", "Build or inspect the car asset");
  asset->require_subcommand(1);

  CLI::App* build = asset->add_subcommand("build", "Generate the EAV24 digital twin (.glb)");
  auto build_out = std::make_shared<std::string>("assets/eav24/eav24.glb");
  build->add_option("--out", *build_out, "Output glTF/GLB file")->capture_default_str();
  build->callback([build_out, &exit_code] {
    const CarAsset car = BuildEav24();
    WriteCarAssetGltf(car, *build_out);
    std::cerr << "wrote " << *build_out << " (" << car.mesh.triangles.size() << " triangles)\n";
    exit_code = 0;
  });

  CLI::App* info =
      asset->add_subcommand("info", "Print a mesh's dims, keypoints and parts as JSON");
  auto info_mesh = std::make_shared<std::string>();
  auto info_scale = std::make_shared<double>(1.0);
  auto info_sidecar = std::make_shared<std::string>();
  auto info_recentre = std::make_shared<bool>(false);
  info->add_option("MESH", *info_mesh, "glTF/GLB, or any assimp format with keypoints.yaml")
      ->required();
  info->add_option("--scale", *info_scale, "Multiply coordinates (0.001 for millimetres)")
      ->capture_default_str();
  info->add_option("--keypoints", *info_sidecar,
                   "Keypoint sidecar for non-glTF meshes (default: keypoints.yaml beside MESH)");
  info->add_flag("--recentre", *info_recentre,
                 "Move the mesh so its box's bottom centre is the origin (vehicle frame)");
  info->callback([=, &exit_code] {
    AssetLoadOptions options;
    options.scale = *info_scale;
    options.keypoints_yaml = *info_sidecar;
    options.recentre = *info_recentre;
    std::cout << AssetInfoJson(LoadCarAsset(*info_mesh, options)) << "\n";
    exit_code = 0;
  });

  // Places the car on the ground ahead of the ego camera and prints where its keypoints
  // project (no occlusion test: that is the labeler's job).
  CLI::App* project =
      asset->add_subcommand("project", "Project a car's keypoints through a camera (JSON)");
  struct ProjectArgs {
    std::string mesh;
    std::string camera = "assets/cameras/eav24_front_left.yaml";
    double distance_m = 20.0;
    double heading_deg = 0.0;
    double lateral_m = 0.0;
  };
  auto args = std::make_shared<ProjectArgs>();
  project->add_option("MESH", args->mesh, "Car asset")->required();
  project->add_option("--camera", args->camera, "Camera YAML")->capture_default_str();
  project
      ->add_option("--distance-m", args->distance_m,
                   "Car box centre ahead of the camera, m (ego x)")
      ->capture_default_str();
  project
      ->add_option("--heading-deg", args->heading_deg,
                   "Relative heading: 0 drives away (rear seen), 180 faces the camera")
      ->capture_default_str();
  project->add_option("--lateral-m", args->lateral_m, "Offset to the left of the camera, m")
      ->capture_default_str();
  project->callback([args, &exit_code] {
    const CarAsset car = LoadCarAsset(args->mesh);
    const CameraConfig cam = LoadCameraYaml(args->camera);
    CheckInput(std::isfinite(args->distance_m) && args->distance_m > 0.0, "", 0, "--distance-m",
               "must be positive");
    const Camera camera(cam.intrinsics);
    // Ego vehicle frame: the car stands on the ground, ahead of the camera.
    Eigen::Isometry3d ego_from_car = Eigen::Isometry3d::Identity();
    ego_from_car.linear() =
        Eigen::AngleAxisd(args->heading_deg * std::numbers::pi / 180.0, Eigen::Vector3d::UnitZ())
            .toRotationMatrix();
    ego_from_car.translation() = cam.vehicle_from_cam.translation() +
                                 Eigen::Vector3d(args->distance_m, args->lateral_m, 0.0);
    ego_from_car.translation().z() = 0.0;
    const Eigen::Isometry3d cam_from_car = cam.vehicle_from_cam.inverse() * ego_from_car;
    nlohmann::ordered_json out;
    out["camera"] = cam.name;
    out["distance_m"] = args->distance_m;
    out["heading_deg"] = args->heading_deg;
    out["lateral_m"] = args->lateral_m;
    nlohmann::ordered_json keypoints = nlohmann::ordered_json::array();
    for (int i = 0; i < kNumKeypoints; ++i) {
      const Eigen::Vector3d p_cam = cam_from_car * car.keypoints[i];
      const Projection p = camera.Project(p_cam);
      keypoints.push_back({{"name", kKeypointNames[i]},
                           {"u", std::round(p.uv.x() * 1000.0) / 1000.0},
                           {"v", std::round(p.uv.y() * 1000.0) / 1000.0},
                           {"depth_m", std::round(p_cam.z() * 1000.0) / 1000.0},
                           {"in_image", p.in_front && p.in_model && camera.InImage(p.uv)}});
    }
    out["keypoints"] = keypoints;
    std::cout << out.dump(2) << "\n";
    exit_code = 0;
  });
}

}  // namespace sparksim
