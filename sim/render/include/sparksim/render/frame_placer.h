// The frames of a FrameSource placed on stages, from any thread: frame k's plan (the source's
// Plan(k, seed)) realised on the calling thread's stage of its scene (StagePool, PlaceFrame).
// Every command that makes frames of a source (`render`, `export-scene`, `model check`,
// `dataset`) and the Python module place them here; the frame pipeline (frame.h) shoots them.
#pragma once

#include <cstdint>
#include <string>

#include "sparksim/asset/asset.h"
#include "sparksim/io/camera_io.h"
#include "sparksim/render/frame.h"
#include "sparksim/render/stage.h"
#include "sparksim/scene/frame_plan.h"

namespace sparksim {

// `rig` with its image size and intrinsics scaled by `resolution_scale` (ScaleIntrinsics):
// what `--resolution-scale` does. Throws OptionError("resolution_scale") for a scale outside
// (0, 4] or one that makes the intrinsics invalid.
CameraConfig ScaledRig(const CameraConfig& rig, double resolution_scale);

class FramePlacer {
 public:
  // `source` outlives the placer. `source_file` names the source in errors; `off_track_key`
  // is the key of the error for a car off the track (empty: "frame K").
  FramePlacer(const FrameSource& source, std::string source_file, const CarAsset& car,
              std::string off_track_key = "");

  const FrameSource& source() const { return source_; }
  const std::string& source_file() const { return source_file_; }
  // Builds every scene's stage now, in parallel (else each on first use).
  void BuildAll() { stages_.BuildAll(); }

  struct Frame {
    FramePlan plan;
    Stage* stage = nullptr;  // the calling thread's
    PlacedFrame placed;
  };
  // Frame `frame` of the source drawn with `seed`, placed on the calling thread's stage: by
  // `pipeline` (FramePipeline::Place: over its camera's shutter) when given, else as planned
  // with the source's camera (PlaceFrame). Throws InputError naming the source file: key
  // "frame" for a frame outside the source, "scene" for a plan that names no scene, and the
  // off-track key for a car off an open track.
  Frame Place(std::int64_t frame, std::uint64_t seed, const FramePipeline* pipeline = nullptr);

 private:
  const FrameSource& source_;
  std::string source_file_;
  std::string off_track_key_;
  StagePool stages_;
};

}  // namespace sparksim
