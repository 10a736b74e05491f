// Sweep YAML (sparksim/harness/sweep.h), read from a file in scenarios/'s place.
#include "fuzz_input.h"
#include "sparksim/harness/sweep.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace sparksim;
  fuzz::Expect([&] { LoadSweep(fuzz::AsFile(fuzz::Text(data, size), "sweep.yaml")); });
  return 0;
}
