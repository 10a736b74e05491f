// `sparksim render`: one frame of a scene with cars placed in track coordinates.
#include <tbb/global_control.h>

#include <filesystem>
#include <iostream>
#include <map>
#include <numbers>
#include <sstream>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "sparksim/camera_io.h"
#include "sparksim/error.h"
#include "sparksim/file_util.h"
#include "sparksim/labeler.h"
#include "sparksim/overlay.h"
#include "sparksim/stage.h"

namespace sparksim {
namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;

// "s=80,d=-2,yaw_deg=5" -> {s: 80, d: -2, yaw_deg: 5}; every key must be one of `allowed`.
std::map<std::string, std::string> ParseKeyValues(const std::string& text,
                                                  const std::string& option,
                                                  const std::vector<std::string>& allowed) {
  std::map<std::string, std::string> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const auto eq = item.find('=');
    CheckInput(eq != std::string::npos, "", 0, option, "expected key=value in '" + item + "'");
    const std::string key = item.substr(0, eq);
    CheckInput(std::find(allowed.begin(), allowed.end(), key) != allowed.end(), "", 0,
               option + " " + key, "unknown key (expected one of s, d, yaw_deg, livery)");
    out[key] = item.substr(eq + 1);
  }
  return out;
}

double NumberOf(const std::map<std::string, std::string>& kv, const std::string& key,
                double fallback, const std::string& option) {
  const auto it = kv.find(key);
  if (it == kv.end()) return fallback;
  try {
    std::size_t used = 0;
    const double v = std::stod(it->second, &used);
    if (used == it->second.size() && std::isfinite(v)) return v;
  } catch (const std::exception&) {
  }
  throw InputError("", 0, option + " " + key, "expected a number, got '" + it->second + "'");
}

struct RenderArgs {
  std::string scene;
  std::string camera = "assets/cameras/eav24_front_left.yaml";
  std::string asset = "assets/eav24/eav24.glb";
  std::string ego = "s=0,d=0";
  std::vector<std::string> cars;
  std::string out;
  std::string format = "png";
  int jpeg_quality = 95;
  int spp = 1;
  int edge_spp = 16;
  bool no_adaptive = false;
  bool no_shadows = false;
  double resolution_scale = 1.0;
  double exposure = RenderOptions{}.exposure;
  std::uint64_t seed = 0;
  int threads = 0;
};

void RunRender(const RenderArgs& a) {
  CheckInput(a.format == "png" || a.format == "jpg", "", 0, "--format", "must be png or jpg");
  CheckInput(a.resolution_scale > 0.0 && a.resolution_scale <= 4.0, "", 0, "--resolution-scale",
             "must be in (0, 4]");
  std::optional<tbb::global_control> limit;
  if (a.threads > 0) limit.emplace(tbb::global_control::max_allowed_parallelism, a.threads);

  CameraConfig cam = LoadCameraYaml(a.camera);
  if (a.resolution_scale != 1.0) {
    CameraIntrinsics& in = cam.intrinsics;
    const double s = a.resolution_scale;
    in.width = static_cast<int>(std::lround(in.width * s));
    in.height = static_cast<int>(std::lround(in.height * s));
    in.fx *= s;
    in.fy *= s;
    in.cx = (in.cx + 0.5) * s - 0.5;  // pixel-centre convention
    in.cy = (in.cy + 0.5) * s - 0.5;
  }
  const Camera camera(cam.intrinsics);
  Stage stage(LoadScene(a.scene), LoadCarAsset(a.asset));

  const auto ego = ParseKeyValues(a.ego, "--ego", {"s", "d", "yaw_deg"});
  const Eigen::Isometry3d world_from_ego =
      stage.WorldFromCarOnTrack(NumberOf(ego, "s", 0.0, "--ego"), NumberOf(ego, "d", 0.0, "--ego"),
                                NumberOf(ego, "yaw_deg", 0.0, "--ego") * kDegToRad);
  const Eigen::Isometry3d world_from_cam = world_from_ego * cam.vehicle_from_cam;
  std::vector<CarPlacement> cars;
  for (const std::string& text : a.cars) {
    const auto kv = ParseKeyValues(text, "--car", {"s", "d", "yaw_deg", "livery"});
    CheckInput(kv.count("s") == 1, "", 0, "--car s", "required");
    CarPlacement car;
    try {
      car.world_from_car = stage.WorldFromCarOnTrack(
          NumberOf(kv, "s", 0.0, "--car"), NumberOf(kv, "d", 0.0, "--car"),
          NumberOf(kv, "yaw_deg", 0.0, "--car") * kDegToRad);
    } catch (const std::out_of_range& e) {
      throw InputError("", 0, "--car s", std::string("outside the track: ") + e.what());
    }
    if (kv.count("livery")) car.livery = ParseColor(kv.at("livery"));
    cars.push_back(car);
  }
  stage.SetCars(cars);

  const RayTable rays(camera);
  RenderOptions options;
  options.spp = a.spp;
  options.edge_spp = a.edge_spp;
  options.adaptive = !a.no_adaptive;
  options.shadows = !a.no_shadows;
  options.seed = a.seed;
  options.exposure = static_cast<float>(a.exposure);
  try {
    options.Check();
  } catch (const std::invalid_argument& e) {
    throw InputError("", 0, "--spp/--edge-spp/--exposure", e.what());
  }
  const RenderResult r =
      Render(stage.world(), rays, world_from_cam, stage.shading(), stage.lighting(), options);

  const Labeler labeler(stage.car());
  FrameLabels labels = labeler.Label(stage.world(), camera, world_from_cam);
  labeler.AddImageMeasurements(stage.world(), rays, world_from_cam, r.ids, labels);
  labels.seed = a.seed;
  labels.scene = stage.scene().name;

  namespace fs = std::filesystem;
  fs::create_directories(a.out);
  nlohmann::ordered_json meta;
  meta["scene"] = stage.scene().name;
  meta["seed"] = a.seed;
  meta["camera"] = {{"width", cam.intrinsics.width}, {"height", cam.intrinsics.height},
                    {"fx", cam.intrinsics.fx},       {"fy", cam.intrinsics.fy},
                    {"cx", cam.intrinsics.cx},       {"cy", cam.intrinsics.cy},
                    {"dist", cam.intrinsics.dist}};
  ImageWriteOptions write;
  write.jpeg_quality = a.jpeg_quality;
  write.description = meta.dump();
  const std::string ext = "." + a.format;
  WriteImage(a.out + "/rgb" + ext, r.rgb, write);
  WriteImage(a.out + "/depth.exr", r.depth, write);
  WriteImage(a.out + "/ids.png", r.ids, write);
  WriteImage(a.out + "/overlay" + ext, DrawOverlay(r.rgb, labels), write);
  WriteTextAtomically(a.out + "/labels.json", FrameLabelsToJson(labels));
  std::cerr << "rendered " << cam.intrinsics.width << "x" << cam.intrinsics.height << ": "
            << r.stats.primary_rays << " primary and " << r.stats.shadow_rays << " shadow rays, "
            << r.stats.edge_pixels << " edge pixels -> " << a.out << "\n";
}

}  // namespace

void RegisterRenderCommand(CLI::App& app, int& exit_code) {
  auto a = std::make_shared<RenderArgs>();
  CLI::App* cmd = app.add_subcommand(
      "render", "Render one frame: rgb, depth.exr, ids.png, labels.json and an overlay");
  cmd->add_option("--scene", a->scene, "Scene YAML (scenes/)")->required();
  cmd->add_option("--camera", a->camera, "Camera YAML")->capture_default_str();
  cmd->add_option("--asset", a->asset, "Car asset (glTF or assimp + keypoints.yaml)")
      ->capture_default_str();
  cmd->add_option("--ego", a->ego, "Ego car in track coordinates: s=M,d=M[,yaw_deg=D]")
      ->capture_default_str();
  cmd->add_option("--car", a->cars,
                  "An opponent: s=M,d=M[,yaw_deg=D][,livery=COLOUR] (repeat for more cars)");
  cmd->add_option("--out", a->out, "Output directory")->required();
  cmd->add_option("--format", a->format, "RGB and overlay format: png or jpg")
      ->capture_default_str();
  cmd->add_option("--jpeg-quality", a->jpeg_quality, "JPEG quality 1-100")->capture_default_str();
  cmd->add_option("--spp", a->spp, "Samples per pixel away from edges (a square)")
      ->capture_default_str();
  cmd->add_option("--edge-spp", a->edge_spp, "Samples per pixel at edges (a square)")
      ->capture_default_str();
  cmd->add_flag("--no-adaptive", a->no_adaptive, "Every pixel gets --edge-spp samples");
  cmd->add_flag("--no-shadows", a->no_shadows, "No sun shadows");
  cmd->add_option("--resolution-scale", a->resolution_scale,
                  "Scale the camera's image size and intrinsics (0.5: 960x540)")
      ->capture_default_str();
  cmd->add_option("--exposure", a->exposure, "Multiplies the radiance before tone mapping")
      ->capture_default_str();
  cmd->add_option("--seed", a->seed, "Seed of the anti-aliasing jitter")->capture_default_str();
  cmd->add_option("--threads", a->threads, "Worker threads (0: all cores)")->capture_default_str();
  cmd->callback([a, &exit_code] {
    RunRender(*a);
    exit_code = 0;
  });
}

}  // namespace sparksim
