// The sensor model: the renderer's photosite mosaic (linear light, RGGB) to the 8-bit image the
// network sees. The stages, in order (docs/camera.md, "Sensor"):
//   1. exposure      auto-exposure's gain: the frame's log-average luminance to ae_target
//   2. photosites    vignetting, channel sensitivity, fixed-pattern gain (PRNU), dark signal
//                    and offset (DSNU), shot and read noise, the full well, the ADC with its
//                    black level: raw codes
//   3. ISP           black level off, white balance, demosaic, the 2x downscale (two photosites
//                    per pixel), tone curve, sRGB codes
// Lateral colour and the lens's blur are the renderer's (RenderOptions::photosites: the red and
// blue photosites are traced through magnified positions, as a lens bends red and blue light
// differently, and every sample is displaced by the point spread function), since both act on
// the light before it is sampled.
//
// Noise is drawn per photosite from counter-based hashes of (frame seed, photosite) and the
// fixed pattern from (pattern_seed, photosite), so a frame is the same bytes for any thread
// count and the pattern is the same in every frame of the camera.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "sparksim/core/image.h"
#include "sparksim/geometry/camera.h"
#include "sparksim/sensor/sensor_options.h"

namespace sparksim {

// The colour of mosaic photosite (col, row): 0 red, 1 green, 2 blue (R G / G B from the top
// left).
inline int MosaicColour(int col, int row) { return (row & 1) + (col & 1); }

// A standard normal deviate from 16 random bits: the value of the normal's 1/65536-quantile
// interval they index (its root-mean-square, signed, so every interval keeps its share of the
// variance and the outermost ones their tail's). The 65536 values are symmetric: the mean is 0
// and the variance 1 to 1e-6.
const float* NormalTable16();
inline float NormalFromBits(std::uint16_t bits) { return NormalTable16()[bits]; }

struct SensorStats {
  double log_average = 0.0;  // the frame's log-average luminance (exposure units)
  double gain = 1.0;         // auto-exposure's gain (1 without it)
  std::uint64_t saturated = 0;  // photosites at the ADC's white level
};

// A camera's sensor and ISP, made once per camera and shared by every thread.
class SensorModel {
 public:
  // `camera`: the image's intrinsics (the mosaic has photosites_per_pixel times its size).
  SensorModel(const SensorOptions& options, const CameraIntrinsics& camera);

  const SensorOptions& options() const { return options_; }
  int photosites() const { return p_; }
  int mosaic_width() const { return width_ * p_; }
  int mosaic_height() const { return height_ * p_; }
  // Red and blue photosites' positions are traced scaled about the principal point by these
  // factors (lateral colour; 1: none), so that colour's image is scaled by the inverse: by
  // 1 + lateral_ca_px / corner radius, shifted outwards by lateral_ca_px at the corner.
  float red_magnification() const { return magnification_[0]; }
  float blue_magnification() const { return magnification_[1]; }
  float psf_sigma_px() const { return static_cast<float>(options_.psf_sigma_px); }
  // The lens's relative illumination at image position (u, v).
  double Vignetting(double u, double v) const;

  // The whole chain: `mosaic` (mosaic_width x mosaic_height, 1 channel, exposure units) to
  // `rgb` (the image's size, sRGB). `variation`: this frame's changes (random datasets).
  SensorStats Develop(const Image<float>& mosaic, std::uint64_t seed, Image<std::uint8_t>& rgb,
                      const SensorVariation& variation = {}) const;

  // The stages, for tests.
  double AutoExposureGain(const Image<float>& mosaic, double* log_average = nullptr,
                          const SensorVariation& variation = {}) const;
  // Stage 3 at `gain`: raw ADC codes; returns the photosites at the white level.
  std::uint64_t Expose(const Image<float>& mosaic, double gain, std::uint64_t seed,
                       Image<std::uint16_t>& raw) const;
  // Stage 4's demosaic: a balanced mosaic (the black level off and the white balance's gains,
  // in ISP working codes: the largest balanced value fills 16 bits) demosaiced (and
  // downscaled) to the image's size, in working codes.
  void Demosaic(const Image<std::uint16_t>& balanced, Image<std::uint16_t>& rgb16) const;

  // Memory a sensor of `options` takes per image pixel, bytes: one Develop's buffers and the
  // mosaic, and the fixed pattern (once per camera, counted as if per frame).
  static std::uint64_t BytesPerPixel(const SensorOptions& options);

 private:
  SensorOptions options_;
  int width_, height_, p_;
  double cx_, cy_;
  double inv_corner2_;  // 1 / (corner radius)^2, image px
  double vignetting_k_;
  std::array<float, 2> magnification_;
  std::vector<float> column_rho2_;  // per mosaic column: ((u - cx) / r_corner)^2
  // The fixed pattern per photosite (empty without PRNU and DSNU): the standard normal deviates
  // of its gain and its dark offset, in steps of 1/6000.
  std::vector<std::int16_t> pattern_;
  std::array<float, 3> balance_;    // working codes per raw code above black, per colour
  std::vector<std::uint8_t> tone_;  // working code -> sRGB code

  // Expose, the codes balanced on the way out when `balanced` (with the variation's white
  // balance and read noise).
  std::uint64_t ExposeCodes(const Image<float>& mosaic, double gain, std::uint64_t seed,
                            bool balanced, const SensorVariation& variation,
                            Image<std::uint16_t>& out) const;
  // Demosaic into store(x, y, r, g, b) per output pixel; Finish: into the sRGB image.
  template <typename Store>
  void DemosaicInto(const Image<std::uint16_t>& balanced, Store store) const;
  void Finish(const Image<std::uint16_t>& balanced, Image<std::uint8_t>& rgb) const;
};

}  // namespace sparksim
