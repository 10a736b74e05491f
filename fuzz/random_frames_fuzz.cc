// Random-dataset configuration YAML (sparksim/scene/random_frames.h), relative paths from
// scenarios/; a frame of the configuration is planned when it loads.
#include "fuzz_input.h"
#include "sparksim/scene/random_frames.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace sparksim;
  fuzz::Expect([&] {
    const auto source = LoadRandomFramesFromString(fuzz::Text(data, size),
                                                   fuzz::SourceDir() + "/scenarios/fuzz.yaml");
    source->Plan(0, 1);
  });
  return 0;
}
