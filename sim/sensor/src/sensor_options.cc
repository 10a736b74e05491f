#include "sparksim/sensor/sensor_options.h"

#include <cmath>
#include <stdexcept>

#include "sparksim/geometry/option_error.h"

namespace sparksim {
namespace {

void CheckRange(double value, double lo, double hi, const char* key) {
  if (!(std::isfinite(value) && value >= lo && value <= hi)) {
    throw OptionError(key, "must be within [" + std::to_string(lo) + ", " + std::to_string(hi) +
                               "], got " + std::to_string(value));
  }
}

}  // namespace

void SensorOptions::Check() const {
  if (ideal) return;
  if (photosites_per_pixel != 1 && photosites_per_pixel != 2) {
    throw OptionError("photosites_per_pixel", "must be 1 or 2");
  }
  CheckRange(corner_illumination, 0.05, 1.0, "corner_illumination");
  // Within the reach of the renderer's edge test (one pixel), so that the red and blue images
  // of an edge are supersampled where the green one is.
  for (double shift : lateral_ca_px) CheckRange(shift, -1.0, 1.0, "lateral_ca_px");
  CheckRange(psf_sigma_px, 0.0, 20.0, "psf_sigma_px");
  CheckRange(full_well_e, 1.0, 1e7, "full_well_e");
  CheckRange(saturation, 1e-3, 1e6, "saturation");
  for (double s : sensitivity) CheckRange(s, 1e-3, 1e3, "sensitivity");
  CheckRange(prnu, 0.0, 0.5, "prnu");
  CheckRange(dark_e, 0.0, full_well_e, "dark_e");
  CheckRange(dsnu_e, 0.0, full_well_e, "dsnu_e");
  CheckRange(read_noise_e, 0.0, full_well_e, "read_noise_e");
  if (adc_bits < 8 || adc_bits > 16) throw OptionError("adc_bits", "must be within [8, 16]");
  if (black_level < 0 || black_level >= white_level() / 2) {
    throw OptionError("black_level", "must be within [0, " + std::to_string(white_level() / 2) +
                                         ") for " + std::to_string(adc_bits) + " bits");
  }
  for (double g : white_balance) CheckRange(g, 1e-3, 64.0, "white_balance");
  CheckRange(ae_target, 1e-4, 1e3, "ae_target");
  CheckRange(ae_min_gain, 1e-4, 1e4, "ae_min_gain");
  CheckRange(ae_max_gain, ae_min_gain, 1e4, "ae_max_gain");
}

SensorOptions SensorPreset(const std::string& name) {
  SensorOptions o;
  if (name == "ideal") return o;
  if (name != "imx728_like") {
    throw OptionError("preset", "unknown sensor preset '" + name + "' (ideal, imx728_like)");
  }
  // docs/camera.md ("Sensor") gives the source of each number.
  o.preset = name;
  o.ideal = false;
  o.photosites_per_pixel = 2;
  o.corner_illumination = 0.75;
  o.lateral_ca_px = {0.4, -0.4};
  o.psf_sigma_px = 0.0;
  o.full_well_e = 10000.0;
  o.saturation = 4.0;
  o.sensitivity = {0.52, 1.0, 0.68};
  o.prnu = 0.006;
  o.dark_e = 0.5;
  o.dsnu_e = 0.5;
  o.read_noise_e = 2.0;
  o.shot_noise = true;
  o.adc_bits = 12;
  o.black_level = 256;
  o.white_balance = {1.0 / 0.52, 1.0, 1.0 / 0.68};
  o.demosaic = SensorOptions::Demosaic::kBilinear;
  o.auto_exposure = true;
  o.ae_target = 0.18;
  o.ae_min_gain = 0.25;
  o.ae_max_gain = 4.0;
  o.tone = SensorOptions::Tone::kAces;
  return o;
}

const char* DemosaicName(SensorOptions::Demosaic demosaic) {
  return demosaic == SensorOptions::Demosaic::kBilinear ? "bilinear" : "edge_aware";
}

const char* ToneName(SensorOptions::Tone tone) {
  return tone == SensorOptions::Tone::kAces ? "aces" : "srgb";
}

SensorOptions::Demosaic ParseDemosaic(const std::string& name) {
  if (name == "bilinear") return SensorOptions::Demosaic::kBilinear;
  if (name == "edge_aware") return SensorOptions::Demosaic::kEdgeAware;
  throw std::invalid_argument("unknown demosaic '" + name + "' (bilinear, edge_aware)");
}

SensorOptions::Tone ParseTone(const std::string& name) {
  if (name == "aces") return SensorOptions::Tone::kAces;
  if (name == "srgb") return SensorOptions::Tone::kSrgb;
  throw std::invalid_argument("unknown tone '" + name + "' (aces, srgb)");
}

}  // namespace sparksim
