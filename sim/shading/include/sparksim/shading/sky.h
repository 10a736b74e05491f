// An analytic daylight sky and the sun seen through it: A. J. Preetham, P. Shirley, B. Smits,
// "A Practical Analytic Model for Daylight", SIGGRAPH 1999 (docs/shading.md). Directions are
// in the world frame with +z the zenith (the renderer's), pointing away from the viewer.
//
// Sky. Each of the luminance Y and the chromaticities x, y follows the Perez et al. (1993)
// all-weather distribution, normalised at the zenith:
//
//   Y(theta, gamma) = Y_z F(theta, gamma) / F(0, theta_s)     (x and y alike)
//   F(theta, gamma) = (1 + A exp(B / cos theta)) (1 + C exp(D gamma) + E cos^2 gamma)
//
// theta the view direction's zenith angle, gamma its angle to the sun, theta_s the sun's zenith
// angle. The coefficients are linear in the turbidity T (the paper's appendix A.2), each
// given here as (slope, intercept): A_Y = 0.1787 T - 1.4630 and so on:
//
//          A                 B                 C                 D                 E
//   Y   0.1787 -1.4630   -0.3554  0.4275   -0.0227  5.3251    0.1206 -2.5771   -0.0670  0.3703
//   x  -0.0193 -0.2592   -0.0665  0.0008   -0.0004  0.2125   -0.0641 -0.8989   -0.0033  0.0452
//   y  -0.0167 -0.2608   -0.0950  0.0092   -0.0079  0.2102   -0.0441 -1.6537   -0.0109  0.0529
//
// The zenith values (theta_s in radians):
//   chi = (4/9 - T/120) (pi - 2 theta_s)
//   Y_z = (4.0453 T - 4.9710) tan(chi) - 0.2155 T + 2.4192        [kcd/m^2]
//   x_z = [T^2 T 1] M_x [theta_s^3 theta_s^2 theta_s 1]^T,  y_z likewise with M_y, where
//   M_x = [ 0.00166 -0.00375  0.00209 0       ]   M_y = [ 0.00275 -0.00610  0.00317 0       ]
//         [-0.02903  0.06377 -0.03202 0.00394 ]         [-0.04214  0.08970 -0.04153 0.00516 ]
//         [ 0.11693 -0.21196  0.06052 0.25886 ]         [ 0.15346 -0.26756  0.06670 0.26688 ]
//
// xyY -> XYZ (X = x Y / y, Z = (1 - x - y) Y / y) -> linear sRGB (Rec. 709 primaries, D65
// white, IEC 61966-2-1's matrix); out-of-gamut negative channels are clipped to 0. Directions
// below the horizon get the horizon's radiance (theta = 90 deg): the ground is the scene's.
//
// Sun. The extraterrestrial sun, taken as a 5778 K black body of illuminance 128 klx at
// normal incidence outside the atmosphere (a 0.2666 deg disc), is attenuated along the
// relative optical mass m (Kasten's formula, as the paper) by the paper's appendix A.1
// transmittances, lambda in micrometres:
//   m = 1 / (cos theta_s + 0.15 (93.885 - theta_s[deg])^-1.253)
//   Rayleigh   tau_R = exp(-0.008735 lambda^-4.08 m)
//   aerosol    tau_a = exp(-beta lambda^-alpha m), alpha = 1.3, beta = 0.04608 T - 0.04586
//              (Angstrom's formula)
//   ozone      tau_o = exp(-k_o(lambda) l m), l = 0.35 cm, k_o approximated by a Gaussian
//              fitted to the Chappuis band (0.12 / cm at 595 nm, sigma 55 nm)
// Water vapour and the mixed gases are left out (a simplification: their visible bands at
// 690, 720 and 760 nm sit where the colour-matching functions are small). The transmitted
// spectrum is integrated against the CIE 1931 colour-matching functions (the multi-lobe
// Gaussian fit of Wyman, Sloan and Shirley 2013), 380..780 nm in 5 nm steps, to XYZ, then to
// linear sRGB as the sky.
//
// Units: every radiance is luminance in kcd/m^2 (the unit of Y_z) times SkyOptions::
// radiance_scale, so sky and sun are in the same units.
#pragma once

#include <array>

#include <Eigen/Core>

namespace sparksim {

struct SkyOptions {
  // Atmospheric turbidity, 2..10 (the paper's range): 2 a very clear sky, 3 clear, 6 light
  // haze, 10 hazy.
  float turbidity = 3.0f;
  // Towards the sun, +z the zenith; any length > 0; elevation 0..90 deg (not below the
  // horizon: the model is a daylight model).
  Eigen::Vector3f sun_direction = Eigen::Vector3f(0.3f, 0.2f, 0.93f).normalized();
  // Multiplies every radiance (sky and sun); 1: luminance in kcd/m^2. > 0.
  float radiance_scale = 1.0f;

  // OptionError (std::invalid_argument) naming the field, e.g. "turbidity".
  void Check() const;
};

// The Perez distribution's coefficients.
struct PerezCoefficients {
  float a = 0.0f, b = 0.0f, c = 0.0f, d = 0.0f, e = 0.0f;
};
// The paper's coefficients at turbidity T: for Y, x and y, in that order.
std::array<PerezCoefficients, 3> PreethamCoefficients(float turbidity);
// F(theta, gamma), angles in radians; cos theta is clamped to >= 1e-4 (the horizon's limit).
float Perez(const PerezCoefficients& k, float theta, float gamma);
// The zenith's luminance Y_z (kcd/m^2) and chromaticity (x_z, y_z) at turbidity T and sun
// zenith angle theta_s (rad).
float PreethamZenithLuminance(float turbidity, float theta_s);
Eigen::Vector2f PreethamZenithChromaticity(float turbidity, float theta_s);
// The CIE 1931 2-degree colour-matching functions (x-bar, y-bar, z-bar) at wavelength_nm, by
// Wyman, Sloan and Shirley's multi-lobe fit ("Simple Analytic Approximations to the CIE XYZ
// Color Matching Functions", JCGT 2013).
Eigen::Vector3f CieColourMatching(float wavelength_nm);
// CIE xyY -> linear sRGB (Rec. 709, D65), negative channels clipped to 0.
Eigen::Vector3f XyYToLinearSrgb(float x, float y, float luminance);
// The relative optical mass along the sun's zenith angle theta_s (rad), and the direct
// sunlight's spectral transmittance at wavelength_nm (Rayleigh, aerosol, ozone).
float RelativeOpticalMass(float theta_s);
float SunTransmittance(float wavelength_nm, float turbidity, float theta_s);
// The sun's solid angle, sr (an angular radius of 0.2666 deg).
inline constexpr float kSunSolidAngle = 6.8018e-5f;

// The sky of one SkyOptions, its coefficients precomputed; immutable, shared across threads.
class PreethamSky {
 public:
  // Checks the options.
  explicit PreethamSky(const SkyOptions& options);

  const SkyOptions& options() const { return options_; }
  const Eigen::Vector3f& sun_direction() const { return sun_; }  // unit
  float sun_zenith_angle() const { return theta_s_; }            // rad

  // The sky's radiance towards `direction` (any length > 0), linear sRGB; without the sun's
  // disc.
  Eigen::Vector3f SkyRadiance(const Eigen::Vector3f& direction) const;
  // The same as CIE (x, y, Y), Y in kcd/m^2 before radiance_scale.
  Eigen::Vector3f SkyXyY(const Eigen::Vector3f& direction) const;
  // The radiance of the sun's disc (uniform over kSunSolidAngle), linear sRGB.
  Eigen::Vector3f SunRadiance() const { return sun_radiance_; }
  // The sun's irradiance on a surface facing it, SunRadiance() * kSunSolidAngle.
  Eigen::Vector3f SunIrradiance() const { return sun_radiance_ * kSunSolidAngle; }

 private:
  SkyOptions options_;
  Eigen::Vector3f sun_;
  float theta_s_;
  std::array<PerezCoefficients, 3> k_;
  Eigen::Vector3f zenith_;  // (Y_z, x_z, y_z)
  Eigen::Vector3f norm_;    // 1 / F(0, theta_s) for Y, x, y
  Eigen::Vector3f sun_radiance_;
};

}  // namespace sparksim
