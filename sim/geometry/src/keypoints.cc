#include "sparksim/geometry/keypoints.h"

namespace sparksim {

std::optional<int> KeypointIndex(std::string_view name) {
  for (int i = 0; i < kNumKeypoints; ++i) {
    if (kKeypointNames[i] == name) return i;
  }
  return std::nullopt;
}

}  // namespace sparksim
