#include "sparksim/render/frame_placer.h"

#include <stdexcept>

#include "sparksim/core/error.h"
#include "sparksim/geometry/option_error.h"

namespace sparksim {

CameraConfig ScaledRig(const CameraConfig& rig, double resolution_scale) {
  if (!(resolution_scale > 0.0 && resolution_scale <= 4.0)) {
    throw OptionError("resolution_scale", "must be in (0, 4]");
  }
  CameraConfig scaled = rig;
  scaled.intrinsics = ScaleIntrinsics(rig.intrinsics, resolution_scale);
  try {
    scaled.intrinsics.Check();
  } catch (const std::invalid_argument& e) {
    throw OptionError("resolution_scale", e.what());
  }
  return scaled;
}

FramePlacer::FramePlacer(const FrameSource& source, std::string source_file, const CarAsset& car,
                         std::string off_track_key)
    : source_(source),
      source_file_(std::move(source_file)),
      off_track_key_(std::move(off_track_key)),
      stages_(source.scenes(), car) {}

FramePlacer::Frame FramePlacer::Place(std::int64_t frame, std::uint64_t seed,
                                      const FramePipeline* pipeline) {
  const std::int64_t n = source_.num_frames();
  CheckInput(frame >= 0 && (n < 0 || frame < n), source_file_, 0, "frame",
             "frame " + std::to_string(frame) + " is outside the source's " +
                 (n < 0 ? std::string("frames (0 and up)") : std::to_string(n) + " frames"));
  Frame f;
  f.plan = source_.Plan(frame, seed);
  CheckInput(f.plan.scene >= 0 && f.plan.scene < static_cast<int>(source_.scenes().size()),
             source_file_, 0, "scene", "frame " + std::to_string(frame) + " names no scene");
  f.stage = &stages_.Local(f.plan.scene);
  try {
    f.placed = pipeline ? pipeline->Place(*f.stage, f.plan)
                        : PlaceFrame(*f.stage, f.plan, source_.camera());
  } catch (const std::out_of_range& e) {
    throw InputError(source_file_, 0,
                     off_track_key_.empty() ? "frame " + std::to_string(frame) : off_track_key_,
                     std::string("a car is off the track: ") + e.what());
  }
  return f;
}

}  // namespace sparksim
