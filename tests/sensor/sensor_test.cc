// The sensor model against known answers: the noise table's moments, the measured noise
// variance against the shot + read (+ PRNU) model, flat colours through the mosaic and both
// demosaics, the fused bilinear downscale against OpenCV's demosaic and area resize,
// auto-exposure, vignetting, determinism across seeds, thread counts and frames.
#include "sparksim/sensor/sensor.h"

#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>
#include <tbb/global_control.h>

#include "sparksim/geometry/option_error.h"
#include "sparksim/geometry/random.h"
#include "sparksim/sensor/tone.h"

namespace sparksim {
namespace {

CameraIntrinsics SmallCamera(int w = 256, int h = 192) {
  CameraIntrinsics c;
  c.width = w;
  c.height = h;
  c.fx = c.fy = 200.0;
  c.cx = 0.5 * (w - 1);
  c.cy = 0.5 * (h - 1);
  return c;
}

// The imx728_like sensor without the effects a test is not about.
SensorOptions Plain() {
  SensorOptions o = SensorPreset("imx728_like");
  o.prnu = o.dsnu_e = o.dark_e = o.read_noise_e = 0.0;
  o.shot_noise = false;
  o.corner_illumination = 1.0;
  o.lateral_ca_px = {0.0, 0.0};
  o.auto_exposure = false;
  return o;
}

Image<float> FlatMosaic(const SensorModel& m, const std::array<float, 3>& rgb) {
  Image<float> mosaic(m.mosaic_width(), m.mosaic_height(), 1);
  for (int row = 0; row < mosaic.height; ++row) {
    for (int col = 0; col < mosaic.width; ++col) mosaic.at(col, row) = rgb[MosaicColour(col, row)];
  }
  return mosaic;
}

TEST(NormalTable, HasTheStandardNormalsMoments) {
  const float* t = NormalTable16();
  double sum = 0.0, sum2 = 0.0, sum4 = 0.0;
  for (int i = 0; i < 65536; ++i) {
    sum += t[i];
    sum2 += static_cast<double>(t[i]) * t[i];
    sum4 += std::pow(static_cast<double>(t[i]), 4);
    if (i > 0) {
      EXPECT_LE(t[i - 1], t[i]);
    }
  }
  EXPECT_NEAR(sum / 65536, 0.0, 1e-7);
  EXPECT_NEAR(sum2 / 65536, 1.0, 1e-5);
  EXPECT_NEAR(sum4 / 65536, 3.0, 0.01);  // the normal's kurtosis: the tails are there
  EXPECT_GT(t[65535], 4.0f);
  // The median interval's value is tiny; the quartiles at +-0.674.
  EXPECT_NEAR(t[16384], -0.6745, 2e-3);
  EXPECT_NEAR(t[49152], 0.6745, 2e-3);
}

struct Moments {
  double mean = 0.0, variance = 0.0;
};

// The raw codes' mean and variance over the green photosites (sensitivity 1).
Moments GreenMoments(const Image<std::uint16_t>& raw) {
  double sum = 0.0, sum2 = 0.0;
  std::uint64_t n = 0;
  for (int row = 0; row < raw.height; ++row) {
    for (int col = 0; col < raw.width; ++col) {
      if (MosaicColour(col, row) != 1) continue;
      const double v = raw.at(col, row);
      sum += v;
      sum2 += v * v;
      ++n;
    }
  }
  Moments m;
  m.mean = sum / n;
  m.variance = sum2 / n - m.mean * m.mean;
  return m;
}

// Measured noise variance against signal follows shot + read noise: var = K^2 (e + read^2) +
// 1/12 (the ADC's rounding), K the conversion gain in codes per electron, within 5 %, from
// 0.1 % of the full well to 75 %; with PRNU the fixed pattern's (K prnu e)^2 adds.
TEST(SensorNoise, VarianceFollowsShotAndReadNoise) {
  for (double prnu : {0.0, 0.01}) {
    SensorOptions o = Plain();
    o.shot_noise = true;
    o.read_noise_e = 3.0;
    o.prnu = prnu;
    const SensorModel m(o, SmallCamera());
    const double k = (o.white_level() - o.black_level) / o.full_well_e;
    for (double fraction : {0.001, 0.01, 0.05, 0.2, 0.5, 0.75}) {
      const float exposure = static_cast<float>(fraction * o.saturation);
      Image<std::uint16_t> raw;
      m.Expose(FlatMosaic(m, {exposure, exposure, exposure}), 1.0, 17, raw);
      const Moments measured = GreenMoments(raw);
      const double e = fraction * o.full_well_e;
      const double predicted =
          k * k * (e + o.read_noise_e * o.read_noise_e + prnu * prnu * e * e) + 1.0 / 12.0;
      EXPECT_NEAR(measured.variance / predicted, 1.0, 0.05)
          << "prnu " << prnu << ", " << e << " e-: measured " << measured.variance
          << " codes^2, predicted " << predicted;
      EXPECT_NEAR(measured.mean, o.black_level + k * e, 0.3) << e << " e-";
    }
  }
}

TEST(SensorNoise, ReadNoiseAloneAndTheFullWell) {
  SensorOptions o = Plain();
  o.read_noise_e = 5.0;
  const SensorModel m(o, SmallCamera());
  const double k = (o.white_level() - o.black_level) / o.full_well_e;
  Image<std::uint16_t> raw;
  m.Expose(FlatMosaic(m, {0.0f, 0.0f, 0.0f}), 1.0, 3, raw);
  const Moments dark = GreenMoments(raw);
  EXPECT_NEAR(dark.variance / (k * k * 25.0 + 1.0 / 12.0), 1.0, 0.05);
  EXPECT_NEAR(dark.mean, o.black_level, 0.1);
  // Twice the saturation: every photosite at the white level.
  const float over = static_cast<float>(2.0 * o.saturation);
  EXPECT_EQ(m.Expose(FlatMosaic(m, {over, over, over}), 1.0, 3, raw),
            static_cast<std::uint64_t>(raw.width) * raw.height);
  for (std::uint16_t code : raw.data) ASSERT_EQ(code, o.white_level());
}

// A flat colour through the mosaic, the white balance (which undoes the channels'
// sensitivities) and either demosaic comes back as the tone curve of that colour within one
// code, at one and two photosites per pixel.
TEST(SensorChain, FlatColourSurvivesMosaicAndDemosaic) {
  const SrgbQuantizer& quantize = SrgbQuantizer::Get();
  const std::array<std::array<float, 3>, 5> colours = {{{0.18f, 0.18f, 0.18f},
                                                        {0.9f, 0.05f, 0.05f},
                                                        {0.02f, 0.4f, 0.9f},
                                                        {2.5f, 1.2f, 0.3f},
                                                        {0.004f, 0.006f, 0.003f}}};
  for (int p : {1, 2}) {
    for (auto demosaic : {SensorOptions::Demosaic::kBilinear, SensorOptions::Demosaic::kEdgeAware}) {
      SensorOptions o = Plain();
      o.photosites_per_pixel = p;
      o.demosaic = demosaic;
      const SensorModel m(o, SmallCamera());
      for (const auto& c : colours) {
        // The scene colour as the sensor sees it: scaled by each channel's sensitivity.
        Image<float> mosaic = FlatMosaic(m, c);
        Image<std::uint8_t> rgb;
        m.Develop(mosaic, 1, rgb);
        ASSERT_EQ(rgb.width, 256);
        ASSERT_EQ(rgb.height, 192);
        for (int ch = 0; ch < 3; ++ch) {
          const int expected = quantize(ToneMapAces(c[ch]));
          int worst = 0;
          for (int y = 0; y < rgb.height; ++y) {
            for (int x = 0; x < rgb.width; ++x) {
              worst = std::max(worst, std::abs(rgb.at(x, y, ch) - expected));
            }
          }
          EXPECT_LE(worst, 1) << "p " << p << " " << DemosaicName(demosaic) << " colour ("
                              << c[0] << ", " << c[1] << ", " << c[2] << ") channel " << ch;
        }
      }
    }
  }
}

// The sensitivities are the sensor's: a flat grey reaches the ADC scaled by them.
TEST(SensorChain, RawCodesCarryTheChannelSensitivities) {
  SensorOptions o = Plain();
  const SensorModel m(o, SmallCamera());
  Image<std::uint16_t> raw;
  m.Expose(FlatMosaic(m, {1.0f, 1.0f, 1.0f}), 1.0, 0, raw);
  const double k = (o.white_level() - o.black_level) / o.full_well_e;
  const double e = o.full_well_e / o.saturation;
  EXPECT_NEAR(raw.at(0, 0), o.black_level + k * e * o.sensitivity[0], 0.5);
  EXPECT_NEAR(raw.at(1, 0), o.black_level + k * e, 0.5);
  EXPECT_NEAR(raw.at(1, 1), o.black_level + k * e * o.sensitivity[2], 0.5);
}

// The fused bilinear demosaic and 2x downscale equals OpenCV's bilinear Bayer demosaic followed
// by its area resize, away from the border (where their extrapolations differ).
TEST(SensorChain, BilinearHalfMatchesOpenCv) {
  SensorOptions o = Plain();
  o.demosaic = SensorOptions::Demosaic::kBilinear;
  const SensorModel m(o, SmallCamera());
  Image<std::uint16_t> balanced(m.mosaic_width(), m.mosaic_height(), 1);
  CounterRng rng(5, 0, "test");
  for (auto& v : balanced.data) v = static_cast<std::uint16_t>(rng.Below(60000));
  Image<std::uint16_t> ours;
  m.Demosaic(balanced, ours);
  const cv::Mat mosaic(balanced.height, balanced.width, CV_16UC1, balanced.data.data());
  cv::Mat full, half;
  cv::cvtColor(mosaic, full, cv::COLOR_BayerRGGB2RGB);
  cv::resize(full, half, cv::Size(ours.width, ours.height), 0.0, 0.0, cv::INTER_AREA);
  int worst = 0;
  for (int y = 2; y < ours.height - 2; ++y) {
    for (int x = 2; x < ours.width - 2; ++x) {
      for (int c = 0; c < 3; ++c) {
        worst = std::max(worst, std::abs(ours.at(x, y, c) - half.at<cv::Vec3w>(y, x)[c]));
      }
    }
  }
  EXPECT_LE(worst, 1);
}

TEST(SensorChain, AutoExposureBringsTheLogAverageToTheTarget) {
  SensorOptions o = Plain();
  o.auto_exposure = true;
  const SensorModel m(o, SmallCamera());
  double log_average = 0.0;
  // Half the blocks at 0.05, half at 0.8: the log-average is their geometric mean, 0.2.
  Image<float> mosaic(m.mosaic_width(), m.mosaic_height(), 1);
  for (int row = 0; row < mosaic.height; ++row) {
    for (int col = 0; col < mosaic.width; ++col) mosaic.at(col, row) = (col / 2) % 16 < 8 ? 0.05f : 0.8f;
  }
  EXPECT_NEAR(m.AutoExposureGain(mosaic, &log_average), o.ae_target / 0.2, 1e-4);
  EXPECT_NEAR(log_average, 0.2, 1e-6);
  // The limits.
  EXPECT_DOUBLE_EQ(m.AutoExposureGain(FlatMosaic(m, {1e-4f, 1e-4f, 1e-4f})), o.ae_max_gain);
  EXPECT_DOUBLE_EQ(m.AutoExposureGain(FlatMosaic(m, {90.0f, 90.0f, 90.0f})), o.ae_min_gain);
  o.auto_exposure = false;
  EXPECT_EQ(SensorModel(o, SmallCamera()).AutoExposureGain(mosaic), 1.0);
}

TEST(SensorChain, VignettingReachesTheCornerIllumination) {
  SensorOptions o = Plain();
  o.corner_illumination = 0.6;
  o.photosites_per_pixel = 1;
  const CameraIntrinsics camera = SmallCamera(257, 193);  // a photosite on the centre
  const SensorModel m(o, camera);
  EXPECT_DOUBLE_EQ(m.Vignetting(camera.cx, camera.cy), 1.0);
  EXPECT_NEAR(m.Vignetting(-0.5, -0.5), 0.6, 1e-12);
  EXPECT_NEAR(m.Vignetting(camera.width - 0.5, camera.height - 0.5), 0.6, 1e-12);
  Image<std::uint16_t> raw;
  m.Expose(FlatMosaic(m, {3.0f, 3.0f, 3.0f}), 1.0, 0, raw);
  const double centre = raw.at(128, 97) - o.black_level;  // green: (odd row, even column)
  const double corner = raw.at(0, 1) - o.black_level;     // green, next to the corner
  EXPECT_NEAR(corner / centre, m.Vignetting(0.0, 1.0), 2e-3);
}

// Lateral colour: the photosites of red trace positions scaled so that red's image is shifted
// outwards by lateral_ca_px[0] at the corner (blue's by [1]).
TEST(SensorChain, LateralColourShiftsTheImageAtTheCorner) {
  SensorOptions o = Plain();
  o.lateral_ca_px = {0.5, -0.3};
  const CameraIntrinsics camera = SmallCamera();
  const SensorModel m(o, camera);
  const double corner = std::hypot(camera.cx + 0.5, camera.cy + 0.5);
  // A point at the corner's radius is seen by the photosite whose traced position is it.
  EXPECT_NEAR(corner / m.red_magnification() - corner, 0.5, 1e-4);
  EXPECT_NEAR(corner / m.blue_magnification() - corner, -0.3, 1e-4);
  o.lateral_ca_px = {1.5, 0.0};
  EXPECT_THROW(o.Check(), OptionError);
}

TEST(SensorChain, DeterministicSeededAndThreadIndependent) {
  const SensorOptions o = SensorPreset("imx728_like");
  const SensorModel m(o, SmallCamera());
  CounterRng rng(9, 0, "test");
  Image<float> mosaic(m.mosaic_width(), m.mosaic_height(), 1);
  for (auto& v : mosaic.data) v = static_cast<float>(rng.Uniform(0.0, 1.0));
  Image<std::uint8_t> a, b, c, single;
  m.Develop(mosaic, 42, a);
  m.Develop(mosaic, 42, b);
  m.Develop(mosaic, 43, c);
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    m.Develop(mosaic, 42, single);
  }
  EXPECT_EQ(a.data, b.data);
  EXPECT_EQ(a.data, single.data);
  EXPECT_NE(a.data, c.data);
}

// PRNU and DSNU are the sensor unit's: the same in every frame, another with another
// pattern_seed.
TEST(SensorChain, FixedPatternIsTheSameInEveryFrame) {
  SensorOptions o = Plain();
  o.prnu = 0.02;
  o.dsnu_e = 3.0;
  const SensorModel m(o, SmallCamera());
  const Image<float> flat = FlatMosaic(m, {1.0f, 1.0f, 1.0f});
  Image<std::uint16_t> first, second, other;
  m.Expose(flat, 1.0, 1, first);
  m.Expose(flat, 1.0, 2, second);
  EXPECT_EQ(first.data, second.data);  // no temporal noise: the pattern alone
  o.pattern_seed = 1;
  SensorModel(o, SmallCamera()).Expose(flat, 1.0, 1, other);
  EXPECT_NE(first.data, other.data);
  EXPECT_GT(GreenMoments(first).variance, 1.0);
}

// A frame's variation: auto-exposure's target moves the image's brightness, a white-balance
// scale tints red or blue, and read noise replaces the camera's; no variation is the camera.
TEST(SensorChain, FrameVariationChangesExposureColourAndNoise) {
  SensorOptions o = Plain();
  o.auto_exposure = true;
  o.ae_max_gain = 100.0;
  const SensorModel m(o, SmallCamera());
  const Image<float> grey = FlatMosaic(m, {0.05f, 0.05f, 0.05f});
  const SrgbQuantizer& quantize = SrgbQuantizer::Get();
  Image<std::uint8_t> base, brighter, redder, noisy;
  m.Develop(grey, 1, base);
  EXPECT_NEAR(base.at(10, 10, 1), quantize(ToneMapAces(0.18f)), 1);  // 0.05 exposed to 0.18
  SensorVariation v;
  v.ae_target = 0.36;
  m.Develop(grey, 1, brighter, v);
  EXPECT_NEAR(brighter.at(10, 10, 1), quantize(ToneMapAces(0.36f)), 1);
  v = {};
  v.white_balance_scale = {1.2, 1.0};
  m.Develop(grey, 1, redder, v);
  EXPECT_NEAR(redder.at(10, 10, 0), quantize(ToneMapAces(0.18f * 1.2f)), 1);
  EXPECT_EQ(redder.at(10, 10, 2), base.at(10, 10, 2));
  v = {};
  v.read_noise_e = 40.0;
  m.Develop(grey, 1, noisy, v);
  EXPECT_NE(noisy.data, base.data);
  Image<std::uint8_t> again;
  m.Develop(grey, 1, again, SensorVariation{});
  EXPECT_EQ(again.data, base.data);
}

TEST(SensorOptions, PresetsAndChecks) {
  EXPECT_TRUE(SensorPreset("ideal").ideal);
  const SensorOptions imx = SensorPreset("imx728_like");
  EXPECT_FALSE(imx.ideal);
  EXPECT_EQ(imx.photosites_per_pixel, 2);
  EXPECT_NO_THROW(imx.Check());
  // The white balance undoes the sensitivities.
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(imx.white_balance[c] * imx.sensitivity[c], 1.0, 1e-12);
  try {
    SensorPreset("imx999");
    FAIL();
  } catch (const OptionError& e) {
    EXPECT_EQ(e.key(), "preset");
  }
  SensorOptions o = imx;
  o.black_level = 3000;
  try {
    o.Check();
    FAIL();
  } catch (const OptionError& e) {
    EXPECT_EQ(e.key(), "black_level");
  }
  o = imx;
  o.photosites_per_pixel = 3;
  EXPECT_THROW(o.Check(), OptionError);
}

}  // namespace
}  // namespace sparksim
