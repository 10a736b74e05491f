#include "sparksim/sensor/sensor.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <numbers>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "sparksim/geometry/random.h"
#include "sparksim/sensor/tone.h"

namespace sparksim {
namespace {

// The inverse of the standard normal CDF: Acklam's rational approximation (relative error
// 1.2e-9), then one Halley step on erfc, to double precision.
double InverseNormalCdf(double p) {
  constexpr double a[] = {-3.969683028665376e+01, 2.209460984245205e+02, -2.759285104469687e+02,
                          1.383577518672690e+02,  -3.066479806614716e+01, 2.506628277459239e+00};
  constexpr double b[] = {-5.447609879822406e+01, 1.615858368580409e+02, -1.556989798598866e+02,
                          6.680131188771972e+01, -1.328068155288572e+01};
  constexpr double c[] = {-7.784894002430293e-03, -3.223964580411365e-01, -2.400758277161838e+00,
                          -2.549732539343734e+00, 4.374664141464968e+00,  2.938163982698783e+00};
  constexpr double d[] = {7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00,
                          3.754408661907416e+00};
  constexpr double low = 0.02425;
  double x;
  if (p < low || p > 1.0 - low) {
    const double q = std::sqrt(-2.0 * std::log(p < low ? p : 1.0 - p));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1.0);
    if (p > low) x = -x;
  } else {
    const double q = p - 0.5, r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1.0);
  }
  const double e = 0.5 * std::erfc(-x / std::numbers::sqrt2) - p;
  const double u = e * std::sqrt(2.0 * std::numbers::pi) * std::exp(0.5 * x * x);
  return x - u / (1.0 + 0.5 * x * u);
}

// The root-mean-square of the standard normal over each of the 65536 equal-probability
// intervals: E[x^2 | a < x < b] = 1 + (a phi(a) - b phi(b)) / (Phi(b) - Phi(a)), Phi(b) - Phi(a)
// = 1/65536, signed by the interval's side.
struct NormalTable {
  static constexpr int kSize = 65536;
  std::vector<float> t = std::vector<float>(kSize);
  NormalTable() {
    auto x_phi = [](double x) {
      return std::isfinite(x) ? x * std::exp(-0.5 * x * x) / std::sqrt(2.0 * std::numbers::pi)
                              : 0.0;
    };
    double lo = -std::numeric_limits<double>::infinity();
    for (int k = 0; k < kSize / 2; ++k) {
      const double hi = InverseNormalCdf(static_cast<double>(k + 1) / kSize);
      const double m2 = 1.0 + (x_phi(lo) - x_phi(hi)) * kSize;
      t[k] = static_cast<float>(-std::sqrt(std::max(m2, 0.0)));
      t[kSize - 1 - k] = -t[k];
      lo = hi;
    }
  }
};

constexpr float kPatternUnit = 1.0f / 6000.0f;  // a fixed-pattern deviate's int16 step

// The corner of the image farthest from the principal point, image px.
double CornerRadius(const CameraIntrinsics& c) {
  const double dx = std::max(c.cx + 0.5, c.width - 0.5 - c.cx);
  const double dy = std::max(c.cy + 0.5, c.height - 0.5 - c.cy);
  return std::hypot(dx, dy);
}

// Bilinear demosaic and the 2x downscale in one: each output pixel is the mean of the
// bilinear interpolation at its 2 x 2 photosites, a fixed filter on each colour plane
//   R: 9/16 at the block's own red, 3/16 at the next to the right and below, 1/16 diagonally;
//   B: the same towards the left and above; G: 6/16 at each own green, 1/16 at 4 neighbours.
// `m`: a balanced mosaic, `w` x `h` blocks; store(x, y, r, g, b) takes each output pixel.
template <typename Store>
void BilinearHalf(const std::uint16_t* m, int w, int h, Store store) {
  const std::size_t stride = 2 * static_cast<std::size_t>(w);
  tbb::parallel_for(tbb::blocked_range<int>(0, h, 8), [&](const auto& range) {
    for (int j = range.begin(); j != range.end(); ++j) {
      const int jm = std::max(j - 1, 0), jp = std::min(j + 1, h - 1);
      const std::uint16_t* r0 = m + (2 * j) * stride;       // R Gr
      const std::uint16_t* r1 = m + (2 * j + 1) * stride;   // Gb B
      const std::uint16_t* rn = m + (2 * jp) * stride;      // the next block row's R Gr
      const std::uint16_t* rp = m + (2 * jm + 1) * stride;  // the previous one's Gb B
      for (int i = 0; i < w; ++i) {
        const int im = std::max(i - 1, 0), ip = std::min(i + 1, w - 1);
        const std::uint32_t red = 9u * r0[2 * i] + 3u * r0[2 * ip] + 3u * rn[2 * i] + rn[2 * ip];
        const std::uint32_t blue =
            9u * r1[2 * i + 1] + 3u * r1[2 * im + 1] + 3u * rp[2 * i + 1] + rp[2 * im + 1];
        const std::uint32_t green = 6u * r0[2 * i + 1] + 6u * r1[2 * i] + r0[2 * im + 1] +
                                    rn[2 * i + 1] + rp[2 * i] + r1[2 * ip];
        store(i, j, (red + 8u) >> 4, (green + 8u) >> 4, (blue + 8u) >> 4);
      }
    }
  });
}

}  // namespace

const float* NormalTable16() {
  static const NormalTable table;
  return table.t.data();
}

SensorModel::SensorModel(const SensorOptions& options, const CameraIntrinsics& camera)
    : options_(options),
      width_(camera.width),
      height_(camera.height),
      p_(options.photosites_per_pixel),
      cx_(camera.cx),
      cy_(camera.cy) {
  options_.Check();
  const double corner = CornerRadius(camera);
  inv_corner2_ = 1.0 / (corner * corner);
  // 1 / (1 + k)^2 = corner_illumination at rho = 1.
  vignetting_k_ = 1.0 / std::sqrt(options_.corner_illumination) - 1.0;
  for (int c = 0; c < 2; ++c) {
    // The colour's image grows by 1 + shift / corner: its photosites trace positions shrunk
    // by that.
    magnification_[c] = static_cast<float>(1.0 / (1.0 + options_.lateral_ca_px[c] / corner));
  }
  column_rho2_.resize(static_cast<std::size_t>(mosaic_width()));
  for (int col = 0; col < mosaic_width(); ++col) {
    const double u = (col + 0.5) / p_ - 0.5 - cx_;
    column_rho2_[col] = static_cast<float>(u * u * inv_corner2_);
  }
  if (options_.prnu > 0.0 || options_.dsnu_e > 0.0) {
    const std::size_t sites = static_cast<std::size_t>(mosaic_width()) * mosaic_height();
    pattern_.resize(2 * sites);
    const std::uint64_t key = HashCombine(options_.pattern_seed, PurposeId("sensor.pattern"));
    const float* normal = NormalTable16();
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, sites, 1 << 16), [&](const auto& r) {
      for (std::size_t i = r.begin(); i != r.end(); ++i) {
        const std::uint64_t bits = Mix64(key + i);
        for (int k = 0; k < 2; ++k) {
          pattern_[2 * i + k] = static_cast<std::int16_t>(
              std::lround(normal[(bits >> (16 * k)) & 0xFFFF] / kPatternUnit));
        }
      }
    });
  }
  // ISP working codes: the largest white-balanced value fills 16 bits.
  const int range = options_.white_level() - options_.black_level;
  const double max_gain =
      *std::max_element(options_.white_balance.begin(), options_.white_balance.end());
  const double working_scale = 65535.0 / (range * max_gain);
  for (int c = 0; c < 3; ++c) {
    balance_[c] = static_cast<float>(options_.white_balance[c] * working_scale);
  }
  const SrgbQuantizer& quantize = SrgbQuantizer::Get();
  tone_.resize(65536);
  const double to_exposure = options_.saturation / (working_scale * range);
  for (int w = 0; w < 65536; ++w) {
    const float x = static_cast<float>(w * to_exposure);
    tone_[w] = quantize(options_.tone == SensorOptions::Tone::kAces ? ToneMapAces(x)
                                                                    : std::clamp(x, 0.0f, 1.0f));
  }
}

double SensorModel::Vignetting(double u, double v) const {
  const double rho2 = ((u - cx_) * (u - cx_) + (v - cy_) * (v - cy_)) * inv_corner2_;
  const double g = 1.0 + vignetting_k_ * rho2;
  return 1.0 / (g * g);
}

double SensorModel::AutoExposureGain(const Image<float>& mosaic, double* log_average,
                                     const SensorVariation& variation) const {
  // The log-average of the luminance of every 8th 2 x 2 block each way, in order (the same sum
  // whatever the thread count).
  constexpr int kStride = 8;
  double sum = 0.0;
  std::uint64_t n = 0;
  for (int j = 0; 2 * j + 1 < mosaic.height; j += kStride) {
    for (int i = 0; 2 * i + 1 < mosaic.width; i += kStride) {
      const double r = mosaic.at(2 * i, 2 * j), b = mosaic.at(2 * i + 1, 2 * j + 1);
      const double g = 0.5 * (mosaic.at(2 * i + 1, 2 * j) + mosaic.at(2 * i, 2 * j + 1));
      sum += std::log(std::max(0.2126 * r + 0.7152 * g + 0.0722 * b, 1e-3));
      ++n;
    }
  }
  const double target = variation.ae_target.value_or(options_.ae_target);
  const double average = n > 0 ? std::exp(sum / n) : target;
  if (log_average) *log_average = average;
  if (!options_.auto_exposure) return 1.0;
  return std::clamp(target / average, options_.ae_min_gain, options_.ae_max_gain);
}

namespace {

// One row of photosites to ADC codes (SensorModel::Expose), in a loop without branches or calls
// so the compiler vectorises it. With
// `balance_even` / `balance_odd` > 0 the codes are balanced (the black level off, the white balance's gain in working codes) on the way out.
struct ExposeRow {
  const float* in;
  const float* noise;
  const float* column_rho2;
  const std::int16_t* pattern;  // per photosite: gain and offset deviates, kPatternUnit each
                                // (zeros without a fixed pattern)
  std::uint16_t* out;
  int width;
  float rho2_row, k, scale_even, scale_odd, dark, read2, shot, full_well, conversion, black,
      white, prnu, dsnu, balance_even, balance_odd;
};

// A balanced code: the black level off, the white balance's gain in working codes.
// Above 16 bits (a white balance scaled up by a random dataset) clips.
inline std::uint16_t BalancedCode(float code, float black, float gain) {
  return static_cast<std::uint16_t>(
      static_cast<int>(std::min(std::max(code - black, 0.0f) * gain + 0.5f, 65535.0f)));
}

__attribute__((target_clones("avx2", "default"))) std::uint64_t ExposeRowCodes(
    const ExposeRow& r) {
  std::uint64_t at_white = 0;
  const float* __restrict in = r.in;
  const float* __restrict noise = r.noise;
  const float* __restrict rho2 = r.column_rho2;
  const std::int16_t* __restrict pattern = r.pattern;
  std::uint16_t* __restrict out = r.out;
  const bool balance = r.balance_even > 0.0f;
  for (int col = 0; col < r.width; ++col) {
    const float g = 1.0f + r.k * (rho2[col] + r.rho2_row);
    const float odd = static_cast<float>(col & 1);
    const float scale = r.scale_even + odd * (r.scale_odd - r.scale_even);
    const float prnu = r.prnu * kPatternUnit * pattern[2 * col];
    const float offset = r.dsnu * kPatternUnit * pattern[2 * col + 1];
    const float signal = in[col] / (g * g) * scale * (1.0f + prnu);
    const float collected = std::max(signal + r.dark, 0.0f);
    const float electrons =
        std::min(signal + r.dark + offset + std::sqrt(r.shot * collected + r.read2) * noise[col],
                 r.full_well);
    const float code = std::nearbyint(
        std::clamp(electrons * r.conversion + r.black, 0.0f, r.white));
    const float gain = r.balance_even + odd * (r.balance_odd - r.balance_even);
    out[col] = balance ? BalancedCode(code, r.black, gain)
                       : static_cast<std::uint16_t>(static_cast<int>(code));
    at_white += code >= r.white;
  }
  return at_white;
}

}  // namespace

std::uint64_t SensorModel::Expose(const Image<float>& mosaic, double gain, std::uint64_t seed,
                                  Image<std::uint16_t>& raw) const {
  return ExposeCodes(mosaic, gain, seed, false, {}, raw);
}

std::uint64_t SensorModel::ExposeCodes(const Image<float>& mosaic, double gain,
                                       std::uint64_t seed, bool balanced,
                                       const SensorVariation& variation,
                                       Image<std::uint16_t>& out) const {
  const int w = mosaic.width, h = mosaic.height;
  if (out.width != w || out.height != h || out.channels != 1) out = Image<std::uint16_t>(w, h, 1);
  const SensorOptions& o = options_;
  std::array<float, 3> scale;  // exposure units -> electrons, per colour
  for (int c = 0; c < 3; ++c) {
    scale[c] = static_cast<float>(gain * o.full_well_e / o.saturation * o.sensitivity[c]);
  }
  ExposeRow base{};
  base.column_rho2 = column_rho2_.data();
  base.width = w;
  base.k = static_cast<float>(vignetting_k_);
  base.dark = static_cast<float>(o.dark_e);
  const double read_noise = variation.read_noise_e.value_or(o.read_noise_e);
  base.read2 = static_cast<float>(read_noise * read_noise);
  std::array<float, 3> balance = balance_;
  balance[0] *= static_cast<float>(variation.white_balance_scale[0]);
  balance[2] *= static_cast<float>(variation.white_balance_scale[1]);
  base.shot = o.shot_noise ? 1.0f : 0.0f;
  base.full_well = static_cast<float>(o.full_well_e);
  base.conversion = static_cast<float>((o.white_level() - o.black_level) / o.full_well_e);
  base.black = static_cast<float>(o.black_level);
  base.white = static_cast<float>(o.white_level());
  base.prnu = static_cast<float>(o.prnu);
  base.dsnu = static_cast<float>(o.dsnu_e);
  const bool pattern = !pattern_.empty();
  const std::vector<std::int16_t> no_pattern(pattern ? 0 : 2 * static_cast<std::size_t>(w), 0);
  const std::uint64_t frame_key = HashCombine(seed, PurposeId("sensor.noise"));
  const float* normal = NormalTable16();
  std::atomic<std::uint64_t> saturated{0};
  tbb::parallel_for(tbb::blocked_range<int>(0, h, 4), [&](const auto& range) {
    std::uint64_t at_white = 0;
    std::vector<float> noise(static_cast<std::size_t>(w) + 3);
    for (int row = range.begin(); row != range.end(); ++row) {
      const std::size_t first = static_cast<std::size_t>(row) * w;
      // Four photosites' noise from each hash of (frame, photosite / 4).
      for (int col = 0; col < w; col += 4) {
        const std::uint64_t bits = Mix64(frame_key + ((first + col) >> 2));
        noise[col] = normal[bits & 0xFFFF];
        noise[col + 1] = normal[(bits >> 16) & 0xFFFF];
        noise[col + 2] = normal[(bits >> 32) & 0xFFFF];
        noise[col + 3] = normal[bits >> 48];
      }
      ExposeRow r = base;
      const double v = (row + 0.5) / p_ - 0.5 - cy_;
      r.rho2_row = static_cast<float>(v * v * inv_corner2_);
      r.scale_even = scale[MosaicColour(0, row)];
      r.scale_odd = scale[MosaicColour(1, row)];
      if (balanced) {
        r.balance_even = balance[MosaicColour(0, row)];
        r.balance_odd = balance[MosaicColour(1, row)];
      }
      r.in = &mosaic.data[first];
      r.noise = noise.data();
      r.pattern = pattern ? &pattern_[2 * first] : no_pattern.data();
      r.out = &out.data[first];
      at_white += ExposeRowCodes(r);
    }
    saturated.fetch_add(at_white, std::memory_order_relaxed);
  });
  return saturated.load();
}

template <typename Store>
void SensorModel::DemosaicInto(const Image<std::uint16_t>& balanced, Store store) const {
  const int w = balanced.width, h = balanced.height;
  if (options_.demosaic == SensorOptions::Demosaic::kBilinear && p_ == 2) {
    BilinearHalf(balanced.data.data(), w / 2, h / 2, store);
    return;
  }
  const cv::Mat mosaic(h, w, CV_16UC1, const_cast<std::uint16_t*>(balanced.data.data()));
  cv::Mat full, rgb;
  cv::cvtColor(mosaic, full,
               options_.demosaic == SensorOptions::Demosaic::kBilinear
                   ? cv::COLOR_BayerRGGB2RGB
                   : cv::COLOR_BayerRGGB2RGB_EA);
  if (p_ == 2) {
    cv::resize(full, rgb, cv::Size(w / 2, h / 2), 0.0, 0.0, cv::INTER_AREA);
  } else {
    rgb = full;
  }
  tbb::parallel_for(tbb::blocked_range<int>(0, rgb.rows, 8), [&](const auto& range) {
    for (int y = range.begin(); y != range.end(); ++y) {
      const std::uint16_t* row = rgb.ptr<std::uint16_t>(y);
      for (int x = 0; x < rgb.cols; ++x) store(x, y, row[3 * x], row[3 * x + 1], row[3 * x + 2]);
    }
  });
}

void SensorModel::Demosaic(const Image<std::uint16_t>& balanced,
                           Image<std::uint16_t>& rgb16) const {
  if (rgb16.width != width_ || rgb16.height != height_ || rgb16.channels != 3) {
    rgb16 = Image<std::uint16_t>(width_, height_, 3);
  }
  std::uint16_t* out = rgb16.data.data();
  const int w = width_;
  DemosaicInto(balanced, [out, w](int x, int y, std::uint32_t r, std::uint32_t g,
                                  std::uint32_t b) {
    std::uint16_t* o = out + 3 * (static_cast<std::size_t>(y) * w + x);
    o[0] = static_cast<std::uint16_t>(r);
    o[1] = static_cast<std::uint16_t>(g);
    o[2] = static_cast<std::uint16_t>(b);
  });
}

void SensorModel::Finish(const Image<std::uint16_t>& balanced, Image<std::uint8_t>& rgb) const {
  if (rgb.width != width_ || rgb.height != height_ || rgb.channels != 3) {
    rgb = Image<std::uint8_t>(width_, height_, 3);
  }
  std::uint8_t* out = rgb.data.data();
  const std::uint8_t* tone = tone_.data();
  const int w = width_;
  DemosaicInto(balanced, [out, tone, w](int x, int y, std::uint32_t r, std::uint32_t g,
                                        std::uint32_t b) {
    std::uint8_t* o = out + 3 * (static_cast<std::size_t>(y) * w + x);
    o[0] = tone[r];
    o[1] = tone[g];
    o[2] = tone[b];
  });
}

SensorStats SensorModel::Develop(const Image<float>& mosaic, std::uint64_t seed,
                                 Image<std::uint8_t>& rgb,
                                 const SensorVariation& variation) const {
  SensorStats stats;
  stats.gain = AutoExposureGain(mosaic, &stats.log_average, variation);
  static thread_local Image<std::uint16_t> balanced_scratch;
  Image<std::uint16_t>& balanced = balanced_scratch;
  stats.saturated = ExposeCodes(mosaic, stats.gain, seed, true, variation, balanced);
  Finish(balanced, rgb);
  return stats;
}

std::uint64_t SensorModel::BytesPerPixel(const SensorOptions& o) {
  if (o.ideal) return 0;
  const std::uint64_t sites =
      static_cast<std::uint64_t>(o.photosites_per_pixel) * o.photosites_per_pixel;
  const bool pattern = o.prnu > 0.0 || o.dsnu_e > 0.0;
  // The mosaic (float), the balanced mosaic (16 bits), the demosaiced image at the mosaic's size
  // and the downscaled one (3 x 16 bits each: OpenCV's path), the fixed pattern (2 x 16 bits).
  return sites * (sizeof(float) + sizeof(std::uint16_t) + 3 * sizeof(std::uint16_t) +
                  (pattern ? 2 * sizeof(std::int16_t) : 0)) +
         3 * sizeof(std::uint16_t);
}

}  // namespace sparksim
