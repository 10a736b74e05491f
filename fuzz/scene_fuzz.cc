// Scene YAML (sparksim/scene/track.h): parsed and its geometry built.
#include "fuzz_input.h"
#include "sparksim/scene/track.h"
#include "sparksim/scene/track_geometry.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace sparksim;
  fuzz::Expect([&] {
    const Scene scene = LoadSceneFromString(fuzz::Text(data, size), "fuzz.yaml");
    BuildTrackGeometry(scene);
  });
  return 0;
}
