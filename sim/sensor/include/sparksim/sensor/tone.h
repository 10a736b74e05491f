// The tone curve and the 8-bit sRGB encoding shared by the renderer's own film and the sensor
// model's image signal processor, so an image developed through either ends in the same codes.
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>

namespace sparksim {

// ACES filmic curve (Narkowicz 2015 fit): scene-linear exposure units in, display-linear
// [0, 1] out. Inline, for the renderer's vectorised shading.
inline float ToneMapAces(float x) {
  x = std::max(x, 0.0f);
  const float y = (x * (2.51f * x + 0.03f)) / (x * (2.43f * x + 0.59f) + 0.14f);
  return std::clamp(y, 0.0f, 1.0f);
}

// Display-linear value -> 8-bit sRGB code, rounded to the nearest code of the exact sRGB
// encoding: the 255 midpoints between codes are decoded to linear once; a bucket table gives
// the code at the bucket's start, and the buckets are fine enough (the curve's steepest part,
// near black, spans 0.2 codes per bucket) that one comparison, without a branch, finishes.
class SrgbQuantizer {
 public:
  SrgbQuantizer();
  std::uint8_t operator()(float linear) const {
    const float c = std::clamp(linear, 0.0f, 1.0f);
    const int code = bucket_code_[std::min(static_cast<int>(c * kBuckets), kBuckets - 1)];
    return static_cast<std::uint8_t>(code + (c >= thresholds_[code]));
  }
  // The one instance (built on first use).
  static const SrgbQuantizer& Get();

 private:
  static constexpr int kBuckets = 16384;
  std::array<float, 256> thresholds_;
  std::array<std::uint8_t, kBuckets + 1> bucket_code_;
};

}  // namespace sparksim
