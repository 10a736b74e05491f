// labels.json (sparksim/io/labels_json.h): read, written back and read again to the same text.
#include "fuzz_input.h"
#include "sparksim/io/labels_json.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace sparksim;
  fuzz::Expect([&] {
    const FrameLabels labels = FrameLabelsFromJson(fuzz::Text(data, size));
    const std::string text = FrameLabelsToJson(labels);
    if (FrameLabelsToJson(FrameLabelsFromJson(text)) != text) {
      throw std::logic_error("labels.json does not round-trip");
    }
  });
  return 0;
}
