// Scenario YAML (sparksim/scene/scenario.h), relative paths from scenarios/.
#include "fuzz_input.h"
#include "sparksim/scene/scenario.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace sparksim;
  fuzz::Expect([&] {
    LoadScenarioFromString(fuzz::Text(data, size), fuzz::SourceDir() + "/scenarios/fuzz.yaml");
  });
  return 0;
}
