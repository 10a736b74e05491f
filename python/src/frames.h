// The frames behind `sparksim.Frames`: a random dataset configuration's or a scripted
// scenario's frames, made the way `sparksim dataset` makes them (FramePlacer, FramePipeline):
// frame k drawn with seed S is the frame `sparksim dataset --random R.yaml --seed S` writes as
// frame k (its gt/NNNNNN.json and images/{split}/NNNNNN.jpg), and, less the split, the frame
// `sparksim render --random R.yaml --seed S --frame k` writes, given the same render options.
// Or one frame given by hand (PlannedFrames): a scene, a camera, the ego and the cars, as
// `sparksim render --scene S.yaml --camera C.yaml --ego ... --car ...` renders it.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "sparksim/asset/asset.h"
#include "sparksim/render/frame.h"
#include "sparksim/render/frame_placer.h"
#include "sparksim/scene/frame_plan.h"

namespace sparksim::python {

struct FramesOptions {
  std::string random;    // a random dataset configuration (scenarios/random_default.yaml), or
  std::string scenario;  // a scripted scenario, or
  std::string scene;     // a scene with the ego and cars below: exactly one of the three
  std::string camera = "assets/cameras/eav24_front_left.yaml";  // with scene
  std::string ego = "s=0,d=0";    // with scene, in the command line's words (planned_frames.h)
  std::vector<std::string> cars;  // with scene, one each
  std::string asset = "assets/eav24/eav24.glb";
  double resolution_scale = 1.0;  // scales the camera's image size and intrinsics
  FrameOptions frame;             // render options, images or labels only, exposure

  void Check() const;  // OptionError naming the field
};

class Frames {
 public:
  // Loads the source, the asset and the camera and builds the pipeline. Throws InputError
  // (file, line, key) on bad input, OptionError on bad options.
  explicit Frames(const FramesOptions& options);

  // Frame `frame` drawn with `seed` (with its dataset split in the labels unless it is a frame
  // given by hand), on `threads` threads (0: all cores); its parallel work is isolated, so
  // calls from several threads run side by side. Thread-safe.
  Frame Make(std::int64_t frame, std::uint64_t seed, int threads);

  const FrameSource& source() const { return *source_; }
  const std::string& source_file() const { return source_file_; }
  const CarAsset& car() const { return car_; }
  const FramePipeline& pipeline() const { return *pipeline_; }

 private:
  CarAsset car_;
  std::unique_ptr<FrameSource> source_;
  std::string source_file_;
  std::unique_ptr<FramePipeline> pipeline_;
  std::unique_ptr<FramePlacer> placer_;
  bool dataset_frames_ = true;  // a random or scripted source: the labels carry the split
};

}  // namespace sparksim::python
