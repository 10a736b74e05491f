#include "sparksim/render/sky_light.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace sparksim {
namespace {

constexpr float kPi = std::numbers::pi_v<float>;
constexpr int kSkyMapSize = 256;
constexpr int kPrefilterSamples = 256;
constexpr int kShTheta = 64, kShPhi = 128;

float Luminance(const Eigen::Vector3f& c) {
  return 0.2126f * c.x() + 0.7152f * c.y() + 0.0722f * c.z();
}

// The real spherical harmonics of order <= 2 at unit d (l, m in the order 00, 1-1, 10, 11,
// 2-2, 2-1, 20, 21, 22).
std::array<float, 9> ShBasis(const Eigen::Vector3f& d) {
  const float x = d.x(), y = d.y(), z = d.z();
  return {0.282095f,
          0.488603f * y,
          0.488603f * z,
          0.488603f * x,
          1.092548f * x * y,
          1.092548f * y * z,
          0.315392f * (3.0f * z * z - 1.0f),
          1.092548f * x * z,
          0.546274f * (x * x - y * y)};
}

// The i-th of n points of the Hammersley set in [0, 1)^2.
Eigen::Vector2f Hammersley(std::uint32_t i, std::uint32_t n) {
  std::uint32_t bits = i;
  bits = (bits << 16u) | (bits >> 16u);
  bits = ((bits & 0x55555555u) << 1u) | ((bits & 0xAAAAAAAAu) >> 1u);
  bits = ((bits & 0x33333333u) << 2u) | ((bits & 0xCCCCCCCCu) >> 2u);
  bits = ((bits & 0x0F0F0F0Fu) << 4u) | ((bits & 0xF0F0F0F0u) >> 4u);
  bits = ((bits & 0x00FF00FFu) << 8u) | ((bits & 0xFF00FF00u) >> 8u);
  return {(i + 0.5f) / n, static_cast<float>(bits) * 2.3283064365386963e-10f};
}

}  // namespace

Eigen::Vector3f OctahedralMap::Direction(int i, int j) const {
  float px = 2.0f * (i + 0.5f) / size_ - 1.0f;
  float py = 2.0f * (j + 0.5f) / size_ - 1.0f;
  const float z = 1.0f - std::abs(px) - std::abs(py);
  if (z < 0.0f) {
    const float qx = (1.0f - std::abs(py)) * (px >= 0.0f ? 1.0f : -1.0f);
    const float qy = (1.0f - std::abs(px)) * (py >= 0.0f ? 1.0f : -1.0f);
    px = qx;
    py = qy;
  }
  return Eigen::Vector3f(px, py, z).normalized();
}

void OctahedralMap::Set(int i, int j, const Eigen::Vector3f& rgb) {
  float* t = &rgb_[3 * (static_cast<std::size_t>(j) * size_ + i)];
  t[0] = rgb.x();
  t[1] = rgb.y();
  t[2] = rgb.z();
}

Eigen::Vector3f OctahedralMap::Lookup(const Eigen::Vector3f& d) const {
  const float inv = 1.0f / (std::abs(d.x()) + std::abs(d.y()) + std::abs(d.z()));
  float px = d.x() * inv, py = d.y() * inv;
  if (d.z() < 0.0f) {
    const float qx = (1.0f - std::abs(py)) * (px >= 0.0f ? 1.0f : -1.0f);
    const float qy = (1.0f - std::abs(px)) * (py >= 0.0f ? 1.0f : -1.0f);
    px = qx;
    py = qy;
  }
  const float x = std::clamp((0.5f * px + 0.5f) * size_ - 0.5f, 0.0f, size_ - 1.0f);
  const float y = std::clamp((0.5f * py + 0.5f) * size_ - 0.5f, 0.0f, size_ - 1.0f);
  const int i = std::min(static_cast<int>(x), size_ - 2);
  const int j = std::min(static_cast<int>(y), size_ - 2);
  const float fx = x - i, fy = y - j;
  const float* a = &rgb_[3 * (static_cast<std::size_t>(j) * size_ + i)];
  const float* b = a + 3 * size_;
  Eigen::Vector3f out;
  for (int c = 0; c < 3; ++c) {
    out[c] = (a[c] * (1.0f - fx) + a[c + 3] * fx) * (1.0f - fy) +
             (b[c] * (1.0f - fx) + b[c + 3] * fx) * fy;
  }
  return out;
}

SkyLight::SkyLight(const Lighting& lighting) : lighting_(lighting) {
  lighting.Check();
  lighting_.sky_light.reset();
  sun_direction_ = lighting.sun_direction;
  sun_irradiance_ = kPi * lighting.sun_radiance;
  haze_color_ = lighting.sky_horizon;
  ground_ = lighting.ground_below_horizon;
  cos_sun_radius_ = std::cos(lighting.sun_angular_radius);
  if (lighting.sky_model == SkyModel::kPreetham) {
    SkyOptions o;
    o.turbidity = lighting.turbidity;
    // A daylight model: a sun below the horizon lights the sky as one on it.
    Eigen::Vector3f sun = sun_direction_;
    sun.z() = std::max(sun.z(), 0.0f);
    if (sun.head<2>().norm() < 1e-6f && sun.z() == 0.0f) sun = Eigen::Vector3f::UnitZ();
    o.sun_direction = sun.normalized();
    const PreethamSky unit(o);
    const float y_sun = Luminance(unit.SunIrradiance());
    preetham_scale_ = y_sun > 0.0f ? Luminance(sun_irradiance_) / y_sun : 0.0f;
    o.radiance_scale = std::max(preetham_scale_, 1e-30f);
    preetham_.emplace(o);
    if (preetham_scale_ == 0.0f) preetham_.reset();  // no sun: a black sky
    sky_map_ = OctahedralMap(kSkyMapSize);
    tbb::parallel_for(0, kSkyMapSize, [&](int j) {
      for (int i = 0; i < kSkyMapSize; ++i) sky_map_.Set(i, j, SkyAbove(sky_map_.Direction(i, j)));
    });
  }

  // The spherical harmonics of L_env, by the exact solid angle of each latitude band's cells.
  std::array<Eigen::Vector3d, 9> sh;
  for (auto& c : sh) c.setZero();
  for (int a = 0; a < kShTheta; ++a) {
    const double t0 = std::numbers::pi * a / kShTheta, t1 = std::numbers::pi * (a + 1) / kShTheta;
    const double solid = (std::cos(t0) - std::cos(t1)) * 2.0 * std::numbers::pi / kShPhi;
    const double theta = 0.5 * (t0 + t1);
    for (int b = 0; b < kShPhi; ++b) {
      const double phi = 2.0 * std::numbers::pi * (b + 0.5) / kShPhi;
      const Eigen::Vector3f d(static_cast<float>(std::sin(theta) * std::cos(phi)),
                              static_cast<float>(std::sin(theta) * std::sin(phi)),
                              static_cast<float>(std::cos(theta)));
      const Eigen::Vector3d l = Radiance(d).cast<double>();
      const std::array<float, 9> y = ShBasis(d);
      for (int k = 0; k < 9; ++k) sh[k] += l * (y[k] * solid);
    }
  }
  const float band[9] = {1.0f,  2.0f / 3.0f, 2.0f / 3.0f, 2.0f / 3.0f, 0.25f,
                         0.25f, 0.25f,       0.25f,       0.25f};  // A_l / pi
  for (int k = 0; k < 9; ++k) irradiance_sh_[k] = sh[k].cast<float>() * band[k];

  // The pre-filtered levels.
  std::vector<Eigen::Vector2f> points(kPrefilterSamples);
  for (int k = 0; k < kPrefilterSamples; ++k) points[k] = Hammersley(k, kPrefilterSamples);
  for (int level = 1; level < kLevels; ++level) {
    const float roughness = static_cast<float>(level) / (kLevels - 1);
    const float alpha = std::max(roughness * roughness, 1e-3f);
    const float a2 = alpha * alpha;
    OctahedralMap& map = prefiltered_[level];
    map = OctahedralMap(level <= 2 ? 64 : 32);
    const int size = map.size();
    tbb::parallel_for(0, size, [&](int j) {
      for (int i = 0; i < size; ++i) {
        const Eigen::Vector3f r = map.Direction(i, j);
        const Eigen::Vector3f t =
            (std::abs(r.z()) < 0.999f ? Eigen::Vector3f::UnitZ() : Eigen::Vector3f::UnitX())
                .cross(r)
                .normalized();
        const Eigen::Vector3f s = r.cross(t);
        Eigen::Vector3d sum = Eigen::Vector3d::Zero();
        double weight = 0.0;
        for (const Eigen::Vector2f& u : points) {
          const float cos_h = std::sqrt((1.0f - u.x()) / (1.0f + (a2 - 1.0f) * u.x()));
          const float sin_h = std::sqrt(std::max(0.0f, 1.0f - cos_h * cos_h));
          const float phi = 2.0f * kPi * u.y();
          const Eigen::Vector3f h =
              (sin_h * std::cos(phi)) * t + (sin_h * std::sin(phi)) * s + cos_h * r;
          const Eigen::Vector3f l = (2.0f * r.dot(h)) * h - r;
          const float rl = r.dot(l);
          if (rl <= 0.0f) continue;
          const Eigen::Vector3f le = l.z() < 0.0f ? ground_ : SkyMap(l);
          sum += le.cast<double>() * rl;
          weight += rl;
        }
        map.Set(i, j, weight > 0.0 ? Eigen::Vector3f((sum / weight).cast<float>()) : ground_);
      }
    });
  }
}

Eigen::Vector3f SkyLight::SkyAbove(const Eigen::Vector3f& d) const {
  if (lighting_.sky_model == SkyModel::kPreetham) {
    return preetham_ ? preetham_->SkyRadiance(d) : Eigen::Vector3f::Zero();
  }
  const float w = std::sqrt(std::max(d.z(), 0.0f));
  const float g1 = std::max(d.dot(sun_direction_), 0.0f), g2 = g1 * g1, g4 = g2 * g2, g8 = g4 * g4,
              g16 = g8 * g8, glow = g16 * g16;
  return lighting_.sky_horizon * (1.0f - w) + lighting_.sky_zenith * w +
         lighting_.sun_radiance * (0.08f * glow);
}

Eigen::Vector3f SkyLight::SkyMap(const Eigen::Vector3f& d) const {
  return lighting_.sky_model == SkyModel::kPreetham ? sky_map_.Lookup(d) : SkyAbove(d);
}

Eigen::Vector3f SkyLight::Radiance(const Eigen::Vector3f& d) const {
  return d.z() < 0.0f ? ground_ : SkyAbove(d);
}

Eigen::Vector3f SkyLight::Background(const Eigen::Vector3f& d) const {
  if (d.z() < 0.0f) return ground_;
  const Eigen::Vector3f sky = SkyMap(d);
  const float disc = d.dot(sun_direction_) > cos_sun_radius_ ? 20.0f : 0.0f;
  return sky + lighting_.sun_radiance * disc;
}

Eigen::Vector3f SkyLight::IrradianceOverPi(const Eigen::Vector3f& n) const {
  const std::array<float, 9> y = ShBasis(n);
  Eigen::Vector3f e = Eigen::Vector3f::Zero();
  for (int k = 0; k < 9; ++k) e += irradiance_sh_[k] * y[k];
  return e.cwiseMax(0.0f);
}

Eigen::Vector3f SkyLight::Prefiltered(const Eigen::Vector3f& r, float roughness) const {
  const float x = std::clamp(roughness, 0.0f, 1.0f) * (kLevels - 1);
  const int k = std::min(static_cast<int>(x), kLevels - 2);
  const float f = x - k;
  const Eigen::Vector3f a =
      k == 0 ? (r.z() < 0.0f ? ground_ : SkyMap(r)) : prefiltered_[k].Lookup(r);
  return a * (1.0f - f) + prefiltered_[k + 1].Lookup(r) * f;
}

std::shared_ptr<const SkyLight> BuildSkyLight(const Lighting& lighting) {
  return std::make_shared<const SkyLight>(lighting);
}

}  // namespace sparksim
