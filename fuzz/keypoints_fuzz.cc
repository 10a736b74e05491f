// The keypoint sidecar of a non-glTF mesh (keypoints.yaml, docs/asset.md).
#include "../sim/asset/src/asset_assimp.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace sparksim;
  fuzz::Expect([&] {
    internal::ReadKeypointSidecar(fuzz::AsFile(fuzz::Text(data, size), "keypoints.yaml"));
  });
  return 0;
}
