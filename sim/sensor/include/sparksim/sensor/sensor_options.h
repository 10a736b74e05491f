// What the camera's sensor and image signal processor (ISP) do to the light the ray tracer
// computes, before the network sees an image (docs/camera.md, "Sensor"). Two presets:
//
//   ideal        the renderer's own film: each pixel's samples tone-mapped and averaged, no
//                mosaic, no noise (every output as without a sensor)
//   imx728_like  SPARK's camera as far as it is public: an RGGB sensor at twice the image's
//                resolution (3840x2160 read out, demosaiced, scaled to 1920x1080), shot and
//                read noise, fixed-pattern gain and offset, a 12-bit ADC with a black level,
//                daylight white balance, auto-exposure, the lens's blur, vignetting and
//                lateral colour; each
//                number and where it comes from in docs/camera.md
//
// Every field can be set in the camera YAML (sparksim/io/camera_io.h) on top of a preset.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>

namespace sparksim {

struct SensorOptions {
  enum class Demosaic { kBilinear, kEdgeAware };
  enum class Tone { kAces, kSrgb };

  std::string preset = "ideal";  // the preset the fields started from (for the records)
  bool ideal = true;             // the renderer's own film; no other field is used

  // Sampling: photosites per image pixel along each axis. 2: the sensor has twice the
  // image's resolution, every pixel is a 2 x 2 block of the mosaic (R G / G B) traced at its
  // photosites' centres, and the ISP scales the developed image down by 2; 1: one photosite
  // per pixel, the mosaic at the image's resolution.
  int photosites_per_pixel = 2;

  // Lens.
  double corner_illumination = 1.0;  // relative illumination at the image corner (vignetting),
                                     // falling as 1 / (1 + k rho^2)^2 (cos^4-like), 0.05..1
  std::array<double, 2> lateral_ca_px = {0.0, 0.0};  // red and blue images' radial shift at
                                                     // the corner relative to green, image px,
                                                     // -1..1 (outwards positive)
  double psf_sigma_px = 0.0;  // the lens's point spread function, a Gaussian's sigma (defocus,
                              // diffraction, aberrations), image px; 0: a perfect lens

  // Sensor.
  double full_well_e = 10000.0;  // electrons at saturation
  double saturation = 4.0;       // the exposure (scene-linear, after exposure) filling the well
  std::array<double, 3> sensitivity = {1.0, 1.0, 1.0};  // R, G, B relative to green
  double prnu = 0.0;          // per-photosite gain's standard deviation (fixed pattern), relative
  double dark_e = 0.0;        // mean dark signal per exposure, electrons
  double dsnu_e = 0.0;        // per-photosite dark offset's standard deviation, electrons
  double read_noise_e = 0.0;  // electrons, standard deviation
  bool shot_noise = true;     // photon and dark-current shot noise (Poisson, variance = mean)
  int adc_bits = 12;          // 8..16
  int black_level = 0;        // ADC codes added to every photosite (the pedestal)
  std::uint64_t pattern_seed = 0;  // the sensor unit's fixed pattern (PRNU, DSNU)

  // Image signal processor.
  std::array<double, 3> white_balance = {1.0, 1.0, 1.0};  // gains after the black level
  Demosaic demosaic = Demosaic::kEdgeAware;
  bool auto_exposure = false;
  double ae_target = 0.18;    // log-average luminance the exposure is brought to
  double ae_min_gain = 0.25;  // limits of the auto-exposure's gain on the frame's exposure
  double ae_max_gain = 4.0;
  Tone tone = Tone::kAces;  // aces: the renderer's filmic curve; srgb: clipped linear

  // OptionError naming the field (e.g. "read_noise_e") when a value is out of range.
  void Check() const;
  // The ADC's largest code, 2^adc_bits - 1: a full well.
  int white_level() const { return (1 << adc_bits) - 1; }
};

// What a random dataset changes of a camera's sensor frame by frame (RandomFramesConfig's
// `sensor`): unset fields keep the camera's own.
struct SensorVariation {
  std::optional<double> read_noise_e;  // replaces SensorOptions::read_noise_e
  std::optional<double> ae_target;     // replaces SensorOptions::ae_target
  // The ISP's white balance gains for red and blue multiplied by these (a colour cast: an
  // auto white balance that misjudged the light).
  std::array<double, 2> white_balance_scale = {1.0, 1.0};

  bool operator==(const SensorVariation&) const = default;
};

// "ideal" or "imx728_like"; OptionError("preset", ...) for another name.
SensorOptions SensorPreset(const std::string& name);
const char* DemosaicName(SensorOptions::Demosaic demosaic);
const char* ToneName(SensorOptions::Tone tone);
// std::invalid_argument for an unknown name.
SensorOptions::Demosaic ParseDemosaic(const std::string& name);
SensorOptions::Tone ParseTone(const std::string& name);

}  // namespace sparksim
