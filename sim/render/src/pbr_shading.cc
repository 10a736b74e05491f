#include "sparksim/render/pbr_shading.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "sparksim/sensor/tone.h"
#include "sparksim/shading/bsdf.h"

namespace sparksim {
namespace {

constexpr float kPi = std::numbers::pi_v<float>;
constexpr float kMinAlpha = 1e-3f;  // bsdf.h's a_min

float MultipleScatteringFresnel(float f0, float e_avg) {
  const float f_avg = f0 + (1.0f - f0) / 21.0f;
  return f_avg * f_avg * e_avg / (1.0f - f_avg * (1.0f - e_avg));
}

float LobeNorm(float average) {
  return 1.0f - average > 1e-4f ? 1.0f / (kPi * (1.0f - average)) : 0.0f;
}

// Isotropic GGX: D(h) = alpha^2 / (pi ((n.h)^2 (alpha^2 - 1) + 1)^2), Lambda(mu) = (sqrt(1 +
// alpha^2 tan^2) - 1) / 2 (without the cancellation).
float Ggx(float n_dot_h, float alpha) {
  const float a2 = alpha * alpha;
  const float s = n_dot_h * n_dot_h * (a2 - 1.0f) + 1.0f;
  return n_dot_h > 0.0f ? a2 / (kPi * s * s) : 0.0f;
}

float Lambda(float mu, float alpha) {
  const float a2 = alpha * alpha * (1.0f - mu * mu) / (mu * mu);
  return a2 / (2.0f * (std::sqrt(1.0f + a2) + 1.0f));
}

float Pow5(float x) {
  const float x2 = x * x;
  return x2 * x2 * x;
}

// E_d(mu): the dielectric specular layer's albedo.
float DielectricAlbedo(const PbrSurface& s, const GgxAlbedo& a) {
  return s.specular * (a.e - a.e_s) + a.e_s + (1.0f - a.e) * s.f_ms_dielectric;
}

}  // namespace

float CoatedSpecular(float f0) {
  const float f = f0 * (f0 * (0.941892f - 0.263008f * f0) + 0.346479f) - 0.0285998f;
  return std::clamp(f, 0.0f, 1.0f);
}

PbrSurface PbrSurfaceOf(const ShadingMaterial& material) {
  PbrSurface s;
  const Eigen::Vector3f base = material.base_color.cwiseMax(0.0f).cwiseMin(1.0f);
  const float metallic = std::clamp(material.metallic, 0.0f, 1.0f);
  s.clearcoat = std::clamp(material.clearcoat, 0.0f, 1.0f);
  const float f0 = std::clamp(material.f0, 0.0f, 1.0f);
  s.specular = (1.0f - s.clearcoat) * f0 + s.clearcoat * CoatedSpecular(f0);
  s.roughness = std::clamp(material.roughness, 0.0f, 1.0f);
  s.alpha = std::max(s.roughness * s.roughness, kMinAlpha);
  s.roughness = std::sqrt(s.alpha);  // the tables' roughness of the clamped alpha
  s.coat_roughness = std::clamp(material.clearcoat_roughness, 0.0f, 1.0f);
  s.coat_alpha = std::max(s.coat_roughness * s.coat_roughness, kMinAlpha);
  s.f0 = (1.0f - metallic) * Eigen::Vector3f::Constant(s.specular) + metallic * base;
  const GgxAlbedo avg = GgxAverageAlbedo(s.roughness);
  s.ms_norm = LobeNorm(avg.e);
  s.f_ms_dielectric = MultipleScatteringFresnel(s.specular, avg.e);
  for (int c = 0; c < 3; ++c) {
    s.f_ms[c] = (1.0f - metallic) * s.f_ms_dielectric +
                metallic * MultipleScatteringFresnel(base[c], avg.e);
  }
  const float ed_avg =
      s.specular * (avg.e - avg.e_s) + avg.e_s + (1.0f - avg.e) * s.f_ms_dielectric;
  s.diffuse_norm = LobeNorm(ed_avg);
  s.diffuse =
      s.diffuse_norm > 0.0f ? Eigen::Vector3f((1.0f - metallic) * base) : Eigen::Vector3f::Zero();
  return s;
}

PbrView PbrViewOf(const PbrSurface& s, float mu_o) {
  PbrView v;
  v.mu_o = mu_o;
  v.albedo = GgxDirectionalAlbedo(mu_o, s.roughness);
  v.lambda = Lambda(mu_o, s.alpha);
  if (s.clearcoat > 0.0f) {
    v.coat_e_c = GgxDirectionalAlbedo(mu_o, s.coat_roughness).e_c;
    v.coat_lambda = Lambda(mu_o, s.coat_alpha);
  }
  return v;
}

Eigen::Vector3f PbrDirect(const PbrSurface& s, float mu_o, float mu_i, float n_dot_h,
                          float v_dot_h) {
  return PbrDirect(s, PbrViewOf(s, mu_o), mu_i, n_dot_h, v_dot_h);
}

Eigen::Vector3f PbrDirect(const PbrSurface& s, const PbrView& view, float mu_i, float n_dot_h,
                          float v_dot_h) {
  const float mu_o = view.mu_o;
  const float oh = std::clamp(v_dot_h, 0.0f, 1.0f);
  const float spec =
      Ggx(n_dot_h, s.alpha) / (4.0f * mu_o * (1.0f + view.lambda + Lambda(mu_i, s.alpha)));
  const float w = Pow5(1.0f - oh);
  Eigen::Vector3f f = (s.f0 + (Eigen::Vector3f::Ones() - s.f0) * w) * spec;
  const GgxAlbedo& ao = view.albedo;
  const GgxAlbedo ai = GgxDirectionalAlbedo(mu_i, s.roughness);
  f += s.f_ms * ((1.0f - ao.e) * (1.0f - ai.e) * s.ms_norm * mu_i);
  f += s.diffuse * ((1.0f - DielectricAlbedo(s, ao)) * (1.0f - DielectricAlbedo(s, ai)) *
                    s.diffuse_norm * mu_i);
  if (s.clearcoat > 0.0f) {
    f *= 1.0f - s.clearcoat * view.coat_e_c;
    const float coat = Ggx(n_dot_h, s.coat_alpha) /
                       (4.0f * mu_o * (1.0f + view.coat_lambda + Lambda(mu_i, s.coat_alpha)));
    f += Eigen::Vector3f::Constant(s.clearcoat * FresnelDielectric(oh, kClearcoatIor) * coat);
  }
  return f;
}

Eigen::Vector3f PbrAmbient(const PbrSurface& s, float mu_o,
                           const Eigen::Vector3f& irradiance_over_pi,
                           const Eigen::Vector3f& prefiltered,
                           const Eigen::Vector3f& prefiltered_coat) {
  return PbrAmbient(s, PbrViewOf(s, mu_o), irradiance_over_pi, prefiltered, prefiltered_coat);
}

Eigen::Vector3f PbrAmbient(const PbrSurface& s, const PbrView& view,
                           const Eigen::Vector3f& irradiance_over_pi,
                           const Eigen::Vector3f& prefiltered,
                           const Eigen::Vector3f& prefiltered_coat) {
  const GgxAlbedo& a = view.albedo;
  const Eigen::Vector3f specular = s.f0 * (a.e - a.e_s) + Eigen::Vector3f::Constant(a.e_s);
  const Eigen::Vector3f lobes = s.f_ms * (1.0f - a.e) + s.diffuse * (1.0f - DielectricAlbedo(s, a));
  Eigen::Vector3f l = prefiltered.cwiseProduct(specular) + lobes.cwiseProduct(irradiance_over_pi);
  if (s.clearcoat > 0.0f) {
    const float e_c = s.clearcoat * view.coat_e_c;
    l = l * (1.0f - e_c) + prefiltered_coat * e_c;
  }
  return l;
}

void ShadePbrLanes(const SkyLight& sky, const PbrConstants& k, const PbrLanes& p, float* red,
                   float* green, float* blue) {
  const Eigen::Vector3f l = sky.sun_direction();
  const Eigen::Vector3f e_sun = sky.sun_irradiance();
  const Eigen::Vector3f haze = sky.haze_color();
  for (int i = 0; i < 16; ++i) {
    const Eigen::Vector3f d = Eigen::Vector3f(p.rx[i], p.ry[i], p.rz[i]).normalized();
    Eigen::Vector3f c;
    if (p.surface[i] > 0.0f) {
      PbrSurface textured;
      const PbrSurface* material = p.material[i];
      if (p.tinted) {
        textured = *material;
        textured.diffuse = material->diffuse.cwiseProduct(
            Eigen::Vector3f(p.tint[0][i], p.tint[1][i], p.tint[2][i]));
        material = &textured;
      }
      const PbrSurface& s = *material;
      const Eigen::Vector3f n(p.nx[i], p.ny[i], p.nz[i]);
      const Eigen::Vector3f v = -d;
      const float mu_o = std::clamp(n.dot(v), 1e-4f, 1.0f);
      const float mu_i = n.dot(l);
      const PbrView view = PbrViewOf(s, mu_o);
      c.setZero();
      if (mu_i > 0.0f && p.lit[i] > 0.0f) {
        const Eigen::Vector3f h = (v + l).normalized();
        c = PbrDirect(s, view, std::min(mu_i, 1.0f), n.dot(h), v.dot(h)).cwiseProduct(e_sun) *
            p.lit[i];
      }
      if (p.lights) {
        const LaneLights& q = *p.lights;
        for (int k = 0; k < q.count; ++k) {
          const Eigen::Vector3f e(q.r[k][i], q.g[k][i], q.b[k][i]);
          if (e.isZero()) continue;
          const Eigen::Vector3f lk(q.dx[k][i], q.dy[k][i], q.dz[k][i]);
          const float mu_k = n.dot(lk);
          if (!(mu_k > 0.0f)) continue;
          const Eigen::Vector3f h = (v + lk).normalized();
          c += PbrDirect(s, view, std::min(mu_k, 1.0f), n.dot(h), v.dot(h)).cwiseProduct(e);
        }
      }
      c += Eigen::Vector3f(p.emission[0][i], p.emission[1][i], p.emission[2][i]);
      const Eigen::Vector3f r = (2.0f * mu_o) * n - v;
      const Eigen::Vector3f coat =
          s.clearcoat > 0.0f ? sky.Prefiltered(r, s.coat_roughness) : Eigen::Vector3f::Zero();
      c += PbrAmbient(s, view, sky.IrradianceOverPi(n), sky.Prefiltered(r, s.roughness), coat) *
           p.open[i];
      const float t = p.transmittance[i];
      c = c * t + haze * (1.0f - t);
    } else {
      c = k.draw_sky ? sky.Background(d) : Eigen::Vector3f::Zero();
    }
    c *= k.exposure;
    red[i] = k.linear ? c.x() : ToneMapAces(c.x());
    green[i] = k.linear ? c.y() : ToneMapAces(c.y());
    blue[i] = k.linear ? c.z() : ToneMapAces(c.z());
  }
}

}  // namespace sparksim
