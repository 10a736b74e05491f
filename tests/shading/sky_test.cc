// The Preetham sky against known answers: the Perez distribution is the zenith's value at the
// zenith; the zenith's luminance and chromaticity at hand-computed points; the circumsolar
// brightening; finite, non-negative radiance over the paper's whole range; haze whitens the
// zenith; the sun's transmittance by hand and its colour; the colour-matching functions'
// equal-energy white; Check() names the field.
#include "sparksim/shading/sky.h"

#include <cmath>
#include <numbers>
#include <string>

#include <gtest/gtest.h>

#include "sparksim/geometry/option_error.h"

namespace sparksim {
namespace {

constexpr float kPi = std::numbers::pi_v<float>;

float Radians(float deg) { return deg * kPi / 180.0f; }

// The direction at elevation `el` and azimuth `az` (deg, from +x towards +y).
Eigen::Vector3f Direction(float el, float az) {
  return {std::cos(Radians(el)) * std::cos(Radians(az)),
          std::cos(Radians(el)) * std::sin(Radians(az)), std::sin(Radians(el))};
}

PreethamSky Sky(float turbidity, float sun_elevation_deg, float sun_azimuth_deg = 0.0f) {
  SkyOptions o;
  o.turbidity = turbidity;
  o.sun_direction = Direction(sun_elevation_deg, sun_azimuth_deg);
  return PreethamSky(o);
}

float Luminance(const Eigen::Vector3f& rgb) {
  return 0.2126f * rgb.x() + 0.7152f * rgb.y() + 0.0722f * rgb.z();
}

// (max - min) / max of linear RGB: 0 for a grey.
float Saturation(const Eigen::Vector3f& rgb) {
  return (rgb.maxCoeff() - rgb.minCoeff()) / rgb.maxCoeff();
}

TEST(SkyPerez, AtTheZenithGivesTheZenithValues) {
  // theta = 0 and gamma = theta_s: F(0, theta_s) / F(0, theta_s) = 1 for Y, x and y alike.
  for (float t : {2.0f, 4.5f, 10.0f}) {
    for (float el : {3.0f, 30.0f, 75.0f}) {
      const PreethamSky sky = Sky(t, el, 40.0f);
      const float theta_s = Radians(90.0f - el);
      const Eigen::Vector3f xy_y = sky.SkyXyY(Eigen::Vector3f::UnitZ());
      const Eigen::Vector2f xy = PreethamZenithChromaticity(t, theta_s);
      EXPECT_NEAR(xy_y.x(), xy.x(), 1e-5f);
      EXPECT_NEAR(xy_y.y(), xy.y(), 1e-5f);
      EXPECT_NEAR(xy_y.z(), PreethamZenithLuminance(t, theta_s), 1e-5f * xy_y.z());
      EXPECT_TRUE(sky.SkyRadiance(Eigen::Vector3f::UnitZ() * 3.0f)
                      .isApprox(XyYToLinearSrgb(xy.x(), xy.y(), xy_y.z()), 1e-5f));
    }
  }
  // Perez's function itself: (1 + A e^B)(1 + C e^(D gamma) + E cos^2 gamma) at theta = 0.
  const PerezCoefficients k{-1.0f, -0.3f, 5.0f, -2.5f, 0.3f};
  EXPECT_NEAR(Perez(k, 0.0f, 0.5f),
              (1.0f - std::exp(-0.3f)) *
                  (1.0f + 5.0f * std::exp(-1.25f) + 0.3f * std::cos(0.5f) * std::cos(0.5f)),
              1e-6f);
}

TEST(SkyPerez, CoefficientsAreThePapers) {
  const auto k = PreethamCoefficients(2.0f);
  EXPECT_NEAR(k[0].a, 0.1787f * 2 - 1.4630f, 1e-6f);
  EXPECT_NEAR(k[0].d, 0.1206f * 2 - 2.5771f, 1e-6f);
  EXPECT_NEAR(k[1].c, -0.0004f * 2 + 0.2125f, 1e-6f);
  EXPECT_NEAR(k[2].e, -0.0109f * 2 + 0.0529f, 1e-6f);
}

TEST(SkyZenith, LuminanceMatchesTheHandComputation) {
  // T = 3, sun elevation 60 deg (theta_s = pi / 6):
  //   chi = (4/9 - 3/120)(pi - pi/3) = 0.419444 * 2.094395 = 0.878482
  //   tan chi = 1.205933
  //   Y_z = (4.0453 * 3 - 4.9710) * 1.205933 - 0.2155 * 3 + 2.4192
  //       = 7.1649 * 1.205933 - 0.6465 + 2.4192 = 10.4131 kcd/m^2
  EXPECT_NEAR(PreethamZenithLuminance(3.0f, kPi / 6.0f), 10.4131f, 1e-3f);
  // Sun at the zenith, T = 2: chi = (4/9 - 2/120) pi = 1.343904, tan chi = 4.331476,
  //   Y_z = 3.1196 * 4.331476 - 0.431 + 2.4192 = 15.5007 kcd/m^2
  EXPECT_NEAR(PreethamZenithLuminance(2.0f, 0.0f), 15.5007f, 2e-3f);
}

TEST(SkyZenith, ChromaticityMatchesTheHandComputation) {
  // theta_s = 0 leaves the constant column: x_z = 0.00394 T + 0.25886, y_z = 0.00516 T +
  // 0.26688; T = 2: (0.26674, 0.27720).
  const Eigen::Vector2f xy = PreethamZenithChromaticity(2.0f, 0.0f);
  EXPECT_NEAR(xy.x(), 0.26674f, 1e-5f);
  EXPECT_NEAR(xy.y(), 0.27720f, 1e-5f);
  // theta_s = 1, T = 1: the sum of all the matrix's entries of each row.
  const Eigen::Vector2f one = PreethamZenithChromaticity(1.0f, 1.0f);
  EXPECT_NEAR(one.x(),
              0.00166f - 0.00375f + 0.00209f - 0.02903f + 0.06377f - 0.03202f + 0.00394f +
                  0.11693f - 0.21196f + 0.06052f + 0.25886f,
              1e-5f);
  EXPECT_NEAR(one.y(),
              0.00275f - 0.00610f + 0.00317f - 0.04214f + 0.08970f - 0.04153f + 0.00516f +
                  0.15346f - 0.26756f + 0.06670f + 0.26688f,
              1e-5f);
}

TEST(SkyRadiance, BrighterNearTheSunThanAtNinetyDegrees) {
  for (float t : {2.0f, 6.0f, 10.0f}) {
    for (float el : {10.0f, 35.0f, 60.0f}) {
      const PreethamSky sky = Sky(t, el, 30.0f);
      // At the sun's elevation: 5 deg of azimuth from the sun against 90 deg.
      const float near = Luminance(sky.SkyRadiance(Direction(el, 30.0f + 5.0f)));
      const float far = Luminance(sky.SkyRadiance(Direction(el, 30.0f + 90.0f)));
      EXPECT_GT(near, 1.5f * far) << "turbidity " << t << " elevation " << el;
    }
  }
}

TEST(SkyRadiance, FiniteAndNonNegativeOverThePapersRange) {
  for (float t = 2.0f; t <= 10.0f; t += 0.5f) {
    for (float el : {1.0f, 2.0f, 5.0f, 10.0f, 20.0f, 45.0f, 70.0f, 89.0f, 90.0f}) {
      const PreethamSky sky = Sky(t, el, 15.0f);
      for (float view_el = -10.0f; view_el <= 90.0f; view_el += 2.5f) {
        for (float az = 0.0f; az < 360.0f; az += 7.5f) {
          const Eigen::Vector3f l = sky.SkyRadiance(Direction(view_el, az));
          ASSERT_TRUE(l.allFinite()) << "turbidity " << t << " elevation " << el;
          ASSERT_GE(l.minCoeff(), 0.0f) << "turbidity " << t << " elevation " << el;
          ASSERT_GT(Luminance(l), 0.0f);
        }
      }
      const Eigen::Vector3f sun = sky.SunRadiance();
      ASSERT_TRUE(sun.allFinite());
      ASSERT_GE(sun.minCoeff(), 0.0f);
    }
  }
}

TEST(SkyRadiance, HigherTurbidityGivesAWhiterZenith) {
  // Haze scatters all wavelengths alike: the deep blue of a clear zenith fades monotonically
  // with turbidity, at every sun elevation.
  for (float el : {5.0f, 15.0f, 30.0f, 60.0f, 90.0f}) {
    float previous = 1.0f;
    for (float t = 2.0f; t <= 10.0f; t += 1.0f) {
      const float s = Saturation(Sky(t, el).SkyRadiance(Eigen::Vector3f::UnitZ()));
      EXPECT_LT(s, previous) << "turbidity " << t << " elevation " << el;
      previous = s;
    }
  }
}

TEST(SkyRadiance, HorizonTurnsFromBlueToYellowWithTurbidity) {
  // Not "whiter with turbidity" throughout: the paper's fit takes the horizon at 90 deg from
  // a high sun from blue (x below D65's 0.3127) at T = 2 through white near T = 5-6 to yellow
  // at T = 10 (x, y above D65's) — the model's yellow hazy horizon (docs/shading.md).
  const PreethamSky clear = Sky(2.0f, 60.0f), hazy = Sky(10.0f, 60.0f);
  const Eigen::Vector3f horizon = Direction(1.0f, 90.0f);
  const Eigen::Vector3f c = clear.SkyXyY(horizon), h = hazy.SkyXyY(horizon);
  EXPECT_LT(c.x(), 0.3127f);
  EXPECT_GT(h.x(), 0.3127f);
  EXPECT_GT(h.y(), 0.3290f);
  // From T = 2 to 5 (clear to light haze) the horizon does whiten, at a high sun.
  EXPECT_LT(Saturation(Sky(5.0f, 60.0f).SkyRadiance(horizon)),
            Saturation(clear.SkyRadiance(horizon)));
}

TEST(SkySun, TransmittanceMatchesTheHandComputation) {
  // Sun at the zenith: m = 1 / (1 + 0.15 * 93.885^-1.253) = 0.999494.
  EXPECT_NEAR(RelativeOpticalMass(0.0f), 0.999494f, 1e-5f);
  EXPECT_NEAR(RelativeOpticalMass(Radians(60.0f)), 1.992764f, 1e-4f);
  // 550 nm, T = 3: Rayleigh exp(-0.008735 * 0.55^-4.08 * m) = 0.904762, aerosol (beta =
  // 0.04608 * 3 - 0.04586 = 0.09238) exp(-beta 0.55^-1.3 m) = 0.818030, ozone
  // exp(-0.12 exp(-0.5 (45/55)^2) 0.35 m) = 0.970409: 0.718221.
  EXPECT_NEAR(SunTransmittance(550.0f, 3.0f, 0.0f), 0.718221f, 1e-5f);
  // More air, more haze: less light; blue loses more than red.
  EXPECT_LT(SunTransmittance(550.0f, 3.0f, Radians(70.0f)), SunTransmittance(550.0f, 3.0f, 0.0f));
  EXPECT_LT(SunTransmittance(550.0f, 8.0f, 0.0f), SunTransmittance(550.0f, 3.0f, 0.0f));
  EXPECT_LT(SunTransmittance(450.0f, 3.0f, 0.0f), SunTransmittance(650.0f, 3.0f, 0.0f));
}

TEST(SkySun, RedderLowAndHazyAndAboutAHundredKiloluxHigh) {
  const auto redness = [](const Eigen::Vector3f& rgb) { return rgb.x() / rgb.z(); };
  EXPECT_GT(redness(Sky(3.0f, 5.0f).SunRadiance()), redness(Sky(3.0f, 60.0f).SunRadiance()));
  EXPECT_GT(redness(Sky(8.0f, 60.0f).SunRadiance()), redness(Sky(3.0f, 60.0f).SunRadiance()));
  // Outside the atmosphere 128 klx; through a clear one at the zenith 102 klx (measured clear
  // skies: ~100 klx), kcd/m^2 * sr = klx.
  const float e_clear = Luminance(Sky(2.0f, 90.0f).SunIrradiance());
  EXPECT_GT(e_clear, 90.0f);
  EXPECT_LT(e_clear, 115.0f);
  // The sky's radiance_scale scales the sun alike.
  SkyOptions o;
  o.radiance_scale = 1e-3f;
  const PreethamSky scaled(o);
  const PreethamSky plain(SkyOptions{});
  EXPECT_TRUE(scaled.SunRadiance().isApprox(plain.SunRadiance() * 1e-3f, 1e-5f));
  EXPECT_TRUE(scaled.SkyRadiance(Direction(20.0f, 10.0f))
                  .isApprox(plain.SkyRadiance(Direction(20.0f, 10.0f)) * 1e-3f, 1e-5f));
}

TEST(SkyColour, EqualEnergyIsWhiteAndD65IsOne) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int l = 380; l <= 780; l += 5)
    sum += CieColourMatching(static_cast<float>(l)).cast<double>() * 5.0;
  EXPECT_NEAR(sum.x() / sum.sum(), 1.0 / 3.0, 2e-3);
  EXPECT_NEAR(sum.y() / sum.sum(), 1.0 / 3.0, 2e-3);
  EXPECT_NEAR(sum.y(), 106.86, 0.5);  // CIE 1931: the integral of y-bar is 106.86 nm
  EXPECT_NEAR(CieColourMatching(555.0f).y(), 1.0f, 0.01f);
  EXPECT_TRUE(
      XyYToLinearSrgb(0.3127f, 0.3290f, 2.0f).isApprox(Eigen::Vector3f::Constant(2.0f), 2e-3f));
  EXPECT_EQ(XyYToLinearSrgb(0.3f, 0.0f, 1.0f), Eigen::Vector3f::Zero());
}

TEST(SkyOptionsCheck, NamesTheField) {
  const auto key_of = [](const SkyOptions& o) -> std::string {
    try {
      o.Check();
    } catch (const OptionError& e) {
      return e.key();
    }
    return "";
  };
  EXPECT_EQ(key_of(SkyOptions{}), "");
  SkyOptions o;
  o.turbidity = 1.5f;
  EXPECT_EQ(key_of(o), "turbidity");
  o.turbidity = 11.0f;
  EXPECT_EQ(key_of(o), "turbidity");
  o = {};
  o.sun_direction = Eigen::Vector3f::Zero();
  EXPECT_EQ(key_of(o), "sun_direction");
  o.sun_direction = Eigen::Vector3f(1.0f, 0.0f, -0.1f);
  EXPECT_EQ(key_of(o), "sun_direction");
  o = {};
  o.radiance_scale = 0.0f;
  EXPECT_EQ(key_of(o), "radiance_scale");
  o = {};
  o.turbidity = std::nanf("");
  EXPECT_THROW(PreethamSky{o}, std::invalid_argument);
  // The horizon itself is allowed (elevation 0).
  o = {};
  o.sun_direction = Eigen::Vector3f(1.0f, 0.0f, 0.0f);
  EXPECT_EQ(key_of(o), "");
}

}  // namespace
}  // namespace sparksim
