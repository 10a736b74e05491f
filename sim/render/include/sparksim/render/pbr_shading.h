// The renderer's physically based shading model (Lighting::shading = kPbr, docs/shading.md):
// the glTF metallic-roughness BRDF of sparksim/shading/bsdf.h (isotropic), per hit
//
//   L = E_sun lit f(v, l) (n.l)                                      the sun (PbrDirect)
//     + P(R, r) (F0 (E - E_s) + E_s)(mu_o)                          the sky, specular
//     + (F_ms (1 - E(mu_o)) + diffuse (1 - E_d(mu_o))) E(n) / pi     the sky, diffuse lobes
//   with a clear coat c:  L_base (1 - c E_c(mu_o)) + c E_c(mu_o) P(R, r_c) + the coat's sun lobe
//
// (PbrAmbient; the split sum of Karis 2013 with Kulla and Conty's multiple-scattering and
// diffuse lobes): E_sun = pi Lighting::sun_radiance, lit the shadow ray's 0 or 1, mu_o = n.v,
// R = 2 mu_o n - v the mirror direction, E, E_s, E_c GgxDirectionalAlbedo, E(n) the sky's
// irradiance and P its GGX pre-filtered radiance (sparksim/render/sky_light.h). The diffuse
// lobes' weight (1 - E(mu_i)) mu_i is taken as a cosine's against the sky, so that under a
// uniform sky L every term is exact: L times the material's directional albedo, L for a white
// material. Then haze and exposure as the flat model.
//
// Under a clear coat c the base's dielectric F0 is that of its interface with the coat
// rather than with air, mixed by c (Filament's f0ClearCoatToSurface, a fit for a coat of IOR
// 1.5: F0' = max(0, F0 (F0 (0.941892 - 0.263008 F0) + 0.346479) - 0.0285998), 0 for paint's
// 0.04); otherwise the model is PbrBsdf's, term for term.
#pragma once

#include <cstdint>

#include <Eigen/Core>

#include "sparksim/render/renderer.h"
#include "sparksim/render/sky_light.h"
#include "sparksim/shading/bsdf.h"

namespace sparksim {

// One material's constants for the model (PbrBsdf's, isotropic).
struct PbrSurface {
  Eigen::Vector3f f0 = Eigen::Vector3f::Constant(0.04f);  // mix(specular, base, metallic)
  Eigen::Vector3f f_ms = Eigen::Vector3f::Zero();         // F_ms
  Eigen::Vector3f diffuse = Eigen::Vector3f::Zero();      // (1 - metallic) base; 0 if no lobe
  float specular = 0.04f;                                 // the dielectric's F0
  float f_ms_dielectric = 0.0f;
  float ms_norm = 0.0f;       // 1 / (pi (1 - E_avg))
  float diffuse_norm = 0.0f;  // 1 / (pi (1 - E_d,avg))
  float roughness = 0.5f, alpha = 0.25f;
  float clearcoat = 0.0f, coat_roughness = 0.0f, coat_alpha = 1e-3f;
};

// From a ShadingMaterial's glTF parameters (clamped to their ranges).
PbrSurface PbrSurfaceOf(const ShadingMaterial& material);
// A dielectric's F0 against air -> against a clear coat of IOR 1.5 (above).
float CoatedSpecular(float f0);

// What depends on the view alone, once per hit.
struct PbrView {
  float mu_o = 1.0f;
  GgxAlbedo albedo;          // the base's E, E_s, E_c at mu_o
  float lambda = 0.0f;       // Smith's Lambda(mu_o) of the base
  float coat_e_c = 0.0f;     // the coat's E_c(mu_o)
  float coat_lambda = 0.0f;  // and Lambda(mu_o)
};
PbrView PbrViewOf(const PbrSurface& s, float mu_o);

// f(v, l) (n.l), RGB, at mu_o = n.v, mu_i = n.l (both > 0), n.h and v.h (h = |v + l|):
// PbrBsdf::Eval of the same isotropic material.
Eigen::Vector3f PbrDirect(const PbrSurface& s, float mu_o, float mu_i, float n_dot_h,
                          float v_dot_h);
Eigen::Vector3f PbrDirect(const PbrSurface& s, const PbrView& view, float mu_i, float n_dot_h,
                          float v_dot_h);
// The sky's reflected radiance at mu_o from E(n) / pi and the pre-filtered radiances in the
// mirror direction at the base's and the coat's roughness.
Eigen::Vector3f PbrAmbient(const PbrSurface& s, float mu_o,
                           const Eigen::Vector3f& irradiance_over_pi,
                           const Eigen::Vector3f& prefiltered,
                           const Eigen::Vector3f& prefiltered_coat);
Eigen::Vector3f PbrAmbient(const PbrSurface& s, const PbrView& view,
                           const Eigen::Vector3f& irradiance_over_pi,
                           const Eigen::Vector3f& prefiltered,
                           const Eigen::Vector3f& prefiltered_coat);

// The floodlights picked for a packet's lanes: per pick k and lane, the unit direction to the
// light and its irradiance at normal incidence I(w) / d^2 over the pick's probability and the
// number of picks (0 where no light was picked or its shadow ray is blocked).
struct LaneLights {
  int count = 0;
  alignas(64) float dx[kMaxLightSamples][16], dy[kMaxLightSamples][16], dz[kMaxLightSamples][16];
  alignas(64) float r[kMaxLightSamples][16], g[kMaxLightSamples][16], b[kMaxLightSamples][16];
};

// A packet's 16 lanes, structure of arrays.
struct PbrLanes {
  alignas(64) float rx[16], ry[16], rz[16];  // the ray's direction (not unit)
  alignas(64) float nx[16], ny[16], nz[16];  // unit normal facing the ray
  alignas(64) float surface[16];             // 1 where a surface is hit
  alignas(64) float lit[16];                 // 1 lit by the sun, 0 in shadow
  alignas(64) float transmittance[16];       // of the haze between the camera and the hit
  const PbrSurface* material[16];            // where a surface is hit
  bool tinted = false;                       // the diffuse albedo times tint (textures)
  alignas(64) float tint[3][16];
  alignas(64) float emission[3][16];   // the surface's own radiance
  const LaneLights* lights = nullptr;  // the floodlights, or none
  alignas(64) float open[16];          // the sky's share the surroundings leave (AO)
};

struct PbrConstants {
  float exposure = 1.0f;
  bool draw_sky = true;
  bool linear = false;  // no tone curve (a sensor's photosites)
};

// The 16 lanes' colours, after exposure and the tone curve (none when linear): the sun, the
// sky (times `open`), the floodlights (PbrDirect under each pick's irradiance) and the emission,
// then haze.
void ShadePbrLanes(const SkyLight& sky, const PbrConstants& k, const PbrLanes& p, float* red,
                   float* green, float* blue);

}  // namespace sparksim
