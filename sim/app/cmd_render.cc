// `sparksim render`: one frame of a scene with cars placed in track coordinates.
#include <tbb/global_control.h>

#include <filesystem>
#include <iostream>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "frame_args.h"
#include "sparksim/camera_io.h"
#include "sparksim/error.h"
#include "sparksim/file_util.h"
#include "sparksim/labeler.h"
#include "sparksim/overlay.h"
#include "sparksim/stage.h"

namespace sparksim {
namespace {

struct RenderArgs {
  FrameArgs frame;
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

  Frame frame = BuildFrame(a.frame);
  CameraConfig& cam = frame.camera;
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
  const Stage& stage = *frame.stage;
  const Eigen::Isometry3d& world_from_cam = frame.world_from_cam;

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
  // Labels first: the boxes of distant cars are supersampled whole.
  const Labeler labeler(stage.car());
  FrameLabels labels = labeler.Label(stage.world(), camera, world_from_cam);
  options.supersample_boxes = SupersampleBoxes(labels);
  const RenderResult r =
      Render(stage.world(), rays, world_from_cam, stage.shading(), stage.lighting(), options);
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
  AddFrameOptions(*cmd, a->frame);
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
