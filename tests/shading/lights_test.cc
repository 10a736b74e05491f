// Many lights: spot lights and the light hierarchy's sampler, on the night case it is for (a
// straight lit by floodlights on poles along both sides).
#include "sparksim/shading/lights.h"

#include <cmath>
#include <stdexcept>
#include <vector>

#include <random>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "sparksim/geometry/random.h"

namespace sparksim {
namespace {

float Luminance(const Eigen::Vector3f& c) {
  return 0.2126f * c.x() + 0.7152f * c.y() + 0.0722f * c.z();
}

// 30 poles every 25 m on each side of a 750 m straight along x, 18 m tall, each with two
// floodlights aimed down at the track 10 and 30 m ahead: 120 lights, a few pointing away
// (service lights aimed off the track).
std::vector<SpotLight> Floodlights() {
  std::vector<SpotLight> lights;
  for (int i = 0; i < 30; ++i) {
    for (double side : {-1.0, 1.0}) {
      for (double ahead : {10.0, 30.0}) {
        SpotLight l;
        l.position =
            Eigen::Vector3f(static_cast<float>(25.0 * i), static_cast<float>(14.0 * side), 18.0f);
        const Eigen::Vector3f target(static_cast<float>(25.0 * i + ahead),
                                     static_cast<float>(-2.0 * side), 0.0f);
        l.axis = (i % 7 == 3 ? Eigen::Vector3f(0, static_cast<float>(side), 0.3f)
                             : Eigen::Vector3f(target - l.position))
                     .normalized();
        l.cos_inner = std::cos(0.35f);
        l.cos_outer = std::cos(0.6f);
        l.intensity = Eigen::Vector3f(9e4f, 8.5e4f, 7.5e4f) * (1.0f + 0.1f * (i % 3));
        lights.push_back(l);
      }
    }
  }
  return lights;
}

TEST(SpotLightTest, IrradianceIsIntensityOverDistanceSquaredTimesTheCosine) {
  SpotLight l;
  l.position = Eigen::Vector3f(0, 0, 10);
  l.axis = Eigen::Vector3f(0, 0, -1);
  l.cos_inner = 0.9f;
  l.cos_outer = 0.8f;
  l.intensity = Eigen::Vector3f(100, 100, 100);
  const Eigen::Vector3f up(0, 0, 1);
  EXPECT_NEAR(l.IrradianceAt({0, 0, 0}, up).x(), 1.0f, 1e-6f);  // 100 / 10^2
  // 3 m off the axis: inside the inner cone (cos 0.958), 109 m^2 away, at cos 0.958.
  const float c = 10.0f / std::sqrt(109.0f);
  EXPECT_NEAR(l.IrradianceAt({3, 0, 0}, up).x(), 100.0f * c / 109.0f, 1e-5f);
  EXPECT_EQ(l.IrradianceAt({20, 0, 0}, up).x(), 0.0f);  // outside the outer cone
  EXPECT_EQ(l.IrradianceAt({0, 0, 0}, -up).x(), 0.0f);  // behind the surface
  EXPECT_NEAR(l.Power(), 100.0f * 2.0f * 3.14159265f * 0.2f, 1e-3f);
  l.cos_outer = 0.95f;
  EXPECT_THROW(l.Check(), std::invalid_argument);
}

// The probabilities of the lights at a shading point sum to at most 1 (the rest is the chance of
// a descent into a node whose bound was loose and whose lights all miss the point: a wasted
// sample, not a biased one); every light that lights the point can be picked and none that
// cannot; Sample reports Pdf's value; the hierarchy is shallow.
TEST(LightSamplerTest, PdfIsANormalisedDistributionThatSampleReports) {
  const LightSampler sampler(Floodlights());
  EXPECT_LE(sampler.depth(), 8);  // 120 lights: ceil(log2 120) + 1
  CounterRng rng(1, 0, "lights.test");
  for (int k = 0; k < 50; ++k) {
    const Eigen::Vector3f p(static_cast<float>(rng.Uniform(0, 725)),
                            static_cast<float>(rng.Uniform(-8, 8)), 0.0f);
    const Eigen::Vector3f n(0, 0, 1);
    double sum = 0.0;
    for (int l = 0; l < static_cast<int>(sampler.lights().size()); ++l) {
      const double pdf = sampler.Pdf(p, n, l);
      sum += pdf;
      // A light that cannot light the point is never picked.
      if (Luminance(sampler.lights()[static_cast<std::size_t>(l)].IrradianceAt(p, n)) == 0.0f) {
        EXPECT_EQ(pdf, 0.0) << l;
      } else {
        EXPECT_GT(pdf, 0.0) << l;
      }
    }
    EXPECT_LE(sum, 1.0 + 1e-9);
    EXPECT_GT(sum, 0.4);
    int picked = 0;
    for (int s = 0; s < 20; ++s) {
      const LightSampler::Pick pick = sampler.Sample(p, n, rng.Uniform());
      if (pick.light < 0) continue;
      ++picked;
      EXPECT_NEAR(pick.pdf, sampler.Pdf(p, n, pick.light), 1e-12 * pick.pdf);
    }
    EXPECT_GT(picked, 0);
  }
}

// One light a shading point, divided by its probability: the mean is the sum over all 120
// lights (unbiased), and its spread is far below picking a light uniformly.
TEST(LightSamplerTest, OneLightAPointEstimatesTheSumOverAllWithLowVariance) {
  const LightSampler sampler(Floodlights());
  const int num_lights = static_cast<int>(sampler.lights().size());
  CounterRng rng(2, 0, "lights.test");
  const Eigen::Vector3f n(0, 0, 1);
  for (const Eigen::Vector3f& p :
       {Eigen::Vector3f(100, 0, 0), Eigen::Vector3f(412.5f, -6, 0), Eigen::Vector3f(700, 5, 0)}) {
    SCOPED_TRACE(p.transpose());
    double exact = 0.0;
    for (const SpotLight& l : sampler.lights()) exact += Luminance(l.IrradianceAt(p, n));
    ASSERT_GT(exact, 0.0);
    constexpr int kSamples = 20000;
    double sum = 0.0, sum2 = 0.0, uniform_sum2 = 0.0;
    for (int s = 0; s < kSamples; ++s) {
      const LightSampler::Pick pick = sampler.Sample(p, n, rng.Uniform());
      const double e =
          pick.light < 0
              ? 0.0
              : Luminance(
                    sampler.lights()[static_cast<std::size_t>(pick.light)].IrradianceAt(p, n)) /
                    pick.pdf;
      sum += e;
      sum2 += e * e;
      const int u = static_cast<int>(rng.Below(static_cast<std::uint64_t>(num_lights)));
      const double eu =
          num_lights * Luminance(sampler.lights()[static_cast<std::size_t>(u)].IrradianceAt(p, n));
      uniform_sum2 += eu * eu;
    }
    const double mean = sum / kSamples;
    const double variance = sum2 / kSamples - mean * mean;
    const double uniform_variance = uniform_sum2 / kSamples - exact * exact;
    EXPECT_NEAR(mean, exact, 0.02 * exact);
    EXPECT_LT(variance, uniform_variance / 10.0);
  }
}

TEST(LightSamplerTest, APointNoLightReachesGetsNoPick) {
  const LightSampler sampler(Floodlights());
  // Far beyond the straight, facing down: nothing lights it.
  const Eigen::Vector3f p(5000, 0, 0), down(0, 0, -1);
  EXPECT_EQ(sampler.Sample(p, down, 0.3).light, -1);
  EXPECT_EQ(sampler.Pdf(p, down, 5), 0.0);
  const LightSampler none({});
  EXPECT_EQ(none.Sample(p, down, 0.3).light, -1);
}

// LightsReaching: for boxes over the straight (0.5 to 8 m, at the road and up to a car's
// height), every light whose beam reaches one of 200 random points of the box is in the list,
// and the list leaves most of the 120 lights out.
TEST(LightSamplerTest, LightsReachingARegionHoldEveryLightThatReachesIt) {
  const std::vector<SpotLight> lights = Floodlights();
  const LightSampler sampler(lights);
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<int> out;
  double listed = 0.0;
  int boxes = 0;
  for (int b = 0; b < 300; ++b) {
    const float size = 0.5f + 7.5f * u(rng);
    const Eigen::Vector3f lo(-50.0f + 850.0f * u(rng), -12.0f + 24.0f * u(rng), 1.2f * u(rng));
    const Eigen::AlignedBox3f box(lo, lo + Eigen::Vector3f(size, size, 0.2f * size));
    sampler.LightsReaching(box, out);
    const std::set<int> in(out.begin(), out.end());
    EXPECT_EQ(in.size(), out.size());  // no light twice
    for (int k = 0; k < 200; ++k) {
      const Eigen::Vector3f p =
          box.min() + box.sizes().cwiseProduct(Eigen::Vector3f(u(rng), u(rng), u(rng)));
      for (int j = 0; j < static_cast<int>(lights.size()); ++j) {
        // The beam reaches p (for a surface facing the light).
        const Eigen::Vector3f w = (p - lights[j].position).normalized();
        if (lights[j].IntensityToward(w).maxCoeff() > 0.0f) {
          EXPECT_TRUE(in.count(j)) << "box " << b << " light " << j;
        }
      }
    }
    listed += static_cast<double>(out.size());
    ++boxes;
  }
  // On average a box's list holds a few of the 120 lights, not all of them.
  EXPECT_LT(listed / boxes, 30.0);
  EXPECT_GT(listed / boxes, 1.0);
  RecordProperty("mean_listed", std::to_string(listed / boxes));
  sampler.LightsReaching(
      Eigen::AlignedBox3f(Eigen::Vector3f(5000, 0, 0), Eigen::Vector3f(5001, 1, 1)), out);
  EXPECT_TRUE(out.empty());
}

}  // namespace
}  // namespace sparksim
