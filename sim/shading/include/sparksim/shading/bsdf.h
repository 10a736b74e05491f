// The glTF 2.0 metallic-roughness BRDF, shaded physically, in a local shading frame: the
// normal is +z, the tangent +x, the bitangent +y; `wo` (to the viewer) and `wi` (to the light)
// are unit vectors pointing away from the surface (docs/shading.md).
//
// The model, per glTF's "material = mix(dielectric_brdf, metal_brdf, metallic)":
//
//   f = (1 - clearcoat * E_c(mu_o)) * f_base + clearcoat * f_coat
//   f_base = f_spec + f_ms + f_diffuse
//
// Specular (single scattering), a GGX / Trowbridge-Reitz microfacet lobe, h = |wo + wi|:
//   f_spec = F(wo.h) D(h) G2(wo, wi) / (4 mu_o mu_i),            mu = w.z
//   D(h)   = 1 / (pi ax ay (hx^2 / ax^2 + hy^2 / ay^2 + hz^2)^2)  (Walter et al. 2007)
//   ax = max(alpha (1 + anisotropy), a_min), ay = max(alpha (1 - anisotropy), a_min),
//   alpha = roughness^2 (glTF), a_min = 1e-3; x along the anisotropy direction
//   Lambda(w) = (sqrt(1 + (ax^2 wx^2 + ay^2 wy^2) / wz^2) - 1) / 2
//   G1(w) = 1 / (1 + Lambda(w)), G2 = 1 / (1 + Lambda(wo) + Lambda(wi))  (height-correlated
//   Smith, Heitz 2014, "Understanding the Masking-Shadowing Function")
//   F(c) = F0 + (1 - F0) (1 - c)^5 (Schlick), F0 = mix(specular, base_color, metallic)
//
// Multiple scattering between the microfacets (Kulla and Conty 2017, "Revisiting Physically
// Based Shading at Imageworks"): the energy single scattering loses, 1 - E(mu), returned as a
// diffuse-like lobe,
//   f_ms = F_ms (1 - E(mu_o)) (1 - E(mu_i)) / (pi (1 - E_avg))
//   E(mu) = integral of D G2 / (4 mu_o mu_i) cos over wi (F = 1),  E_avg = 2 int E(mu) mu dmu
//   F_ms = F_avg^2 E_avg / (1 - F_avg (1 - E_avg)),  F_avg = F0 + (1 - F0) / 21 (Schlick's)
// so that a white metal (F0 = 1) reflects all the light at every angle. E is a table over
// (mu, roughness) built once, deterministically, on first use (a 32 x 32-point rule over
// the visible normals per node); an anisotropic lobe uses the table at the isotropic
// alpha of the same mean square slope, alpha^2 = (ax^2 + ay^2) / 2 (an approximation: its
// albedo depends on the view's azimuth, which the table has not).
//
// Diffuse (the dielectric's base, Lambert under the specular layer; Kulla and Conty's
// albedo scaling, which conserves energy and is reciprocal):
//   f_diffuse = (1 - metallic) base_color (1 - E_d(mu_o)) (1 - E_d(mu_i)) / (pi (1 - E_d,avg))
//   E_d(mu) = the dielectric specular layer's albedo (single + multiple scattering, F0 =
//   specular), so that a white dielectric reflects E_d + (1 - E_d) = 1 at every angle.
//
// Clear coat (KHR_materials_clearcoat): an isotropic GGX lobe of alpha_c = clearcoat_roughness^2
// with the exact unpolarised dielectric Fresnel of IOR 1.5 (F0 = 0.04),
//   f_coat = F_d(wo.h, 1.5) D_c(h) G2_c / (4 mu_o mu_i),
// over a base attenuated by the coat's directional albedo at the viewer, 1 - clearcoat E_c(mu_o)
// (glTF attenuates by the coat's Fresnel at the view angle; its albedo instead conserves energy:
// a coat over a white base still reflects 1). No multiple scattering inside the coat.
//
// Reciprocity: f(wo, wi) = f(wi, wo) for every material without clear coat (every term is
// symmetric in wo and wi). The clear coat's attenuation, like glTF's, depends on wo only (the
// light's transmission into the coat at wi is not modelled), so a coated material is not
// reciprocal.
//
// Eval returns f * cos(theta_i) = f mu_i, the integrand of the reflected radiance; Pdf is per
// unit solid angle. Directions with mu_o <= 0 or mu_i <= 0 reflect nothing (a one-sided BRDF:
// the caller flips the frame for back faces).
#pragma once

#include <Eigen/Core>

namespace sparksim {

// A glTF metallic-roughness material (with KHR_materials_clearcoat and _anisotropy-like
// anisotropy). Colours are linear RGB.
struct PbrMaterial {
  Eigen::Vector3f base_color = Eigen::Vector3f(0.8f, 0.8f, 0.8f);  // baseColorFactor, 0..1
  float metallic = 0.0f;   // metallicFactor, 0..1: 0 a dielectric, 1 a metal
  float roughness = 0.5f;  // roughnessFactor, 0..1; GGX alpha = roughness^2
  // -1..1: ax = alpha (1 + anisotropy) along the anisotropy direction, ay = alpha (1 -
  // anisotropy) across it (Filament's convention; negative stretches the highlight across)
  float anisotropy = 0.0f;
  // The anisotropy direction's angle from the local +x axis about the normal, rad
  // (KHR_materials_anisotropy's anisotropyRotation)
  float anisotropy_rotation = 0.0f;
  float clearcoat = 0.0f;            // clearcoatFactor, 0..1: the coat layer's weight
  float clearcoat_roughness = 0.0f;  // clearcoatRoughnessFactor, 0..1
  // The dielectric's reflectance at normal incidence (F0), 0..1; 0.04 is IOR 1.5 (glTF's
  // default, KHR_materials_specular / _ior otherwise)
  float specular = 0.04f;
  Eigen::Vector3f emission = Eigen::Vector3f::Zero();  // emitted radiance (emissiveFactor *
                                                       // emissive_strength), >= 0

  // OptionError (std::invalid_argument) naming the field, e.g. "roughness", when a value is
  // out of range or not finite.
  void Check() const;
};

// A direction drawn by PbrBsdf::Sample.
struct BsdfSample {
  Eigen::Vector3f wi = Eigen::Vector3f::Zero();     // unit; may lie below the horizon
  Eigen::Vector3f value = Eigen::Vector3f::Zero();  // Eval(wo, wi): f * cos(theta_i)
  float pdf = 0.0f;                                 // Pdf(wo, wi); 0: no sample (mu_o <= 0)
};

// The BRDF of one material, its constants precomputed; immutable, shared across threads.
class PbrBsdf {
 public:
  // Checks the material.
  explicit PbrBsdf(const PbrMaterial& material);

  const PbrMaterial& material() const { return material_; }

  // f(wo, wi) * cos(theta_i), RGB; 0 unless both directions are above the surface.
  Eigen::Vector3f Eval(const Eigen::Vector3f& wo, const Eigen::Vector3f& wi) const;

  // Importance sampling: `u3` chooses a lobe in proportion to its albedo at wo (specular,
  // clear coat, or the cosine lobe for the diffuse and multiple-scattering terms), `u1`, `u2`
  // (in [0, 1)) its direction: GGX's visible normals (Heitz 2018, "Sampling the GGX
  // Distribution of Visible Normals") reflected about for the specular lobes, cosine-weighted
  // for the cosine lobe. The pdf is that of the whole mixture (as Pdf). A visible normal can
  // reflect wo below the horizon: that sample's value is 0 and its pdf positive, so that Pdf
  // integrates to 1 over the sphere and value / pdf is an unbiased estimate of the albedo.
  BsdfSample Sample(const Eigen::Vector3f& wo, float u1, float u2, float u3) const;

  // The density of Sample's directions per unit solid angle, over the whole sphere of wi.
  float Pdf(const Eigen::Vector3f& wo, const Eigen::Vector3f& wi) const;

  // The directional albedo at wo predicted by the model's tables, RGB: the integral of Eval
  // over wi (exact up to the tables' error for isotropic materials).
  Eigen::Vector3f Albedo(const Eigen::Vector3f& wo) const;

 private:
  struct Lobes {  // the lobes' probabilities at one wo
    float spec = 0.0f, coat = 0.0f, cosine = 1.0f;
  };
  Lobes LobeProbabilities(float mu_o) const;
  Eigen::Vector3f ToTangent(const Eigen::Vector3f& w) const;
  Eigen::Vector3f FromTangent(const Eigen::Vector3f& w) const;
  Eigen::Vector3f EvalTangent(const Eigen::Vector3f& wo, const Eigen::Vector3f& wi) const;
  float PdfTangent(const Eigen::Vector3f& wo, const Eigen::Vector3f& wi) const;
  // The dielectric specular layer's albedo E_d(mu).
  float DielectricAlbedo(float mu) const;

  PbrMaterial material_;
  float cos_rot_ = 1.0f, sin_rot_ = 0.0f;  // the anisotropy direction
  float ax_ = 0.0f, ay_ = 0.0f;            // the base's GGX alphas (tangent frame)
  float alpha_coat_ = 0.0f;
  float table_roughness_ = 0.0f;        // the albedo tables' roughness for (ax, ay)
  Eigen::Vector3f f0_;                  // mix(specular, base_color, metallic)
  Eigen::Vector3f f_ms_;                // F_ms, mixed as f0
  Eigen::Vector3f diffuse_;             // (1 - metallic) base_color
  float e_avg_ = 1.0f, es_avg_ = 0.0f;  // E_avg and the Schlick part's average
  float ms_norm_ = 0.0f;                // 1 / (pi (1 - E_avg)), 0 when E_avg ~ 1
  float f_ms_dielectric_ = 0.0f;        // F_ms for F0 = specular
  float diffuse_norm_ = 0.0f;           // 1 / (pi (1 - E_d,avg)), 0 when E_d,avg ~ 1
};

// The pieces, for tests and for the renderer. Vectors in the frame whose x axis is the
// anisotropy direction.

// GGX's distribution of normals D(h) (0 for h.z <= 0); integral of D(h) h.z over the
// hemisphere = 1.
float GgxD(const Eigen::Vector3f& h, float alpha_x, float alpha_y);
// Smith's Lambda and masking G1 for GGX; G2: height-correlated masking-shadowing.
float SmithLambda(const Eigen::Vector3f& w, float alpha_x, float alpha_y);
float SmithG1(const Eigen::Vector3f& w, float alpha_x, float alpha_y);
float SmithG2(const Eigen::Vector3f& wo, const Eigen::Vector3f& wi, float alpha_x, float alpha_y);
// A microfacet normal drawn from the normals visible from wo (wo.z > 0), Heitz 2018; its
// density is G1(wo) max(0, wo.h) D(h) / wo.z.
Eigen::Vector3f SampleGgxVisibleNormal(const Eigen::Vector3f& wo, float alpha_x, float alpha_y,
                                       float u1, float u2);
// The density of wi = reflect(wo, h) for h drawn by SampleGgxVisibleNormal, per solid angle:
// G1(wo) D(h) / (4 wo.z), h = |wo + wi|; over the whole sphere of wi.
float GgxReflectionPdf(const Eigen::Vector3f& wo, const Eigen::Vector3f& wi, float alpha_x,
                       float alpha_y);
// Schlick's Fresnel, per channel: f0 + (1 - f0) (1 - cos_theta)^5.
Eigen::Vector3f FresnelSchlick(const Eigen::Vector3f& f0, float cos_theta);
// The exact Fresnel reflectance of unpolarised light arriving at cos_theta (> 0) from the
// side of IOR 1 onto a dielectric of relative IOR eta (> 1).
float FresnelDielectric(float cos_theta, float eta);
// The clear coat's IOR (glTF: 1.5, F0 = 0.04).
inline constexpr float kClearcoatIor = 1.5f;

// GGX's tabulated albedos (built once, on first use) at an isotropic roughness (alpha =
// roughness^2), mu = cos(theta_o), both in [0, 1], bilinear in the table:
//   E(mu)       the directional albedo with F = 1
//   E_s(mu)     the Schlick part: integral of (1 - wo.h)^5 D G2 / (4 mu_o mu_i) cos, so that
//               a Schlick lobe's albedo is F0 (E - E_s) + E_s
//   E_c(mu)     with the exact Fresnel of IOR 1.5 (the clear coat)
// and the cosine-weighted averages 2 int E(mu) mu dmu of the first two.
struct GgxAlbedo {
  float e = 0.0f, e_s = 0.0f, e_c = 0.0f;
};
GgxAlbedo GgxDirectionalAlbedo(float mu, float roughness);
GgxAlbedo GgxAverageAlbedo(float roughness);  // e and e_s (e_c is not averaged: 0)

}  // namespace sparksim
