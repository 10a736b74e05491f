#include "sparksim/render/frame.h"

#include <algorithm>

#include <nlohmann/json.hpp>

#include "sparksim/core/memory.h"
#include "sparksim/geometry/option_error.h"
#include "sparksim/geometry/random.h"

namespace sparksim {
namespace {

// The camera's motion over the window of `shutter` (a camera that is not still): the rows'
// times, and the mean angular and linear velocity over the window in the camera frame at the
// timestamp, as the ego's odometry would report them for the frame.
CameraMotion CameraMotionOf(const PoseTrajectory& world_from_cam, const Shutter& shutter,
                            int height) {
  CameraMotion m;
  m.row_time_offset_s = shutter.MidExposureOffset(height);
  m.row_time_per_row_s = shutter.MidExposureSlope(height);
  const double start = shutter.WindowStart(), end = shutter.WindowEnd();
  if (!(end > start)) return m;
  const Eigen::Isometry3d cam = world_from_cam.At(0.0);
  const Eigen::Isometry3d cam_from_start = cam.inverse() * world_from_cam.At(start);
  const Eigen::Isometry3d cam_from_end = cam.inverse() * world_from_cam.At(end);
  const Eigen::AngleAxisd turn(cam_from_start.linear().transpose() * cam_from_end.linear());
  m.angular_velocity = cam_from_start.linear() * turn.axis() * (turn.angle() / (end - start));
  m.velocity = (cam_from_end.translation() - cam_from_start.translation()) / (end - start);
  return m;
}

}  // namespace

void FrameOptions::Check() const {
  render.Check();
  if (exposure && !(*exposure > 0.0)) throw OptionError("exposure", "must be positive");
  try {
    labels.Check();
  } catch (const std::invalid_argument& e) {
    throw OptionError("visibility", e.what());
  }
}

FrameCamera::FrameCamera(const CameraIntrinsics& intrinsics, bool images,
                         const SensorOptions& sensor)
    : camera_(intrinsics) {
  if (!images) return;
  rays_ = std::make_unique<RayTable>(camera_);
  if (!sensor.ideal) sensor_ = std::make_unique<SensorModel>(sensor, intrinsics);
}

PhotositeOptions PhotositesOf(const SensorModel& sensor, const CameraIntrinsics& camera) {
  PhotositeOptions o;
  o.per_pixel = sensor.photosites();
  o.cx = static_cast<float>(camera.cx);
  o.cy = static_cast<float>(camera.cy);
  o.red_magnification = sensor.red_magnification();
  o.blue_magnification = sensor.blue_magnification();
  o.psf_sigma_px = sensor.psf_sigma_px();
  return o;
}

PhotositeOptions FrameCamera::photosites() const {
  return sensor_ ? PhotositesOf(*sensor_, intrinsics()) : PhotositeOptions{};
}

FramePipeline::FramePipeline(const CarAsset& car, const CameraConfig& rig,
                             const FrameOptions& options)
    : rig_(rig), options_(options), labeler_(car, options.labels) {
  options_.Check();
  cameras_.push_back(std::make_unique<FrameCamera>(rig_.intrinsics, options_.images, rig_.sensor));
}

int FramePipeline::AddCamera(const CameraIntrinsics& intrinsics, bool images) {
  cameras_.push_back(std::make_unique<FrameCamera>(intrinsics, images, rig_.sensor));
  return static_cast<int>(cameras_.size()) - 1;
}

PlacedFrame FramePipeline::Place(Stage& stage, const FramePlan& plan) const {
  const Shutter& shutter = rig_.shutter;
  if (shutter.still()) return PlaceFrame(stage, plan, rig_);
  // The cars' and the camera's poses over every row's exposure.
  FramePlan over_shutter = plan;
  over_shutter.window.start_s = std::min(plan.window.start_s, shutter.WindowStart());
  over_shutter.window.end_s = std::max(plan.window.end_s, shutter.WindowEnd());
  return PlaceFrame(stage, over_shutter, rig_);
}

void FramePipeline::Shoot(const Stage& stage, const FramePlan& plan, const PlacedFrame& placed,
                          std::uint64_t seed, int camera_index, Frame& frame) const {
  const FrameCamera& camera = *cameras_.at(camera_index);
  const World& world = stage.world();
  const Shutter& shutter = rig_.shutter;
  // 2. Labels first: the boxes of distant cars are supersampled whole.
  frame.labels = shutter.still() ? labeler_.Label(world, camera.camera(), placed.world_from_cam)
                                 : labeler_.Label(world, camera.camera(),
                                                  placed.world_from_cam_motion, shutter);
  if (camera.rays()) {
    // 3-5. A still camera at the timestamp's pose; a moving one along its poses.
    RenderOptions render = options_.render;
    render.seed = FrameRenderSeed(seed, plan.frame);
    render.exposure = static_cast<float>(options_.exposure ? *options_.exposure : plan.exposure);
    render.supersample_boxes = SupersampleBoxes(frame.labels);
    render.photosites = camera.photosites();
    const ShadingTables& shading = placed.shading ? *placed.shading : stage.shading();
    if (shutter.still()) {
      RenderInto(world, *camera.rays(), placed.world_from_cam, shading, placed.lighting, render,
                 frame.image);
      labeler_.AddImageMeasurements(world, *camera.rays(), placed.world_from_cam, frame.image.ids,
                                    frame.labels);
    } else {
      RenderInto(world, *camera.rays(), placed.world_from_cam_motion, shutter, shading,
                 placed.lighting, render, frame.image);
      labeler_.AddImageMeasurements(world, *camera.rays(), placed.world_from_cam_motion, shutter,
                                    frame.image.ids, frame.labels);
    }
    if (camera.sensor()) {
      camera.sensor()->Develop(frame.image.mosaic, FrameSensorSeed(seed, plan.frame),
                               frame.image.rgb, plan.sensor);
    }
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
  if (!shutter.still()) {
    labels.camera_motion =
        CameraMotionOf(placed.world_from_cam_motion, shutter, camera.intrinsics().height);
  }
  frame.image_description =
      camera.rays() ? FrameImageDescription(labels.scene, seed, plan.frame, camera.intrinsics())
                    : std::string();
}

void FramePipeline::Make(Stage& stage, const FramePlan& plan, std::uint64_t seed,
                         Frame& frame) const {
  Shoot(stage, plan, Place(stage, plan), seed, 0, frame);
}

std::uint64_t ImageMemoryEstimate(const std::vector<CameraIntrinsics>& cameras,
                                  int frames_in_flight, const SensorOptions& sensor) {
  constexpr std::uint64_t kRayTableNode = sizeof(float) * 2 + 1;  // RayTable: xy and valid
  constexpr std::uint64_t kFilesPerPixel = 12;  // encoded rgb, depth, ids; the overlay
  std::uint64_t bytes = 0;
  for (const CameraIntrinsics& c : cameras) {
    const std::uint64_t pixels = static_cast<std::uint64_t>(c.width) * c.height;
    const std::uint64_t sensor_bytes = SensorModel::BytesPerPixel(sensor);
    const std::uint64_t nodes = static_cast<std::uint64_t>(c.width + 1) * (c.height + 1);
    bytes += nodes * kRayTableNode + static_cast<std::uint64_t>(std::max(1, frames_in_flight)) *
                                         pixels *
                                         (RenderBytesPerPixel() + sensor_bytes + kFilesPerPixel);
  }
  return bytes;
}

void CheckImageMemory(const std::vector<CameraIntrinsics>& cameras, int frames_in_flight,
                      std::uint64_t available_bytes, const std::string& key,
                      const SensorOptions& sensor) {
  const std::uint64_t need = ImageMemoryEstimate(cameras, frames_in_flight, sensor);
  if (need <= available_bytes) return;
  std::string sizes;
  for (const CameraIntrinsics& c : cameras) {
    sizes +=
        (sizes.empty() ? "" : " and ") + std::to_string(c.width) + " x " + std::to_string(c.height);
  }
  throw OptionError(key, "images of " + sizes + " px, " + std::to_string(frames_in_flight) +
                             " frame(s) at once (one per thread), need about " +
                             ByteSizeText(need) + "; " + ByteSizeText(available_bytes) +
                             " of memory is available: lower the resolution (the camera's "
                             "width and height, or --resolution-scale) or --threads");
}

void CheckImageMemory(const std::vector<CameraIntrinsics>& cameras, int frames_in_flight,
                      const std::string& key, const SensorOptions& sensor) {
  if (const std::optional<std::uint64_t> available = AvailableMemoryBytes()) {
    CheckImageMemory(cameras, frames_in_flight, *available, key, sensor);
  }
}

std::uint64_t FrameSensorSeed(std::uint64_t seed, std::int64_t frame) {
  return HashCombine(FrameRenderSeed(seed, frame), PurposeId("sensor"));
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
