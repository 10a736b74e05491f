// The sky's light for the physically based shading model (Lighting::shading = kPbr),
// precomputed once per Lighting, deterministically (docs/shading.md):
//
//   L_env(w) = the sky's radiance towards w above the horizon (w.z >= 0): the gradient
//              hor (1 - sqrt(w.z)) + zen sqrt(w.z) + 0.08 sun_radiance max(0, w.l)^32 (the
//              flat model's sky), or Preetham's sky times s (SkyModel::kPreetham); the ground's
//              radiance Lighting::ground_below_horizon below it. The sun's disc is not part of
//              L_env: it is the direct term, of irradiance E_sun = pi sun_radiance.
//
// Preetham's units: its radiance (kcd/m^2) times s = Y(pi sun_radiance) / Y(E_sun,Preetham),
// Y the luminance, so that the sun's irradiance keeps the scene's intensity and sky and sun
// keep the model's ratio (LightingFromScene sets sun_radiance to the Preetham sun's colour
// at the scene's intensity).
//
// Diffuse: the irradiance E(n) = integral of L_env(w) max(0, n.w) dw from L_env's real
// spherical harmonics up to order 2 (Ramamoorthi and Hanrahan 2001, "An Efficient
// Representation for Irradiance Environment Maps"): E(n) = sum_lm A_l L_lm Y_lm(n), A_0 = pi,
// A_1 = 2 pi / 3, A_2 = pi / 4; L_lm projected by the exact solid angles of a 64 x 128
// latitude-longitude grid.
//
// Specular: L_env pre-filtered by GGX at roughness r (Karis 2013, "Real Shading in Unreal
// Engine 4", with n = v = the reflected direction):
//   P(R, r) = sum_k L_env(l_k) (R.l_k) / sum_k (R.l_k),  l_k = 2 (R.h_k) h_k - R,
// h_k GGX's normals about R (alpha = r^2) at the 256 points of a Hammersley set, for r = 0.2,
// 0.4, .., 1 on octahedral maps (64^2 texels up to 0.4, 32^2 above), r = 0 the sky itself
// (a 256^2 octahedral map of the sky, the ground by the direction's z); linear in r between.
// A uniform L_env gives P = L_env and E = pi L_env exactly.
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "sparksim/render/renderer.h"
#include "sparksim/shading/sky.h"

namespace sparksim {

// An RGB map of the sphere of directions in the octahedral parametrisation (+z the centre
// of the square, -z its corners), bilinear between texel centres.
class OctahedralMap {
 public:
  OctahedralMap() = default;
  explicit OctahedralMap(int size) : size_(size), rgb_(3 * size * size, 0.0f) {}

  int size() const { return size_; }
  // The unit direction at the centre of texel (i, j).
  Eigen::Vector3f Direction(int i, int j) const;
  void Set(int i, int j, const Eigen::Vector3f& rgb);
  // Towards unit `d`, bilinear (clamped at the square's border).
  Eigen::Vector3f Lookup(const Eigen::Vector3f& d) const;

 private:
  int size_ = 0;
  std::vector<float> rgb_;  // [3 * (j * size + i) + c]
};

class SkyLight {
 public:
  static constexpr int kLevels = 6;  // pre-filtered roughness 0, 0.2, .., 1

  explicit SkyLight(const Lighting& lighting);

  // L_env towards unit `d`, from the model itself (not the tables).
  Eigen::Vector3f Radiance(const Eigen::Vector3f& d) const;
  // What a ray towards unit `d` that hits nothing sees: L_env, from the sky's map for
  // Preetham's sky, plus the sun's disc (20 sun_radiance, as the flat model draws it).
  Eigen::Vector3f Background(const Eigen::Vector3f& d) const;
  // E(n) / pi for unit n, RGB.
  Eigen::Vector3f IrradianceOverPi(const Eigen::Vector3f& n) const;
  // P(r, roughness) for unit r.
  Eigen::Vector3f Prefiltered(const Eigen::Vector3f& r, float roughness) const;

  Eigen::Vector3f sun_irradiance() const { return sun_irradiance_; }  // E_sun
  Eigen::Vector3f haze_color() const { return haze_color_; }          // Lighting::sky_horizon
  Eigen::Vector3f sun_direction() const { return sun_direction_; }
  // s, the Preetham sky's radiance scale (1 for the gradient).
  float preetham_scale() const { return preetham_scale_; }

 private:
  Eigen::Vector3f SkyAbove(const Eigen::Vector3f& d) const;  // the sky, also below the horizon
  // The same from the sky's map for Preetham's sky (its Perez terms are too dear per ray), the
  // formula for the gradient.
  Eigen::Vector3f SkyMap(const Eigen::Vector3f& d) const;

  Lighting lighting_;  // without its sky_light
  Eigen::Vector3f sun_direction_, sun_irradiance_, haze_color_, ground_;
  float cos_sun_radius_ = 1.0f;
  std::optional<PreethamSky> preetham_;
  float preetham_scale_ = 1.0f;
  OctahedralMap sky_map_;                           // the sky (SkyAbove), for Preetham's
  std::array<OctahedralMap, kLevels> prefiltered_;  // [0] unused: the sky itself
  std::array<Eigen::Vector3f, 9> irradiance_sh_;    // A_l L_lm / pi
};

// The sky light of `lighting` (the fields other than sky_light).
std::shared_ptr<const SkyLight> BuildSkyLight(const Lighting& lighting);

}  // namespace sparksim
