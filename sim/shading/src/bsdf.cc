#include "sparksim/shading/bsdf.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "sparksim/geometry/option_error.h"

namespace sparksim {
namespace {

constexpr float kPi = std::numbers::pi_v<float>;
constexpr float kMinAlpha = 1e-3f;  // a_min: GGX of alpha 0 is a mirror's delta

template <typename T>
using Vec3 = Eigen::Matrix<T, 3, 1>;

// The maths once, in float for shading and in double for the tables.
template <typename T>
T D(const Vec3<T>& h, T ax, T ay) {
  if (h.z() <= T(0)) return T(0);
  const T x = h.x() / ax, y = h.y() / ay, z = h.z();
  const T s = x * x + y * y + z * z;
  return T(1) / (std::numbers::pi_v<T> * ax * ay * s * s);
}

template <typename T>
T Lambda(const Vec3<T>& w, T ax, T ay) {
  const T z2 = w.z() * w.z();
  if (z2 <= T(0)) return std::numeric_limits<T>::infinity();
  const T a2 = (ax * ax * w.x() * w.x() + ay * ay * w.y() * w.y()) / z2;
  // (sqrt(1 + a2) - 1) / 2 without the cancellation for small a2.
  return a2 / (T(2) * (std::sqrt(T(1) + a2) + T(1)));
}

template <typename T>
T G1(const Vec3<T>& w, T ax, T ay) {
  if (w.z() <= T(0)) return T(0);
  return T(1) / (T(1) + Lambda(w, ax, ay));
}

template <typename T>
T G2(const Vec3<T>& wo, const Vec3<T>& wi, T ax, T ay) {
  if (wo.z() <= T(0) || wi.z() <= T(0)) return T(0);
  return T(1) / (T(1) + Lambda(wo, ax, ay) + Lambda(wi, ax, ay));
}

// Heitz 2018: stretch wo to the configuration of alpha 1, where the visible normals project
// to a disk whose half away from wo is squashed by the view's foreshortening; (p1, p2) is a
// point of the unit disk (uniform), the normal is unstretched at the end.
template <typename T>
Vec3<T> VisibleNormalFromDisk(const Vec3<T>& wo, T ax, T ay, T p1, T p2) {
  const Vec3<T> v = Vec3<T>(ax * wo.x(), ay * wo.y(), wo.z()).normalized();
  const T len2 = v.x() * v.x() + v.y() * v.y();
  const Vec3<T> t1 =
      len2 > T(0) ? Vec3<T>(-v.y(), v.x(), T(0)) / std::sqrt(len2) : Vec3<T>(T(1), T(0), T(0));
  const Vec3<T> t2 = v.cross(t1);
  const T s = T(0.5) * (T(1) + v.z());
  p2 = (T(1) - s) * std::sqrt(std::max(T(0), T(1) - p1 * p1)) + s * p2;
  const Vec3<T> n = p1 * t1 + p2 * t2 + std::sqrt(std::max(T(0), T(1) - p1 * p1 - p2 * p2)) * v;
  return Vec3<T>(ax * n.x(), ay * n.y(), std::max(T(0), n.z())).normalized();
}

template <typename T>
Vec3<T> VisibleNormal(const Vec3<T>& wo, T ax, T ay, T u1, T u2) {
  const T r = std::sqrt(u1);
  const T phi = T(2) * std::numbers::pi_v<T> * u2;
  return VisibleNormalFromDisk(wo, ax, ay, r * std::cos(phi), r * std::sin(phi));
}

template <typename T>
T Dielectric(T c, T eta) {
  c = std::clamp(c, T(0), T(1));
  const T g2 = eta * eta - T(1) + c * c;
  if (g2 <= T(0)) return T(1);  // total internal reflection (not from the outside, eta > 1)
  const T g = std::sqrt(g2);
  const T a = (g - c) / (g + c);
  const T b = (c * (g + c) - T(1)) / (c * (g - c) + T(1));
  return T(0.5) * a * a * (T(1) + b * b);
}

template <typename T>
T Pow5(T x) {
  const T x2 = x * x;
  return x2 * x2 * x;
}

// The albedo tables: kMu x kRoughness nodes at mu = i / (kMu - 1), roughness = j /
// (kRoughness - 1); each node a kRadial x kAzimuth-point rule over the visible normals, where
// E(mu) = integral of D_wo(h) G2(wo, wi) / G1(wo) over h (the visible normals' density D_wo
// carries the rest of the integrand). Against a 256 x 128-point rule the white metal's
// furnace moves by at most 0.1 % (docs/shading.md); the build takes ~70 ms.
constexpr int kMu = 32;
constexpr int kRoughness = 32;
constexpr int kRadial = 32;
constexpr int kAzimuth = 32;

struct AlbedoTables {
  std::array<GgxAlbedo, kMu * kRoughness> node;  // [j * kMu + i]
  std::array<GgxAlbedo, kRoughness> average;

  AlbedoTables() {
    // The quadrature's points on the disk and their weights: midpoints in azimuth, and in
    // radius r^2 = u1 = 1 - (1 - s)^3 for s the midpoints, du1 = 3 (1 - s)^2 ds, which puts
    // the points where the few normals that reflect wo below the horizon are (the rim).
    struct DiskPoint {
      double p1, p2, weight;
    };
    std::vector<DiskPoint> disk;
    for (int a = 0; a < kRadial; ++a) {
      const double t = 1.0 - (a + 0.5) / kRadial;  // 1 - s
      const double r = std::sqrt(1.0 - t * t * t);
      for (int b = 0; b < kAzimuth; ++b) {
        const double phi = 2.0 * std::numbers::pi * (b + 0.5) / kAzimuth;
        disk.push_back({r * std::cos(phi), r * std::sin(phi),
                        3.0 * t * t / (static_cast<double>(kRadial) * kAzimuth)});
      }
    }
    for (int j = 0; j < kRoughness; ++j) {
      const double r = static_cast<double>(j) / (kRoughness - 1);
      const double alpha = std::max(r * r, static_cast<double>(kMinAlpha));
      for (int i = 0; i < kMu; ++i) {
        // Grazing (mu = 0) is the limit: G1 -> 0 there.
        const double mu = std::max(static_cast<double>(i) / (kMu - 1), 1e-4);
        const Vec3<double> wo(std::sqrt(1.0 - mu * mu), 0.0, mu);
        const double g1 = G1(wo, alpha, alpha);
        double e = 0.0, e_s = 0.0, e_c = 0.0;
        for (const DiskPoint& p : disk) {
          const Vec3<double> h = VisibleNormalFromDisk(wo, alpha, alpha, p.p1, p.p2);
          const double oh = wo.dot(h);
          const Vec3<double> wi = 2.0 * oh * h - wo;
          if (wi.z() <= 0.0) continue;
          const double w = p.weight * G2(wo, wi, alpha, alpha) / g1;
          e += w;
          e_s += w * Pow5(1.0 - oh);
          e_c += w * Dielectric(oh, static_cast<double>(kClearcoatIor));
        }
        node[j * kMu + i] = {static_cast<float>(e), static_cast<float>(e_s),
                             static_cast<float>(e_c)};
      }
      // 2 int E(mu) mu dmu of the piecewise-linear table (the midpoint rule on a grid 32
      // times finer than the nodes' is exact to 1e-6), so that the multiple-scattering and
      // diffuse lobes built on E integrate exactly to their targets.
      constexpr int kFine = 32 * (kMu - 1);
      double e = 0.0, e_s = 0.0;
      for (int k = 0; k < kFine; ++k) {
        const float mu = (k + 0.5f) / kFine;
        const GgxAlbedo v = Lookup(mu, static_cast<float>(r));
        e += v.e * mu;
        e_s += v.e_s * mu;
      }
      average[j] = {static_cast<float>(2.0 * e / kFine), static_cast<float>(2.0 * e_s / kFine),
                    0.0f};
    }
  }

  GgxAlbedo Lookup(float mu, float roughness) const {
    const float x = std::clamp(mu, 0.0f, 1.0f) * (kMu - 1);
    const float y = std::clamp(roughness, 0.0f, 1.0f) * (kRoughness - 1);
    const int i = std::min(static_cast<int>(x), kMu - 2);
    const int j = std::min(static_cast<int>(y), kRoughness - 2);
    const float fx = x - i, fy = y - j;
    const auto lerp2 = [&](float GgxAlbedo::*field) {
      const float a = node[j * kMu + i].*field * (1 - fx) + node[j * kMu + i + 1].*field * fx;
      const float b =
          node[(j + 1) * kMu + i].*field * (1 - fx) + node[(j + 1) * kMu + i + 1].*field * fx;
      return a * (1 - fy) + b * fy;
    };
    return {lerp2(&GgxAlbedo::e), lerp2(&GgxAlbedo::e_s), lerp2(&GgxAlbedo::e_c)};
  }

  GgxAlbedo Average(float roughness) const {
    const float y = std::clamp(roughness, 0.0f, 1.0f) * (kRoughness - 1);
    const int j = std::min(static_cast<int>(y), kRoughness - 2);
    const float fy = y - j;
    return {average[j].e * (1 - fy) + average[j + 1].e * fy,
            average[j].e_s * (1 - fy) + average[j + 1].e_s * fy, 0.0f};
  }
};

const AlbedoTables& Tables() {
  static const AlbedoTables tables;
  return tables;
}

// Kulla-Conty's Fresnel of the multiple-scattering lobe for Schlick's F0.
float MultipleScatteringFresnel(float f0, float e_avg) {
  const float f_avg = f0 + (1.0f - f0) / 21.0f;
  return f_avg * f_avg * e_avg / (1.0f - f_avg * (1.0f - e_avg));
}

// 1 / (pi (1 - average)), or 0 when the lobe it normalises has (almost) no energy.
float LobeNorm(float average) {
  return 1.0f - average > 1e-4f ? 1.0f / (kPi * (1.0f - average)) : 0.0f;
}

float Luminance(const Eigen::Vector3f& rgb) {
  return 0.2126f * rgb.x() + 0.7152f * rgb.y() + 0.0722f * rgb.z();
}

void CheckRange(float value, float lo, float hi, const char* key) {
  if (!(std::isfinite(value) && value >= lo && value <= hi)) {
    throw OptionError(key, "must be within [" + std::to_string(lo) + ", " + std::to_string(hi) +
                               "], got " + std::to_string(value));
  }
}

}  // namespace

void PbrMaterial::Check() const {
  for (int c = 0; c < 3; ++c) CheckRange(base_color[c], 0.0f, 1.0f, "base_color");
  CheckRange(metallic, 0.0f, 1.0f, "metallic");
  CheckRange(roughness, 0.0f, 1.0f, "roughness");
  CheckRange(anisotropy, -1.0f, 1.0f, "anisotropy");
  if (!std::isfinite(anisotropy_rotation)) {
    throw OptionError("anisotropy_rotation", "must be finite");
  }
  CheckRange(clearcoat, 0.0f, 1.0f, "clearcoat");
  CheckRange(clearcoat_roughness, 0.0f, 1.0f, "clearcoat_roughness");
  CheckRange(specular, 0.0f, 1.0f, "specular");
  for (int c = 0; c < 3; ++c) {
    if (!(std::isfinite(emission[c]) && emission[c] >= 0.0f)) {
      throw OptionError("emission", "must be finite and >= 0, got " + std::to_string(emission[c]));
    }
  }
}

float GgxD(const Eigen::Vector3f& h, float alpha_x, float alpha_y) {
  return D(h, alpha_x, alpha_y);
}
float SmithLambda(const Eigen::Vector3f& w, float alpha_x, float alpha_y) {
  return Lambda(w, alpha_x, alpha_y);
}
float SmithG1(const Eigen::Vector3f& w, float alpha_x, float alpha_y) {
  return G1(w, alpha_x, alpha_y);
}
float SmithG2(const Eigen::Vector3f& wo, const Eigen::Vector3f& wi, float alpha_x, float alpha_y) {
  return G2(wo, wi, alpha_x, alpha_y);
}
Eigen::Vector3f SampleGgxVisibleNormal(const Eigen::Vector3f& wo, float alpha_x, float alpha_y,
                                       float u1, float u2) {
  return VisibleNormal(wo, alpha_x, alpha_y, u1, u2);
}

float GgxReflectionPdf(const Eigen::Vector3f& wo, const Eigen::Vector3f& wi, float alpha_x,
                       float alpha_y) {
  if (wo.z() <= 0.0f) return 0.0f;
  const Eigen::Vector3f sum = wo + wi;
  const float len = sum.norm();
  if (!(len > 1e-6f)) return 0.0f;
  const Eigen::Vector3f h = sum / len;
  return G1(wo, alpha_x, alpha_y) * D(h, alpha_x, alpha_y) / (4.0f * wo.z());
}

Eigen::Vector3f FresnelSchlick(const Eigen::Vector3f& f0, float cos_theta) {
  const float w = Pow5(1.0f - std::clamp(cos_theta, 0.0f, 1.0f));
  return f0 + (Eigen::Vector3f::Ones() - f0) * w;
}

float FresnelDielectric(float cos_theta, float eta) { return Dielectric(cos_theta, eta); }

GgxAlbedo GgxDirectionalAlbedo(float mu, float roughness) { return Tables().Lookup(mu, roughness); }
GgxAlbedo GgxAverageAlbedo(float roughness) { return Tables().Average(roughness); }

PbrBsdf::PbrBsdf(const PbrMaterial& material) : material_(material) {
  material_.Check();
  const PbrMaterial& m = material_;
  cos_rot_ = std::cos(m.anisotropy_rotation);
  sin_rot_ = std::sin(m.anisotropy_rotation);
  const float alpha = m.roughness * m.roughness;
  ax_ = std::max(alpha * (1.0f + m.anisotropy), kMinAlpha);
  ay_ = std::max(alpha * (1.0f - m.anisotropy), kMinAlpha);
  alpha_coat_ = std::max(m.clearcoat_roughness * m.clearcoat_roughness, kMinAlpha);
  // An anisotropic lobe's albedo is close to the isotropic one's of the same mean square
  // slope, alpha^2 = (ax^2 + ay^2) / 2 (within 0.02 at normal incidence, 0.06 at grazing
  // angles for anisotropy 0.7..0.9; the geometric mean sqrt(ax ay) is off by 0.16..0.45).
  table_roughness_ = std::sqrt(std::sqrt(0.5f * (ax_ * ax_ + ay_ * ay_)));

  f0_ = (1.0f - m.metallic) * Eigen::Vector3f::Constant(m.specular) + m.metallic * m.base_color;
  diffuse_ = (1.0f - m.metallic) * m.base_color;
  const GgxAlbedo avg = GgxAverageAlbedo(table_roughness_);
  e_avg_ = avg.e;
  es_avg_ = avg.e_s;
  ms_norm_ = LobeNorm(e_avg_);
  f_ms_dielectric_ = MultipleScatteringFresnel(m.specular, e_avg_);
  for (int c = 0; c < 3; ++c) {
    f_ms_[c] = (1.0f - m.metallic) * f_ms_dielectric_ +
               m.metallic * MultipleScatteringFresnel(m.base_color[c], e_avg_);
  }
  // E_d,avg: E_d(mu) is linear in the tables' E and E_s, so its average is theirs.
  const float ed_avg =
      m.specular * (e_avg_ - es_avg_) + es_avg_ + (1.0f - e_avg_) * f_ms_dielectric_;
  diffuse_norm_ = LobeNorm(ed_avg);
}

float PbrBsdf::DielectricAlbedo(float mu) const {
  const GgxAlbedo a = GgxDirectionalAlbedo(mu, table_roughness_);
  return material_.specular * (a.e - a.e_s) + a.e_s + (1.0f - a.e) * f_ms_dielectric_;
}

Eigen::Vector3f PbrBsdf::ToTangent(const Eigen::Vector3f& w) const {
  return {cos_rot_ * w.x() + sin_rot_ * w.y(), -sin_rot_ * w.x() + cos_rot_ * w.y(), w.z()};
}

Eigen::Vector3f PbrBsdf::FromTangent(const Eigen::Vector3f& w) const {
  return {cos_rot_ * w.x() - sin_rot_ * w.y(), sin_rot_ * w.x() + cos_rot_ * w.y(), w.z()};
}

Eigen::Vector3f PbrBsdf::EvalTangent(const Eigen::Vector3f& wo, const Eigen::Vector3f& wi) const {
  const float mu_o = wo.z(), mu_i = wi.z();
  if (mu_o <= 0.0f || mu_i <= 0.0f) return Eigen::Vector3f::Zero();
  const Eigen::Vector3f h = (wo + wi).normalized();
  const float oh = std::clamp(wo.dot(h), 0.0f, 1.0f);

  const float spec = D(h, ax_, ay_) * G2(wo, wi, ax_, ay_) / (4.0f * mu_o);
  Eigen::Vector3f f = FresnelSchlick(f0_, oh) * spec;

  const GgxAlbedo ao = GgxDirectionalAlbedo(mu_o, table_roughness_);
  const GgxAlbedo ai = GgxDirectionalAlbedo(mu_i, table_roughness_);
  f += f_ms_ * ((1.0f - ao.e) * (1.0f - ai.e) * ms_norm_ * mu_i);
  if (diffuse_norm_ > 0.0f) {
    const auto dielectric = [&](const GgxAlbedo& a) {
      return material_.specular * (a.e - a.e_s) + a.e_s + (1.0f - a.e) * f_ms_dielectric_;
    };
    f += diffuse_ * ((1.0f - dielectric(ao)) * (1.0f - dielectric(ai)) * diffuse_norm_ * mu_i);
  }

  const float c = material_.clearcoat;
  if (c > 0.0f) {
    const float e_c = GgxDirectionalAlbedo(mu_o, material_.clearcoat_roughness).e_c;
    f *= 1.0f - c * e_c;
    const float coat =
        D(h, alpha_coat_, alpha_coat_) * G2(wo, wi, alpha_coat_, alpha_coat_) / (4.0f * mu_o);
    f += Eigen::Vector3f::Constant(c * Dielectric(oh, kClearcoatIor) * coat);
  }
  return f;
}

PbrBsdf::Lobes PbrBsdf::LobeProbabilities(float mu_o) const {
  const GgxAlbedo a = GgxDirectionalAlbedo(mu_o, table_roughness_);
  const float through_coat =
      1.0f - material_.clearcoat * GgxDirectionalAlbedo(mu_o, material_.clearcoat_roughness).e_c;
  const float spec = through_coat * (Luminance(f0_) * (a.e - a.e_s) + a.e_s);
  const float ms = (1.0f - a.e) * Luminance(f_ms_);
  const float diffuse =
      diffuse_norm_ > 0.0f ? Luminance(diffuse_) * (1.0f - DielectricAlbedo(mu_o)) : 0.0f;
  const float cosine = through_coat * (ms + diffuse);
  const float coat = material_.clearcoat > 0.0f ? 1.0f - through_coat : 0.0f;
  const float sum = spec + cosine + coat;
  Lobes lobes;
  if (!(sum > 0.0f)) return lobes;  // black: the cosine lobe alone
  lobes.spec = spec / sum;
  lobes.coat = coat / sum;
  lobes.cosine = std::max(0.0f, 1.0f - lobes.spec - lobes.coat);
  return lobes;
}

float PbrBsdf::PdfTangent(const Eigen::Vector3f& wo, const Eigen::Vector3f& wi) const {
  if (wo.z() <= 0.0f) return 0.0f;
  const Lobes lobes = LobeProbabilities(wo.z());
  float pdf = lobes.cosine * std::max(0.0f, wi.z()) / kPi;
  if (lobes.spec > 0.0f) pdf += lobes.spec * GgxReflectionPdf(wo, wi, ax_, ay_);
  if (lobes.coat > 0.0f) pdf += lobes.coat * GgxReflectionPdf(wo, wi, alpha_coat_, alpha_coat_);
  return pdf;
}

Eigen::Vector3f PbrBsdf::Eval(const Eigen::Vector3f& wo, const Eigen::Vector3f& wi) const {
  return EvalTangent(ToTangent(wo), ToTangent(wi));
}

float PbrBsdf::Pdf(const Eigen::Vector3f& wo, const Eigen::Vector3f& wi) const {
  return PdfTangent(ToTangent(wo), ToTangent(wi));
}

BsdfSample PbrBsdf::Sample(const Eigen::Vector3f& wo_world, float u1, float u2, float u3) const {
  BsdfSample s;
  const Eigen::Vector3f wo = ToTangent(wo_world);
  if (wo.z() <= 0.0f) return s;
  const Lobes lobes = LobeProbabilities(wo.z());
  Eigen::Vector3f wi;
  if (u3 < lobes.spec || u3 < lobes.spec + lobes.coat) {
    const bool spec = u3 < lobes.spec;
    const float ax = spec ? ax_ : alpha_coat_, ay = spec ? ay_ : alpha_coat_;
    const Eigen::Vector3f h = VisibleNormal(wo, ax, ay, u1, u2);
    wi = (2.0f * wo.dot(h) * h - wo).normalized();
  } else {
    const float r = std::sqrt(u1), phi = 2.0f * kPi * u2;
    wi =
        Eigen::Vector3f(r * std::cos(phi), r * std::sin(phi), std::sqrt(std::max(0.0f, 1.0f - u1)));
  }
  // Through the public functions, so that the sample is exactly Eval's and Pdf's of s.wi.
  s.wi = FromTangent(wi);
  s.value = Eval(wo_world, s.wi);
  s.pdf = Pdf(wo_world, s.wi);
  return s;
}

Eigen::Vector3f PbrBsdf::Albedo(const Eigen::Vector3f& wo_world) const {
  const float mu_o = wo_world.z();
  if (mu_o <= 0.0f) return Eigen::Vector3f::Zero();
  const GgxAlbedo a = GgxDirectionalAlbedo(mu_o, table_roughness_);
  Eigen::Vector3f albedo =
      f0_ * (a.e - a.e_s) + Eigen::Vector3f::Constant(a.e_s) + f_ms_ * (1.0f - a.e);
  if (diffuse_norm_ > 0.0f) albedo += diffuse_ * (1.0f - DielectricAlbedo(mu_o));
  const float c = material_.clearcoat;
  if (c > 0.0f) {
    const float e_c = GgxDirectionalAlbedo(mu_o, material_.clearcoat_roughness).e_c;
    albedo = albedo * (1.0f - c * e_c) + Eigen::Vector3f::Constant(c * e_c);
  }
  return albedo;
}

}  // namespace sparksim
