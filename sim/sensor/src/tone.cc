#include "sparksim/sensor/tone.h"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace sparksim {

SrgbQuantizer::SrgbQuantizer() {
  for (int code = 0; code < 255; ++code) {
    const double mid = (code + 0.5) / 255.0;  // encoded midpoint between code and code + 1
    thresholds_[code] =
        static_cast<float>(mid <= 0.04045 ? mid / 12.92 : std::pow((mid + 0.055) / 1.055, 2.4));
  }
  thresholds_[255] = std::numeric_limits<float>::infinity();
  for (int b = 0; b <= kBuckets; ++b) {
    const float start = static_cast<float>(b) / kBuckets;
    int code = 0;
    while (thresholds_[code] <= start) ++code;
    bucket_code_[b] = static_cast<std::uint8_t>(code);
    // Every value of the bucket is at most one code above its start.
    if (b > 0 && bucket_code_[b] - bucket_code_[b - 1] > 1) {
      throw std::logic_error("SrgbQuantizer: buckets too coarse");
    }
  }
}

const SrgbQuantizer& SrgbQuantizer::Get() {
  static const SrgbQuantizer quantizer;
  return quantizer;
}

}  // namespace sparksim
