// `sparksim asset build|info|project|coverage`.
#include <cmath>
#include <filesystem>
#include <map>
#include <sstream>
#include <iomanip>
#include <iostream>
#include <numbers>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "sparksim/asset/asset.h"
#include "sparksim/core/data_dir.h"
#include "sparksim/core/error.h"
#include "sparksim/core/file_util.h"
#include "sparksim/eav24_generator.h"
#include "sparksim/io/camera_io.h"
#include "sparksim/render/coverage.h"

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
    const CameraConfig cam = LoadCameraYaml(FindData(args->camera));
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

  // The keypoints a camera sees of a lone car over a grid of poses, per visibility model.
  CLI::App* coverage = asset->add_subcommand(
      "coverage", "Count the visible keypoints over heading x range x lateral x camera height");
  struct CoverageArgs {
    std::string mesh;
    std::string camera = "assets/cameras/eav24_front_left.yaml";
    std::string visibility = "point,feature";
    std::string out;
    int min_visible = 4;
    FeatureVisibilityOptions feature;
  };
  auto cov = std::make_shared<CoverageArgs>();
  coverage->add_option("MESH", cov->mesh, "Car asset")->required();
  coverage->add_option("--camera", cov->camera, "Camera YAML (its intrinsics and pitch)")
      ->capture_default_str();
  coverage->add_option("--visibility", cov->visibility, "Visibility models, comma-separated")
      ->capture_default_str();
  coverage->add_option("--min-visible", cov->min_visible, "The claim's threshold")
      ->capture_default_str();
  coverage->add_option("--feature-samples", cov->feature.samples, "Feature model: samples")
      ->capture_default_str();
  coverage->add_option("--feature-min-fraction", cov->feature.min_fraction,
                       "Feature model: the share of the samples to be seen")
      ->capture_default_str();
  coverage->add_option("--out", cov->out, "Write coverage.csv and summary.json here")
      ->required();
  coverage->callback([cov, &exit_code] {
    const CarAsset car = LoadCarAsset(cov->mesh);
    const CameraConfig cam = LoadCameraYaml(FindData(cov->camera));
    CoverageOptions options = CoverageOptions::Default();
    options.min_visible = cov->min_visible;
    // The mount's pitch: the angle of the optical axis below the horizon.
    const Eigen::Vector3d axis = cam.vehicle_from_cam.linear() * Eigen::Vector3d::UnitZ();
    options.camera_pitch_rad = std::atan2(-axis.z(), std::hypot(axis.x(), axis.y()));
    try {
      options.Check();
    } catch (const std::invalid_argument& e) {
      throw InputError("", 0, "--min-visible", e.what());
    }
    std::vector<VisibilityModel> models;
    std::stringstream list(cov->visibility);
    for (std::string name; std::getline(list, name, ',');) {
      try {
        models.push_back(VisibilityModelFromName(name));
      } catch (const std::invalid_argument& e) {
        throw InputError("", 0, "--visibility", e.what());
      }
    }
    CheckInput(!models.empty(), "", 0, "--visibility", "needs at least one model");
    std::string csv;
    nlohmann::ordered_json summary;
    summary["asset"] = car.name;
    summary["camera"] = cam.name;
    summary["camera_pitch_deg"] = options.camera_pitch_rad * 180.0 / std::numbers::pi;
    summary["min_visible"] = options.min_visible;
    for (const VisibilityModel model : models) {
      LabelOptions label_options;
      label_options.visibility = model;
      label_options.feature = cov->feature;
      try {
        label_options.Check();
      } catch (const std::invalid_argument& e) {
        throw InputError("", 0, "--feature-min-fraction", e.what());
      }
      const std::vector<CoveragePose> poses =
          MeasureCoverage(car, cam.intrinsics, label_options, options);
      const std::string text = CoverageCsv(poses, model);
      csv += csv.empty() ? text : text.substr(text.find('\n') + 1);
      // Among the poses with the whole car in view (every keypoint in the image), the share
      // with at least min_visible visible, per camera height and overall; and where they fall
      // short, by heading.
      nlohmann::ordered_json m;
      std::map<double, std::array<int, 2>> by_height;
      std::map<double, int> short_by_heading;
      int all = 0, ok = 0;
      for (const CoveragePose& p : poses) {
        if (p.in_image < kNumKeypoints) continue;
        const bool enough = p.visible >= options.min_visible;
        ++all;
        ok += enough;
        ++by_height[p.camera_height_m][0];
        by_height[p.camera_height_m][1] += enough;
        if (!enough) ++short_by_heading[p.heading_deg];
      }
      m["poses_in_view"] = all;
      m["fraction_at_least"] = all ? double(ok) / all : 0.0;
      nlohmann::ordered_json heights = nlohmann::ordered_json::array();
      for (const auto& [h, n] : by_height) {
        heights.push_back({{"camera_height_m", h},
                           {"poses_in_view", n[0]},
                           {"fraction_at_least", n[0] ? double(n[1]) / n[0] : 0.0}});
      }
      m["by_camera_height"] = heights;
      nlohmann::ordered_json short_poses = nlohmann::ordered_json::array();
      for (const auto& [h, n] : short_by_heading) {
        short_poses.push_back({{"heading_deg", h}, {"poses_short", n}});
      }
      m["short_by_heading"] = short_poses;
      summary[VisibilityModelName(model)] = m;
      std::cout << VisibilityModelName(model) << ": " << ok << " of " << all
                << " poses in view have at least " << options.min_visible
                << " visible keypoints (" << std::fixed << std::setprecision(1)
                << (all ? 100.0 * ok / all : 0.0) << " %)\n";
    }
    std::filesystem::create_directories(cov->out);
    WriteTextAtomically(cov->out + "/coverage.csv", csv);
    WriteTextAtomically(cov->out + "/summary.json", summary.dump(2) + "\n");
    exit_code = 0;
  });
}

}  // namespace sparksim
