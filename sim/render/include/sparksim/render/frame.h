// The frame pipeline: one frame (labels, images, metadata) made the same way by every command
// that makes frames (`render`, `dataset`, `run`, `sweep`, `bench dataset`), so a frame rendered
// by one of them is byte for byte the frame any other renders.
//
// The steps (docs/architecture.md):
//   1. place     the plan's ego and cars on the stage over the frame's window (PlaceFrame)
//   2. label     exact labels from the geometry and the camera model (Labeler::Label)
//   3. boxes     the boxes of small, distant cars, supersampled whole (SupersampleBoxes)
//   4. render    RGB, depth and instance ids (RenderInto), unless labels only; through the
//                camera's sensor unless it is ideal (the photosites, then SensorModel::Develop)
//   5. measure   visible boxes and pixel occlusion from the id image (AddImageMeasurements)
//   6. metadata  seed, frame, time, scene and the camera's mount into the labels; the images'
//                description (FrameImageDescription)
// Still frames (a zero window) are shot at their timestamp. The render's jitter seed is
// FrameRenderSeed(seed, frame) and the exposure the plan's unless FrameOptions replaces it.
// The dataset split is the dataset's to record (FrameLabels::split stays empty here).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sparksim/geometry/camera.h"
#include "sparksim/geometry/labels.h"
#include "sparksim/io/camera_io.h"
#include "sparksim/render/labeler.h"
#include "sparksim/render/renderer.h"
#include "sparksim/render/stage.h"
#include "sparksim/scene/frame_plan.h"
#include "sparksim/sensor/sensor.h"

namespace sparksim {

struct FrameOptions {
  // spp, edge_spp, adaptive, the edge thresholds and shadows; its seed, exposure, time_s and
  // supersample_boxes are set per frame.
  RenderOptions render;
  // The rig's camera (camera 0) renders images; false: its labels only (steps 3-5 skipped).
  // Cameras added later choose for themselves (FramePipeline::AddCamera).
  bool images = true;
  std::optional<double> exposure;  // replaces the plan's exposure
  // The labeler's: the visibility model (the source's, FrameSource::visibility) and its
  // tolerances.
  LabelOptions labels;

  void Check() const;  // OptionError naming the field
};

// The renderer's photosite options for `sensor` on `camera` (its principal point, the lateral
// colour's magnifications, the PSF).
PhotositeOptions PhotositesOf(const SensorModel& sensor, const CameraIntrinsics& camera);

// A camera the pipeline shoots through: the intrinsics, the camera model and, for images, its
// ray table and its sensor; made once per run and shared by every thread.
class FrameCamera {
 public:
  FrameCamera(const CameraIntrinsics& intrinsics, bool images, const SensorOptions& sensor = {});
  const CameraIntrinsics& intrinsics() const { return camera_.intrinsics(); }
  const Camera& camera() const { return camera_; }
  const RayTable* rays() const { return rays_.get(); }        // null without images
  const SensorModel* sensor() const { return sensor_.get(); }  // null: ideal or no images
  // The renderer's photosite options for the sensor (per_pixel 0 when ideal).
  PhotositeOptions photosites() const;

 private:
  Camera camera_;
  std::unique_ptr<RayTable> rays_;
  std::unique_ptr<SensorModel> sensor_;
};

struct Frame {
  FrameLabels labels;
  RenderResult image;             // rgb, depth, ids and samples; 0 x 0 when labels only
  std::string image_description;  // the images' metadata (FrameImageDescription)
};

// The frame pipeline of a run: the labeler of the car asset and the cameras, shared by every
// thread. Each call's stage is the caller's (one per thread: Place moves its cars).
class FramePipeline {
 public:
  // `rig`: the camera (camera 0) and its mount on the ego car. Builds the labeler's hulls.
  FramePipeline(const CarAsset& car, const CameraConfig& rig, const FrameOptions& options);

  const CameraConfig& rig() const { return rig_; }
  const FrameOptions& options() const { return options_; }
  const Labeler& labeler() const { return labeler_; }
  // Camera `index`: 0 is the rig's; AddCamera adds others on the same mount (KITTI's rectified
  // camera), rendering images or labels only, and returns their index. Not thread-safe: add
  // cameras before making frames. Every camera's images go through the rig's sensor.
  const FrameCamera& camera(int index = 0) const { return *cameras_.at(index); }
  int AddCamera(const CameraIntrinsics& intrinsics, bool images);

  // Step 1: the plan on `stage` (PlaceFrame with the rig's mount). Throws std::out_of_range for
  // a car off an open track.
  PlacedFrame Place(Stage& stage, const FramePlan& plan) const;
  // Steps 2-6 of the placed frame through camera `camera_index`, into `frame` (its image
  // buffers are reused when they have the right size). `seed` is the source's seed.
  void Shoot(const Stage& stage, const FramePlan& plan, const PlacedFrame& placed,
             std::uint64_t seed, int camera_index, Frame& frame) const;
  // Place, then Shoot through camera 0.
  void Make(Stage& stage, const FramePlan& plan, std::uint64_t seed, Frame& frame) const;

 private:
  CameraConfig rig_;
  FrameOptions options_;
  Labeler labeler_;
  std::vector<std::unique_ptr<FrameCamera>> cameras_;
};

// The memory, bytes, that making `frames_in_flight` frames at once with images through each of
// `cameras` takes: their ray tables once, and per frame the render's buffers
// (RenderBytesPerPixel), the sensor's (SensorModel::BytesPerPixel, unless `sensor` is ideal)
// and the encoded files' and overlay's buffers (12 bytes a pixel at most). An estimate made
// before anything is allocated; it leaves out the scenes' geometry.
std::uint64_t ImageMemoryEstimate(const std::vector<CameraIntrinsics>& cameras,
                                  int frames_in_flight, const SensorOptions& sensor = {});
// Throws OptionError(key, ...) when ImageMemoryEstimate exceeds `available_bytes`, naming the
// image size, the frames at once, both amounts and what to lower.
void CheckImageMemory(const std::vector<CameraIntrinsics>& cameras, int frames_in_flight,
                      std::uint64_t available_bytes, const std::string& key,
                      const SensorOptions& sensor = {});
// The same against the memory this process has left (AvailableMemoryBytes, sparksim/core);
// no check where that is unknown.
void CheckImageMemory(const std::vector<CameraIntrinsics>& cameras, int frames_in_flight,
                      const std::string& key, const SensorOptions& sensor = {});

// The seed of frame `frame`'s sensor noise, for a source drawn with `seed`.
std::uint64_t FrameSensorSeed(std::uint64_t seed, std::int64_t frame);

// The anti-aliasing jitter seed of frame `frame` of a source drawn with `seed`.
std::uint64_t FrameRenderSeed(std::uint64_t seed, std::int64_t frame);

// The metadata (ImageDescription) of a frame's images: scene, seed, frame and the camera
// intrinsics, as JSON text.
std::string FrameImageDescription(const std::string& scene, std::uint64_t seed, std::int64_t frame,
                                  const CameraIntrinsics& camera);

}  // namespace sparksim
