// Camera YAML (sparksim/io/camera_io.h); a camera that loads is built (its valid region).
#include "fuzz_input.h"
#include "sparksim/geometry/camera.h"
#include "sparksim/io/camera_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace sparksim;
  fuzz::Expect([&] {
    const CameraConfig c = LoadCameraYaml(fuzz::AsFile(fuzz::Text(data, size), "camera.yaml"));
    const Camera camera(c.intrinsics);
    camera.PixelRay(0.5 * c.intrinsics.width, 0.5 * c.intrinsics.height);
  });
  return 0;
}
