#include "sparksim/scene/frame_source.h"

#include "sparksim/scene/random_frames.h"
#include "sparksim/scene/scenario.h"

namespace sparksim {

std::unique_ptr<FrameSource> LoadFrameSource(FrameSourceKind kind, const std::string& path,
                                             const CarDimensions& car) {
  if (kind == FrameSourceKind::kScenario) {
    return LoadScenario(path, ScenarioLoadOptions::ForCar(car));
  }
  return LoadRandomFrames(path, RandomFramesLoadOptions::ForCar(car));
}

}  // namespace sparksim
