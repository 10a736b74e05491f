// Procedural textures: deterministic, mean-preserving at every footprint, and filtered so that a
// surface sampled by a pixel grid does not shimmer when the grid moves by a fraction of a pixel.
#include "sparksim/shading/texture.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "sparksim/geometry/option_error.h"

namespace sparksim {
namespace {

constexpr SurfaceTexture kKinds[] = {SurfaceTexture::kAsphalt, SurfaceTexture::kGrass,
                                     SurfaceTexture::kGravel, SurfaceTexture::kConcrete,
                                     SurfaceTexture::kPaint};

double Luma(const Eigen::Vector3f& m) { return (m.x() + m.y() + m.z()) / 3.0; }

TEST(TextureTest, GradientNoiseIsZeroOnTheLatticeBoundedAndContinuous) {
  double largest = 0.0, mean = 0.0;
  int n = 0;
  for (int i = -20; i < 20; ++i) {
    for (int j = -20; j < 20; ++j) {
      EXPECT_EQ(GradientNoise(Eigen::Vector2d(i, j), 7), 0.0);
      for (double f : {0.25, 0.5, 0.75}) {
        const Eigen::Vector2d p(i + f, j + 0.5 * f);
        const double v = GradientNoise(p, 7);
        largest = std::max(largest, std::abs(v));
        mean += v;
        ++n;
        // Lipschitz: a 1e-6 step changes it by little more than 1e-6 times the gradient bound.
        EXPECT_LT(std::abs(GradientNoise(p + Eigen::Vector2d(1e-6, 0), 7) - v), 1e-5);
      }
    }
  }
  EXPECT_LE(largest, 1.0);
  EXPECT_GT(largest, 0.5);  // it uses its range
  EXPECT_LT(std::abs(mean / n), 0.05);
  EXPECT_NE(GradientNoise({0.3, 0.4}, 7), GradientNoise({0.3, 0.4}, 8));
  EXPECT_EQ(GradientNoise({0.3, 0.4}, 7), GradientNoise({0.3, 0.4}, 7));
}

TEST(TextureTest, OctaveWeightKeepsFourPixelsAPeriodAndDropsTheNyquistLimit) {
  EXPECT_EQ(OctaveWeight(10.0, 0.0), 1.0);
  EXPECT_EQ(OctaveWeight(10.0, 0.025), 1.0);  // four footprints a period
  EXPECT_EQ(OctaveWeight(10.0, 0.05), 0.0);   // two: the Nyquist limit
  EXPECT_NEAR(OctaveWeight(10.0, 0.0375), 0.5, 1e-12);
  double previous = 1.0;
  for (double w = 0.0; w < 0.06; w += 0.001) {
    const double weight = OctaveWeight(10.0, w);
    EXPECT_LE(weight, previous);
    previous = weight;
  }
}

TEST(TextureTest, TexturesAreAPureFunctionOfSeedAndPoint) {
  for (SurfaceTexture kind : kKinds) {
    const Eigen::Vector3f a = TextureModulation(kind, {12.345, -4.567}, 0.01, 42);
    EXPECT_EQ(a, TextureModulation(kind, {12.345, -4.567}, 0.01, 42));
    EXPECT_NE(a, TextureModulation(kind, {12.345, -4.567}, 0.01, 43));
    EXPECT_TRUE(a.allFinite());
    EXPECT_GE(a.minCoeff(), 0.0f);
  }
  EXPECT_EQ(TextureModulation(SurfaceTexture::kNone, {1, 2}, 0.0, 1), Eigen::Vector3f::Ones());
  TextureOptions off;
  off.strength = 0.0;
  EXPECT_EQ(TextureModulation(SurfaceTexture::kAsphalt, {1, 2}, 0.0, 1, off),
            Eigen::Vector3f::Ones());
}

// The far surface keeps the material's colour: the texture's mean over a 60 m square is 1 in
// each channel, from a millimetre footprint (every detail resolved) to 5 m (none).
TEST(TextureTest, MeanIsTheBaseColourAtEveryFootprint) {
  for (SurfaceTexture kind : kKinds) {
    for (double footprint : {0.001, 0.02, 0.2, 1.0, 5.0}) {
      SCOPED_TRACE(static_cast<int>(kind));
      SCOPED_TRACE(footprint);
      Eigen::Vector3d sum = Eigen::Vector3d::Zero();
      constexpr int kN = 200;
      for (int i = 0; i < kN; ++i) {
        for (int j = 0; j < kN; ++j) {
          // An irrational spacing, so the samples do not alias with any lattice.
          const Eigen::Vector2d p(0.3017 * i - 30.0, 0.2987 * j - 30.0);
          sum += TextureModulation(kind, p, footprint, 11).cast<double>();
        }
      }
      const Eigen::Vector3d mean = sum / (kN * kN);
      EXPECT_NEAR(mean.x(), 1.0, 0.03);
      EXPECT_NEAR(mean.y(), 1.0, 0.03);
      EXPECT_NEAR(mean.z(), 1.0, 0.03);
    }
  }
}

// A camera's pixels sample the surface once each, spaced a footprint apart; the next frame's
// pixels land a fraction of a footprint further. Unfiltered, the fine details alias and each
// pixel's value jumps between the frames (shimmer); filtered at the footprint, it changes by
// little. Footprints of 5 cm (a pixel on the road near 70 m looking down at it) to 2 m (the road
// at 120 m at a grazing angle).
TEST(TextureTest, FilteredTexturesDoNotShimmerUnderSubPixelMotion) {
  for (SurfaceTexture kind : kKinds) {
    for (double footprint : {0.05, 0.3, 2.0}) {
      SCOPED_TRACE(static_cast<int>(kind));
      SCOPED_TRACE(footprint);
      double filtered = 0.0, unfiltered = 0.0;
      constexpr int kPixels = 4000;
      for (int i = 0; i < kPixels; ++i) {
        const Eigen::Vector2d now(3.1 + footprint * i, 0.37 * footprint * (i % 97));
        const Eigen::Vector2d next = now + Eigen::Vector2d(0.37 * footprint, 0.0);
        const double f = Luma(TextureModulation(kind, next, footprint, 5)) -
                         Luma(TextureModulation(kind, now, footprint, 5));
        const double u = Luma(TextureModulation(kind, next, 0.0, 5)) -
                         Luma(TextureModulation(kind, now, 0.0, 5));
        filtered += f * f;
        unfiltered += u * u;
      }
      filtered = std::sqrt(filtered / kPixels);
      unfiltered = std::sqrt(unfiltered / kPixels);
      // The frame-to-frame change of a pixel: under 3 % of the surface's brightness, and, where
      // the unfiltered texture shimmers (details finer than the footprint: always on asphalt and
      // gravel), under a third of its change.
      EXPECT_LT(filtered, 0.03);
      if (kind == SurfaceTexture::kAsphalt || kind == SurfaceTexture::kGravel) {
        EXPECT_GT(unfiltered, 0.05);
      }
      if (unfiltered > 0.03) EXPECT_LT(filtered, unfiltered / 3.0);
    }
  }
}

// Up close the texture has structure (asphalt's aggregate and stones show).
TEST(TextureTest, CloseUpTexturesHaveContrast) {
  for (SurfaceTexture kind : kKinds) {
    SCOPED_TRACE(static_cast<int>(kind));
    double sum = 0.0, sum2 = 0.0;
    constexpr int kN = 20000;
    for (int i = 0; i < kN; ++i) {
      const double v = Luma(TextureModulation(kind, {0.0137 * i, 0.0071 * i}, 0.0005, 3));
      sum += v;
      sum2 += v * v;
    }
    const double sd = std::sqrt(sum2 / kN - (sum / kN) * (sum / kN));
    EXPECT_GT(sd, 0.04);
    EXPECT_LT(sd, 0.5);
  }
}

TEST(TextureTest, RolesAndSurfaceCoordinates) {
  EXPECT_EQ(TextureOfRole("asphalt"), SurfaceTexture::kAsphalt);
  EXPECT_EQ(TextureOfRole("kerb"), SurfaceTexture::kPaint);
  EXPECT_EQ(TextureOfRole("wall"), SurfaceTexture::kConcrete);
  EXPECT_EQ(TextureOfRole("ground"), SurfaceTexture::kGrass);
  EXPECT_EQ(TextureOfRole("lamp"), SurfaceTexture::kNone);
  const Eigen::Vector3d p(1.0, 2.0, 3.0);
  EXPECT_EQ(SurfaceUv(p, {0, 0, 1}), Eigen::Vector2d(1.0, 2.0));
  EXPECT_EQ(SurfaceUv(p, {1, 0, 0}), Eigen::Vector2d(2.0, 3.0));
  EXPECT_EQ(SurfaceUv(p, {0, -1, 0}), Eigen::Vector2d(1.0, 3.0));
}

TEST(TextureTest, CheckNamesTheField) {
  TextureOptions o;
  o.wear = 1.5;
  try {
    o.Check();
    FAIL();
  } catch (const OptionError& e) {
    EXPECT_NE(std::string(e.what()).find("texture.wear"), std::string::npos);
  }
  o = {};
  o.strength = -1.0;
  EXPECT_THROW(o.Check(), OptionError);
  TextureOptions{}.Check();
}

}  // namespace
}  // namespace sparksim
