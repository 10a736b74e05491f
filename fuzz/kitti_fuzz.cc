// KITTI label_2 and calib text (sparksim/detector/kitti_io.h).
#include "fuzz_input.h"
#include "sparksim/detector/kitti_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace sparksim;
  const std::string text = fuzz::Text(data, size);
  fuzz::Expect([&] { ParseKittiLabelText(text); });
  fuzz::Expect([&] { ParseKittiCalibText(text); });
  return 0;
}
