#include "sparksim/shading/sky.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>

#include "sparksim/geometry/option_error.h"

namespace sparksim {
namespace {

constexpr float kPi = std::numbers::pi_v<float>;

// The extraterrestrial sun: a black body of this temperature, K, whose illuminance at normal
// incidence outside the atmosphere is kSolarIlluminance, lux (the solar luminous constant,
// ~128 klx).
constexpr double kSunTemperature = 5778.0;
constexpr double kSolarIlluminance = 128000.0;

// One lobe of Wyman et al.'s fit: a Gaussian with a different width on either side of mu.
double Lobe(double lambda, double mu, double sigma_below, double sigma_above) {
  const double t = (lambda - mu) / (lambda < mu ? sigma_below : sigma_above);
  return std::exp(-0.5 * t * t);
}

// Planck's law up to a constant, lambda in nm.
double BlackBody(double lambda_nm, double temperature) {
  constexpr double kC2 = 1.438777e7;  // h c / k, nm K
  return std::pow(lambda_nm, -5.0) / std::expm1(kC2 / (lambda_nm * temperature));
}

Eigen::Vector3f XyzToLinearSrgb(const Eigen::Vector3d& xyz) {
  Eigen::Matrix3d m;
  m << 3.2404542, -1.5371385, -0.4985314,  //
      -0.9692660, 1.8760108, 0.0415560,    //
      0.0556434, -0.2040259, 1.0572252;
  return (m * xyz).cwiseMax(0.0).cast<float>();
}

PerezCoefficients Linear(float t, const std::array<float, 10>& k) {
  return {k[0] * t + k[1], k[2] * t + k[3], k[4] * t + k[5], k[6] * t + k[7], k[8] * t + k[9]};
}

}  // namespace

void SkyOptions::Check() const {
  if (!(std::isfinite(turbidity) && turbidity >= 2.0f && turbidity <= 10.0f)) {
    throw OptionError("turbidity", "must be within [2, 10], got " + std::to_string(turbidity));
  }
  const float norm = sun_direction.norm();
  if (!(std::isfinite(norm) && norm > 0.0f)) {
    throw OptionError("sun_direction", "must be a finite non-zero vector");
  }
  if (sun_direction.z() < 0.0f) {
    throw OptionError("sun_direction", "must be above the horizon (z >= 0), got elevation " +
                                           std::to_string(std::asin(sun_direction.z() / norm) *
                                                          180.0 / std::numbers::pi) +
                                           " deg");
  }
  if (!(std::isfinite(radiance_scale) && radiance_scale > 0.0f)) {
    throw OptionError("radiance_scale", "must be > 0, got " + std::to_string(radiance_scale));
  }
}

std::array<PerezCoefficients, 3> PreethamCoefficients(float t) {
  return {Linear(t, {0.1787f, -1.4630f, -0.3554f, 0.4275f, -0.0227f, 5.3251f, 0.1206f, -2.5771f,
                     -0.0670f, 0.3703f}),
          Linear(t, {-0.0193f, -0.2592f, -0.0665f, 0.0008f, -0.0004f, 0.2125f, -0.0641f, -0.8989f,
                     -0.0033f, 0.0452f}),
          Linear(t, {-0.0167f, -0.2608f, -0.0950f, 0.0092f, -0.0079f, 0.2102f, -0.0441f, -1.6537f,
                     -0.0109f, 0.0529f})};
}

float Perez(const PerezCoefficients& k, float theta, float gamma) {
  const float cos_theta = std::max(std::cos(theta), 1e-4f);
  const float cos_gamma = std::cos(gamma);
  return (1.0f + k.a * std::exp(k.b / cos_theta)) *
         (1.0f + k.c * std::exp(k.d * gamma) + k.e * cos_gamma * cos_gamma);
}

float PreethamZenithLuminance(float t, float theta_s) {
  const float chi = (4.0f / 9.0f - t / 120.0f) * (kPi - 2.0f * theta_s);
  return (4.0453f * t - 4.9710f) * std::tan(chi) - 0.2155f * t + 2.4192f;
}

Eigen::Vector2f PreethamZenithChromaticity(float t, float theta_s) {
  const Eigen::Vector3f turbidity(t * t, t, 1.0f);
  const Eigen::Vector4f theta(theta_s * theta_s * theta_s, theta_s * theta_s, theta_s, 1.0f);
  Eigen::Matrix<float, 3, 4> mx, my;
  mx << 0.00166f, -0.00375f, 0.00209f, 0.0f,     //
      -0.02903f, 0.06377f, -0.03202f, 0.00394f,  //
      0.11693f, -0.21196f, 0.06052f, 0.25886f;
  my << 0.00275f, -0.00610f, 0.00317f, 0.0f,     //
      -0.04214f, 0.08970f, -0.04153f, 0.00516f,  //
      0.15346f, -0.26756f, 0.06670f, 0.26688f;
  return {turbidity.dot(mx * theta), turbidity.dot(my * theta)};
}

Eigen::Vector3f CieColourMatching(float wavelength_nm) {
  const double l = wavelength_nm;
  return Eigen::Vector3d(1.056 * Lobe(l, 599.8, 37.9, 31.0) + 0.362 * Lobe(l, 442.0, 16.0, 26.7) -
                             0.065 * Lobe(l, 501.1, 20.4, 26.2),
                         0.821 * Lobe(l, 568.8, 46.9, 40.5) + 0.286 * Lobe(l, 530.9, 16.3, 31.1),
                         1.217 * Lobe(l, 437.0, 11.8, 36.0) + 0.681 * Lobe(l, 459.0, 26.0, 13.8))
      .cast<float>();
}

Eigen::Vector3f XyYToLinearSrgb(float x, float y, float luminance) {
  if (!(y > 0.0f)) return Eigen::Vector3f::Zero();
  const double big_y = luminance;
  return XyzToLinearSrgb(Eigen::Vector3d(x * big_y / y, big_y, (1.0 - x - y) * big_y / y));
}

float RelativeOpticalMass(float theta_s) {
  const double deg = theta_s * 180.0 / std::numbers::pi;
  return static_cast<float>(1.0 / (std::cos(theta_s) + 0.15 * std::pow(93.885 - deg, -1.253)));
}

float SunTransmittance(float wavelength_nm, float turbidity, float theta_s) {
  const double m = RelativeOpticalMass(theta_s);
  const double l = wavelength_nm * 1e-3;  // micrometres
  const double rayleigh = 0.008735 * std::pow(l, -4.08);
  const double beta = 0.04608 * turbidity - 0.04586;
  const double aerosol = beta * std::pow(l, -1.3);
  const double t = (wavelength_nm - 595.0) / 55.0;
  const double ozone = 0.12 * std::exp(-0.5 * t * t) * 0.35;  // k_o l, l = 0.35 cm
  return static_cast<float>(std::exp(-(rayleigh + aerosol + ozone) * m));
}

PreethamSky::PreethamSky(const SkyOptions& options) : options_(options) {
  options_.Check();
  sun_ = options_.sun_direction.normalized();
  theta_s_ = std::acos(std::clamp(sun_.z(), -1.0f, 1.0f));
  const float t = options_.turbidity;
  k_ = PreethamCoefficients(t);
  const Eigen::Vector2f xy = PreethamZenithChromaticity(t, theta_s_);
  zenith_ = Eigen::Vector3f(PreethamZenithLuminance(t, theta_s_), xy.x(), xy.y());
  for (int c = 0; c < 3; ++c) norm_[c] = 1.0f / Perez(k_[c], 0.0f, theta_s_);

  // The sun: the black body's luminance outside the atmosphere is the solar illuminance over
  // the disc's solid angle; the transmitted spectrum keeps its ratio to the black body's Y.
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();
  double y0 = 0.0;
  for (int l = 380; l <= 780; l += 5) {
    const double b = BlackBody(l, kSunTemperature);
    const Eigen::Vector3d cmf = CieColourMatching(static_cast<float>(l)).cast<double>();
    xyz += b * SunTransmittance(static_cast<float>(l), t, theta_s_) * cmf;
    y0 += b * cmf.y();
  }
  const double luminance_kcd = kSolarIlluminance / kSunSolidAngle * 1e-3;
  sun_radiance_ = XyzToLinearSrgb(xyz * (luminance_kcd * options_.radiance_scale / y0));
}

Eigen::Vector3f PreethamSky::SkyXyY(const Eigen::Vector3f& direction) const {
  const Eigen::Vector3f d = direction.normalized();
  const float theta = std::acos(std::clamp(d.z(), 0.0f, 1.0f));
  const float gamma = std::acos(std::clamp(d.dot(sun_), -1.0f, 1.0f));
  Eigen::Vector3f v;  // Y, x, y
  for (int c = 0; c < 3; ++c) v[c] = zenith_[c] * Perez(k_[c], theta, gamma) * norm_[c];
  return {v[1], v[2], v[0]};
}

Eigen::Vector3f PreethamSky::SkyRadiance(const Eigen::Vector3f& direction) const {
  const Eigen::Vector3f xy_y = SkyXyY(direction);
  return XyYToLinearSrgb(xy_y.x(), xy_y.y(), xy_y.z()) * options_.radiance_scale;
}

}  // namespace sparksim
