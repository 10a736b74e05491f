#include "sparksim/render/frame.h"

#include <nlohmann/json.hpp>

#include "sparksim/geometry/option_error.h"
#include "sparksim/geometry/random.h"

namespace sparksim {

void FrameOptions::Check() const {
  render.Check();
  if (exposure && !(*exposure > 0.0)) throw OptionError("exposure", "must be positive");
}

FrameCamera::FrameCamera(const CameraIntrinsics& intrinsics, bool images) : camera_(intrinsics) {
  if (images) rays_ = std::make_unique<RayTable>(camera_);
}

FramePipeline::FramePipeline(const CarAsset& car, const CameraConfig& rig,
                             const FrameOptions& options)
    : rig_(rig), options_(options), labeler_(car) {
  options_.Check();
  cameras_.push_back(std::make_unique<FrameCamera>(rig_.intrinsics, options_.images));
}

int FramePipeline::AddCamera(const CameraIntrinsics& intrinsics, bool images) {
  cameras_.push_back(std::make_unique<FrameCamera>(intrinsics, images));
  return static_cast<int>(cameras_.size()) - 1;
}

PlacedFrame FramePipeline::Place(Stage& stage, const FramePlan& plan) const {
  return PlaceFrame(stage, plan, rig_);
}

void FramePipeline::Shoot(const Stage& stage, const FramePlan& plan, const PlacedFrame& placed,
                          std::uint64_t seed, int camera_index, Frame& frame) const {
  const FrameCamera& camera = *cameras_.at(camera_index);
  const World& world = stage.world();
  // 2. Labels first: the boxes of distant cars are supersampled whole.
  frame.labels = labeler_.Label(world, camera.camera(), placed.world_from_cam);
  if (camera.rays()) {
    // 3-5.
    RenderOptions render = options_.render;
    render.seed = FrameRenderSeed(seed, plan.frame);
    render.exposure = static_cast<float>(options_.exposure ? *options_.exposure : plan.exposure);
    render.supersample_boxes = SupersampleBoxes(frame.labels);
    RenderInto(world, *camera.rays(), placed.world_from_cam, stage.shading(), placed.lighting,
               render, frame.image);
    labeler_.AddImageMeasurements(world, *camera.rays(), placed.world_from_cam, frame.image.ids,
                                  frame.labels);
  } else {
    frame.image = RenderResult{};
  }
  // 6.
  FrameLabels& labels = frame.labels;
  labels.seed = seed;
  labels.frame = plan.frame;
  labels.time_s = plan.time_s;
  labels.scene = stage.scene().name;
  labels.vehicle_from_cam = rig_.vehicle_from_cam;
  frame.image_description =
      camera.rays() ? FrameImageDescription(labels.scene, seed, plan.frame, camera.intrinsics())
                    : std::string();
}

void FramePipeline::Make(Stage& stage, const FramePlan& plan, std::uint64_t seed,
                         Frame& frame) const {
  Shoot(stage, plan, Place(stage, plan), seed, 0, frame);
}

std::uint64_t FrameRenderSeed(std::uint64_t seed, std::int64_t frame) {
  return HashCombine(seed, static_cast<std::uint64_t>(frame));
}

std::string FrameImageDescription(const std::string& scene, std::uint64_t seed, std::int64_t frame,
                                  const CameraIntrinsics& c) {
  nlohmann::ordered_json meta;
  meta["scene"] = scene;
  meta["seed"] = seed;
  meta["frame"] = frame;
  meta["camera"] = {{"width", c.width}, {"height", c.height}, {"fx", c.fx},    {"fy", c.fy},
                    {"cx", c.cx},       {"cy", c.cy},         {"dist", c.dist}};
  return meta.dump();
}

}  // namespace sparksim
