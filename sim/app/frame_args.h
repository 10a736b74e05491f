// The command-line description of frames, shared by `sparksim render` and
// `sparksim export-scene`: either a scripted scenario's frames, a random dataset
// configuration's frames (with a seed), or one frame given by a scene and cars placed in
// track coordinates:
//
//   --scenario S.yaml  [--frame K | --frames A:B]      frames of a scripted scenario
//   --random R.yaml --seed S [--frame K | --frames A:B] frames of a random dataset
//   --scene SCENE.yaml [--camera C.yaml] [--frame K]    one frame built on the command line
//                                                       (K: its number, default 0):
//     --ego s=M,d=M[,yaw_deg=D]                         default s=0,d=0
//     --car s=M,d=M[,yaw_deg=D][,livery=COLOUR]         repeatable; s is required; ids 1..N
// --frames A:B is half open (frames A .. B-1). The camera is mounted on the ego car:
// world_from_cam = world_from_ego * vehicle_from_cam.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "sparksim/render/frame_placer.h"
#include "sparksim/scene/frame_plan.h"

namespace sparksim {

struct FrameArgs {
  std::string scenario;
  std::string random;
  std::uint64_t seed = 0;
  std::string scene;
  std::string camera = "assets/cameras/eav24_front_left.yaml";
  std::string asset = "assets/eav24/eav24.glb";
  std::string ego = "s=0,d=0";
  std::vector<std::string> cars;
  std::int64_t frame = 0;
  std::string frames;  // "A:B"
};

// Adds the options above to `cmd`, bound to `args` (which must outlive the parse);
// `--frames` only when `multiple_frames`.
void AddFrameOptions(CLI::App& cmd, FrameArgs& args, bool multiple_frames);

// The selected frames, placed by a FramePlacer (one stage per scene and thread, built on first
// use).
class FrameSelection {
 public:
  // Loads the source (scenario, random configuration or the command-line frame) and the
  // asset. Throws InputError on bad input.
  explicit FrameSelection(const FrameArgs& args);

  const FrameSource& source() const { return *source_; }
  const std::string& source_file() const { return source_file_; }
  const std::vector<std::int64_t>& frames() const { return frames_; }
  std::uint64_t seed() const { return seed_; }
  const CarAsset& car() const { return car_; }
  // The frame's plan, its stage with the cars set, and the placed poses (FramePlacer::Place:
  // over `pipeline`'s shutter when given). Throws InputError for a car off an open track.
  using Frame = FramePlacer::Frame;
  Frame Place(std::int64_t frame, const FramePipeline* pipeline = nullptr) {
    return placer_->Place(frame, seed_, pipeline);
  }

 private:
  std::unique_ptr<FrameSource> source_;
  std::string source_file_;
  CarAsset car_;
  std::vector<std::int64_t> frames_;
  std::uint64_t seed_ = 0;
  std::unique_ptr<FramePlacer> placer_;
};

}  // namespace sparksim
