#include "frames.h"

#include <tbb/task_arena.h>

#include <utility>

#include "sparksim/core/data_dir.h"
#include "sparksim/core/error.h"
#include "sparksim/geometry/option_error.h"
#include "sparksim/io/camera_io.h"
#include "sparksim/scene/frame_source.h"
#include "sparksim/scene/planned_frames.h"
#include "sparksim/scene/track.h"

namespace sparksim::python {

void FramesOptions::Check() const {
  if (random.empty() + scenario.empty() + scene.empty() != 2) {
    throw OptionError("random", "give exactly one of random, scenario and scene");
  }
  if (scene.empty() && !cars.empty()) throw OptionError("cars", "only with scene");
  if (!(resolution_scale > 0.0 && resolution_scale <= 4.0)) {
    throw OptionError("resolution_scale", "must be in (0, 4]");
  }
  frame.Check();
}

Frames::Frames(const FramesOptions& options) {
  options.Check();
  car_ = LoadCarAsset(FindData(options.asset));
  std::string off_track_key;
  if (!options.scene.empty()) {
    Scene scene = LoadScene(options.scene);
    CameraConfig camera = LoadCameraYaml(FindData(options.camera));
    source_ = std::make_unique<PlannedFrames>(
        std::move(scene), std::move(camera),
        ParsePlannedFrame(options.ego, options.cars, "ego", "cars"));
    off_track_key = "ego/cars s";
    dataset_frames_ = false;
  } else {
    const bool scenario = !options.scenario.empty();
    source_file_ = scenario ? options.scenario : options.random;
    source_ = LoadFrameSource(scenario ? FrameSourceKind::kScenario : FrameSourceKind::kRandom,
                              source_file_, car_.dims);
  }
  const CameraConfig rig = ScaledRig(source_->camera(), options.resolution_scale);
  if (options.frame.images) CheckImageMemory({rig.intrinsics}, 1, "resolution_scale", rig.sensor);
  FrameOptions frame_options = options.frame;
  frame_options.labels.visibility = source_->visibility();  // the configuration's, as the CLI
  pipeline_ = std::make_unique<FramePipeline>(car_, rig, frame_options);
  placer_ = std::make_unique<FramePlacer>(*source_, source_file_, car_, off_track_key);
}

Frame Frames::Make(std::int64_t frame, std::uint64_t seed, int threads) {
  Frame out;
  const auto make = [&] {
    tbb::this_task_arena::isolate([&] {
      const FramePlacer::Frame f = placer_->Place(frame, seed, pipeline_.get());
      pipeline_->Shoot(*f.stage, f.plan, f.placed, seed, 0, out);
      if (dataset_frames_) out.labels.split = f.plan.split;
    });
  };
  if (threads > 0) {
    tbb::task_arena arena(threads);
    arena.execute(make);
  } else {
    make();
  }
  return out;
}

}  // namespace sparksim::python
