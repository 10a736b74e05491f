// A frame source from its file, as `--scenario S.yaml` and `--random R.yaml` name one: a
// scripted scenario (scenario.h) or a random dataset configuration (random_frames.h), loaded
// for a car of the given dimensions.
#pragma once

#include <memory>
#include <string>

#include "sparksim/asset/asset.h"
#include "sparksim/scene/frame_plan.h"

namespace sparksim {

enum class FrameSourceKind { kScenario, kRandom };

// Throws InputError naming file, line and key on bad input.
std::unique_ptr<FrameSource> LoadFrameSource(FrameSourceKind kind, const std::string& path,
                                             const CarDimensions& car);

}  // namespace sparksim
