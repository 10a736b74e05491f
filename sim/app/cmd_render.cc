// `sparksim render`: frames of a scenario or random configuration, or one frame of a scene
// with cars placed in track coordinates.
#include <tbb/global_control.h>

#include <filesystem>
#include <iostream>
#include <sstream>

#include "commands.h"
#include "frame_args.h"
#include "option_flags.h"
#include "sparksim/core/error.h"
#include "sparksim/core/file_util.h"
#include "sparksim/core/interrupt.h"
#include "sparksim/core/progress.h"
#include "sparksim/dataset/layout.h"
#include "sparksim/io/camera_io.h"
#include "sparksim/io/image_io.h"
#include "sparksim/io/labels_json.h"
#include "sparksim/io/overlay.h"
#include "sparksim/render/frame.h"
#include "sparksim/render/frame_placer.h"
#include "sparksim/render/sky_light.h"
#include "sparksim/render/stage.h"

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
  std::optional<double> exposure;  // default: the frame's (scenario, random draw)
  std::string shading;             // flat or pbr; default: the scene's (sky.shading)
  bool night = false;              // the scene at night under its floodlights
  int light_samples = 2;           // floodlights picked per shading point
  int ao_rays = 0;                 // ambient occlusion rays per hit
  int threads = 0;
  bool quiet = false;
};

void RunRender(const RenderArgs& a) {
  CheckInput(a.format == "png" || a.format == "jpg", "", 0, "--format", "must be png or jpg");
  CheckInput(a.shading.empty() || a.shading == "flat" || a.shading == "pbr", "", 0, "--shading",
             "must be flat or pbr");
  std::optional<tbb::global_control> limit;
  if (a.threads > 0) limit.emplace(tbb::global_control::max_allowed_parallelism, a.threads);

  FrameOptions options;
  options.render.spp = a.spp;
  options.render.edge_spp = a.edge_spp;
  options.render.adaptive = !a.no_adaptive;
  options.render.shadows = !a.no_shadows;
  options.render.light_samples = a.light_samples;
  options.render.ao_rays = a.ao_rays;
  options.exposure = a.exposure;
  FrameSelection selection(a.frame);
  CameraConfig rig;
  try {
    options.Check();
    rig = ScaledRig(selection.source().camera(), a.resolution_scale);
  } catch (const OptionError& e) {
    ThrowAsFlag(e);
  }
  options.labels.visibility = selection.source().visibility();
  CheckImageMemory({rig.intrinsics}, 1, "--resolution-scale", rig.sensor);
  const FramePipeline pipeline(selection.car(), rig, options);  // every stage holds this car
  // --frames writes each frame into OUT/NNNNNN/, even a range of one; --frame into OUT.
  const bool many = !a.frame.frames.empty();
  const std::int64_t num_frames =
      std::max<std::int64_t>(selection.source().num_frames(), selection.frames().back() + 1);
  // A progress line for --frames; each frame's own line goes above it.
  Progress progress(StderrProgressOptions(a.quiet || !many), std::cerr);
  ProgressTask task(&progress, "render", static_cast<std::int64_t>(selection.frames().size()));
  Frame frame;
  for (const std::int64_t k : selection.frames()) {
    ThrowIfInterrupted();
    const FrameSelection::Frame f = selection.Place(k, &pipeline);
    // --night, --shading: the frame's lighting at night, with another shading model (the labels
    // are the same).
    PlacedFrame shaded;
    const bool relit = a.night || !a.shading.empty();
    if (relit) shaded = f.placed;
    if (a.night) {
      Scene night = f.stage->scene();
      night.night.on = true;
      shaded.lighting = LightingFromScene(night);
    }
    if (!a.shading.empty()) {
      const bool pbr = a.shading == "pbr";
      shaded.lighting.shading = pbr ? ShadingModel::kPbr : ShadingModel::kFlat;
      if (pbr && !shaded.lighting.sky_light) {
        shaded.lighting.sky_light = BuildSkyLight(shaded.lighting);
      }
    }
    pipeline.Shoot(*f.stage, f.plan, relit ? shaded : f.placed, a.frame.seed, 0, frame);
    const RenderResult& r = frame.image;
    const std::string dir = many ? a.out + "/" + FrameName(k, num_frames) : a.out;
    std::filesystem::create_directories(dir);
    ImageWriteOptions write;
    write.jpeg_quality = a.jpeg_quality;
    write.description = frame.image_description;
    const std::string ext = "." + a.format;
    WriteImage(dir + "/rgb" + ext, r.rgb, write);
    WriteImage(dir + "/depth.exr", r.depth, write);
    WriteImage(dir + "/ids.png", r.ids, write);
    WriteImage(dir + "/overlay" + ext, DrawOverlay(r.rgb, frame.labels), write);
    WriteTextAtomically(dir + "/labels.json", FrameLabelsToJson(frame.labels));
    std::ostringstream line;
    line << "frame " << k << ": " << rig.intrinsics.width << "x" << rig.intrinsics.height << ", "
         << r.stats.primary_rays << " primary and " << r.stats.shadow_rays << " shadow rays, "
         << r.stats.edge_pixels << " edge pixels -> " << dir;
    task.Add();
    progress.Note(line.str());
  }
}

}  // namespace

void RegisterRenderCommand(CLI::App& app, int& exit_code) {
  auto a = std::make_shared<RenderArgs>();
  CLI::App* cmd = app.add_subcommand(
      "render", "Render frames: rgb, depth.exr, ids.png, labels.json and an overlay per frame");
  AddFrameOptions(*cmd, a->frame, /*multiple_frames=*/true);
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
  cmd->add_option("--exposure", a->exposure,
                  "Multiplies the radiance before tone mapping (default: the frame's, 0.6)");
  cmd->add_option("--shading", a->shading,
                  "Shading model, flat or pbr (default: the scene's sky.shading; docs/shading.md)");
  cmd->add_flag("--night", a->night,
                "The scene at night: no sun, the floodlights on its light poles lit (its night: "
                "block's settings or their defaults; docs/shading.md)");
  cmd->add_option("--light-samples", a->light_samples,
                  "Floodlights picked per shading point at night, 1-4")
      ->capture_default_str();
  cmd->add_option("--ao", a->ao_rays,
                  "Ambient occlusion rays per hit within 2 m (0, 1, 4, 9, 16): the sky's light "
                  "scaled by the share that escapes")
      ->capture_default_str();
  cmd->add_option("--threads", a->threads, "Worker threads (0: all cores)")->capture_default_str();
  AddQuietFlag(*cmd, a->quiet);
  cmd->callback([a, &exit_code] {
    RunRender(*a);
    exit_code = 0;
  });
}

}  // namespace sparksim
