// The glTF BRDF against known answers: GGX's D and visible normals integrate to 1; the white
// furnace (a white diffuse and a white rough metal under a uniform unit sky reflect 1 at every
// view angle, by quadrature and by importance sampling); reciprocity; no dielectric reflects
// more than it receives; Sample, Pdf and Eval agree with each other and with the quadrature;
// the exact Fresnel at known angles; Check() names the field.
#include "sparksim/shading/bsdf.h"

#include <cmath>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "sparksim/geometry/option_error.h"
#include "sparksim/geometry/random.h"

namespace sparksim {
namespace {

constexpr double kPi = std::numbers::pi;

Eigen::Vector3f Spherical(double theta, double phi) {
  return Eigen::Vector3d(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi),
                         std::cos(theta))
      .cast<float>();
}

// wo at `deg` from the normal, in the xz plane (or at azimuth phi).
Eigen::Vector3f View(double deg, double phi = 0.0) { return Spherical(deg * kPi / 180.0, phi); }

// The integral of g(w) over the hemisphere (or the sphere) by the midpoint rule in (theta,
// phi): deterministic, independent of the sampling code. g returns an Eigen::Vector3d by value
// (an Eigen expression of a temporary would dangle).
template <typename G>
Eigen::Vector3d Quadrature(G g, int n_theta = 200, int n_phi = 400, bool sphere = false) {
  const double theta_max = sphere ? kPi : 0.5 * kPi;
  const double dt = theta_max / n_theta, dp = 2.0 * kPi / n_phi;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int i = 0; i < n_theta; ++i) {
    const double theta = (i + 0.5) * dt;
    for (int j = 0; j < n_phi; ++j) {
      sum += g(Spherical(theta, (j + 0.5) * dp)) * std::sin(theta);
    }
  }
  return sum * dt * dp;
}

Eigen::Vector3d QuadratureAlbedo(const PbrBsdf& bsdf, const Eigen::Vector3f& wo) {
  return Quadrature([&](const Eigen::Vector3f& wi) -> Eigen::Vector3d {
    return bsdf.Eval(wo, wi).cast<double>();
  });
}

// The mean of Eval / pdf over n Sample draws: (u1, u2) jittered on a sqrt(n) x sqrt(n) grid,
// u3 random, a fixed seed.
Eigen::Vector3d SampledAlbedo(const PbrBsdf& bsdf, const Eigen::Vector3f& wo, int side,
                              std::uint64_t seed = 1) {
  CounterRng rng(seed, 0, "bsdf_test");
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (int a = 0; a < side; ++a) {
    for (int b = 0; b < side; ++b) {
      const float u1 = static_cast<float>((a + rng.Uniform()) / side);
      const float u2 = static_cast<float>((b + rng.Uniform()) / side);
      const BsdfSample s = bsdf.Sample(wo, u1, u2, static_cast<float>(rng.Uniform()));
      EXPECT_GT(s.pdf, 0.0f);
      if (s.pdf > 0.0f) sum += s.value.cast<double>() / s.pdf;
    }
  }
  return sum / (static_cast<double>(side) * side);
}

PbrMaterial WhiteDiffuse() {
  PbrMaterial m;
  m.base_color = Eigen::Vector3f::Ones();
  m.metallic = 0.0f;
  m.specular = 0.0f;
  m.roughness = 0.5f;
  return m;
}

PbrMaterial WhiteMetal(float roughness) {
  PbrMaterial m;
  m.base_color = Eigen::Vector3f::Ones();
  m.metallic = 1.0f;
  m.roughness = roughness;
  return m;
}

const std::vector<double> kViewDeg = {0.0, 20.0, 40.0, 60.0, 70.0, 80.0};

TEST(BsdfGgx, DistributionIntegratesToOne) {
  // The integral of D(h) cos(theta_h) over the hemisphere is 1 (the projected microfacet area
  // is the macro surface's), isotropic and anisotropic; the grid resolves lobes of alpha 0.1.
  for (const auto& [ax, ay] : std::vector<std::pair<float, float>>{
           {0.1f, 0.1f}, {0.5f, 0.5f}, {1.0f, 1.0f}, {0.1f, 0.5f}, {0.8f, 0.15f}}) {
    const double integral = Quadrature(
                                [&](const Eigen::Vector3f& h) -> Eigen::Vector3d {
                                  return Eigen::Vector3d::Constant(GgxD(h, ax, ay) * h.z());
                                },
                                4000, 256)
                                .x();
    EXPECT_NEAR(integral, 1.0, 0.005) << "alpha " << ax << ", " << ay;
  }
}

TEST(BsdfGgx, VisibleNormalsIntegrateToOne) {
  // Smith's G1 is what makes the visible normals a distribution: integral of G1(wo)
  // max(0, wo.h) D(h) / wo.z over h = 1 for every wo (a wrong Lambda misses this).
  for (const auto& [ax, ay] :
       std::vector<std::pair<float, float>>{{0.2f, 0.2f}, {0.7f, 0.7f}, {0.15f, 0.6f}}) {
    for (double deg : {0.0, 45.0, 80.0}) {
      for (double phi : {0.0, 1.0}) {
        const Eigen::Vector3f wo = View(deg, phi);
        const double integral =
            Quadrature(
                [&](const Eigen::Vector3f& h) -> Eigen::Vector3d {
                  return Eigen::Vector3d::Constant(SmithG1(wo, ax, ay) * std::max(0.0f, wo.dot(h)) *
                                                   GgxD(h, ax, ay) / wo.z());
                },
                1500, 128)
                .x();
        EXPECT_NEAR(integral, 1.0, 0.005) << "alpha " << ax << ", " << ay << " view " << deg;
      }
    }
  }
}

TEST(BsdfGgx, VisibleNormalSamplesFollowTheirDensity) {
  // The mean of a smooth function of the sampled normal equals its integral against the
  // density G1 max(0, wo.h) D / wo.z: here E[h.z] and E[h.x].
  const float ax = 0.4f, ay = 0.25f;
  const Eigen::Vector3f wo = View(60.0, 0.3);
  const auto density = [&](const Eigen::Vector3f& h) {
    return SmithG1(wo, ax, ay) * std::max(0.0f, wo.dot(h)) * GgxD(h, ax, ay) / wo.z();
  };
  const Eigen::Vector3d expected = Quadrature(
      [&](const Eigen::Vector3f& h) -> Eigen::Vector3d {
        return Eigen::Vector3d(h.x(), h.z(), 1.0) * density(h);
      },
      2000, 512);
  CounterRng rng(7, 0, "vndf");
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  const int n = 200000;
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3f h = SampleGgxVisibleNormal(wo, ax, ay, static_cast<float>(rng.Uniform()),
                                                     static_cast<float>(rng.Uniform()));
    EXPECT_NEAR(h.norm(), 1.0f, 1e-5f);
    mean += Eigen::Vector3d(h.x(), h.z(), 1.0);
  }
  mean /= n;
  EXPECT_NEAR(mean.x(), expected.x(), 2e-3);
  EXPECT_NEAR(mean.y(), expected.y(), 2e-3);
}

TEST(BsdfFresnel, ExactDielectricAtKnownAngles) {
  EXPECT_NEAR(FresnelDielectric(1.0f, 1.5f), 0.04f, 1e-6f);  // ((1.5 - 1) / (1.5 + 1))^2
  // 45 deg: sin t = sin 45 / 1.5; (rs^2 + rp^2) / 2 = (0.092018 + 0.008462) / 2.
  EXPECT_NEAR(FresnelDielectric(std::sqrt(0.5f), 1.5f), 0.0502399f, 1e-5f);
  EXPECT_NEAR(FresnelDielectric(0.0f, 1.5f), 1.0f, 1e-6f);
  const Eigen::Vector3f f0(0.04f, 0.5f, 1.0f);
  EXPECT_TRUE(FresnelSchlick(f0, 1.0f).isApprox(f0));
  EXPECT_TRUE(FresnelSchlick(f0, 0.0f).isApprox(Eigen::Vector3f::Ones()));
  EXPECT_NEAR(FresnelSchlick(f0, 0.5f).x(), 0.04f + 0.96f / 32.0f, 1e-6f);
}

TEST(BsdfFurnace, WhiteDiffuseReflectsOneByQuadrature) {
  // Base 1, metallic 0, specular 0 (F0 = 0, Schlick's grazing reflection still there): the
  // specular layer's albedo plus the diffuse beneath it is 1 at every view angle.
  for (float roughness : {0.3f, 0.6f, 1.0f}) {
    PbrMaterial m = WhiteDiffuse();
    m.roughness = roughness;
    const PbrBsdf bsdf(m);
    for (double deg : kViewDeg) {
      const Eigen::Vector3d a = QuadratureAlbedo(bsdf, View(deg));
      EXPECT_NEAR(a.x(), 1.0, 0.01) << "roughness " << roughness << " view " << deg;
      EXPECT_NEAR(a.z(), a.x(), 1e-6);
    }
  }
}

TEST(BsdfFurnace, WhiteRoughMetalReflectsOneByQuadrature) {
  // F0 = 1: without the multiple-scattering lobe a metal of roughness 1 reflects 0.31 at
  // normal incidence (GgxDirectionalAlbedo); with it, 1.
  for (float roughness : {0.3f, 0.6f, 1.0f}) {
    const PbrBsdf bsdf(WhiteMetal(roughness));
    for (double deg : kViewDeg) {
      const Eigen::Vector3d a = QuadratureAlbedo(bsdf, View(deg));
      EXPECT_NEAR(a.x(), 1.0, 0.01) << "roughness " << roughness << " view " << deg;
      EXPECT_NEAR(a.x(), bsdf.Albedo(View(deg)).x(), 0.01);
    }
  }
  EXPECT_NEAR(GgxDirectionalAlbedo(1.0f, 1.0f).e, 0.307, 0.005);
}

TEST(BsdfFurnace, WhiteMaterialsReflectOneByImportanceSampling) {
  std::vector<PbrMaterial> materials = {WhiteDiffuse(), WhiteMetal(0.3f), WhiteMetal(0.6f),
                                        WhiteMetal(1.0f)};
  PbrMaterial coated = WhiteDiffuse();  // a coat over a white base still reflects 1
  coated.clearcoat = 1.0f;
  coated.clearcoat_roughness = 0.2f;
  materials.push_back(coated);
  for (const PbrMaterial& m : materials) {
    const PbrBsdf bsdf(m);
    for (double deg : kViewDeg) {
      const Eigen::Vector3d a = SampledAlbedo(bsdf, View(deg), 128);
      EXPECT_NEAR(a.x(), 1.0, 0.01) << "metallic " << m.metallic << " roughness " << m.roughness
                                    << " clearcoat " << m.clearcoat << " view " << deg;
    }
  }
}

TEST(BsdfFurnace, AnisotropicMetalIsCloseToOne) {
  // The anisotropic lobe's compensation uses the isotropic table at the same mean square slope:
  // approximate, as the table has no azimuth. Measured for anisotropy 0.7 at roughness 0.6:
  // 0.999..1.016 up to 40 deg; beyond, 0.876 (80 deg, across the anisotropy direction) to
  // 1.049 (70 deg, along it). These bounds pin that, not the 1 % of the isotropic lobe.
  PbrMaterial m = WhiteMetal(0.6f);
  m.anisotropy = 0.7f;
  m.anisotropy_rotation = 0.4f;
  const PbrBsdf bsdf(m);
  for (double deg : kViewDeg) {
    for (double phi : {0.4, 1.2, 0.4 + 0.5 * kPi}) {  // along, between, across
      const double a = QuadratureAlbedo(bsdf, View(deg, phi)).x();
      EXPECT_NEAR(a, 1.0, deg <= 40.0 ? 0.02 : 0.13) << "view " << deg << " azimuth " << phi;
    }
  }
}

TEST(BsdfReciprocity, UncoatedMaterialsAreReciprocal) {
  // f(wo, wi) = f(wi, wo); Eval carries cos(theta_i), so compare Eval / mu_i.
  std::vector<PbrMaterial> materials;
  PbrMaterial m;
  m.base_color = {0.7f, 0.3f, 0.1f};
  for (float metallic : {0.0f, 0.4f, 1.0f}) {
    for (float roughness : {0.2f, 0.5f, 0.9f}) {
      m.metallic = metallic;
      m.roughness = roughness;
      m.anisotropy = metallic > 0.5f ? -0.6f : 0.0f;
      m.anisotropy_rotation = 0.3f;
      materials.push_back(m);
    }
  }
  CounterRng rng(3, 0, "reciprocity");
  for (const PbrMaterial& mat : materials) {
    const PbrBsdf bsdf(mat);
    for (int k = 0; k < 500; ++k) {
      const Eigen::Vector3f wo = Spherical(std::acos(rng.Uniform(0.05, 1.0)), rng.Uniform(0, 7));
      const Eigen::Vector3f wi = Spherical(std::acos(rng.Uniform(0.05, 1.0)), rng.Uniform(0, 7));
      const Eigen::Vector3f f_oi = bsdf.Eval(wo, wi) / wi.z();
      const Eigen::Vector3f f_io = bsdf.Eval(wi, wo) / wo.z();
      for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(f_oi[c], f_io[c], 1e-5f * std::max(f_oi[c], 1e-3f))
            << "metallic " << mat.metallic << " roughness " << mat.roughness;
      }
    }
  }
}

TEST(BsdfReciprocity, ClearcoatIsNotReciprocal) {
  // The coat attenuates the base by its albedo at wo only (as glTF): swapping the directions
  // of a grazing view and a normal light changes f.
  PbrMaterial m = WhiteDiffuse();
  m.clearcoat = 1.0f;
  const PbrBsdf bsdf(m);
  const Eigen::Vector3f wo = View(80.0), wi = View(10.0, 2.0);
  EXPECT_GT(std::abs(bsdf.Eval(wo, wi).x() / wi.z() - bsdf.Eval(wi, wo).x() / wo.z()), 1e-3f);
}

TEST(BsdfEnergy, DielectricsNeverReflectMoreThanTheyReceive) {
  // Albedo <= 1 at every angle: by quadrature where the grid resolves the lobe (roughness >=
  // 0.3) and by importance sampling everywhere (+ 1 % for its noise).
  for (float specular : {0.04f, 0.3f, 1.0f}) {
    for (float roughness : {0.05f, 0.3f, 0.7f, 1.0f}) {
      PbrMaterial m;
      m.base_color = Eigen::Vector3f::Ones();
      m.specular = specular;
      m.roughness = roughness;
      const PbrBsdf bsdf(m);
      for (double deg : {0.0, 30.0, 60.0, 75.0, 85.0}) {
        const Eigen::Vector3f wo = View(deg);
        if (roughness >= 0.3f) {
          EXPECT_LE(QuadratureAlbedo(bsdf, wo).maxCoeff(), 1.003)
              << "specular " << specular << " roughness " << roughness << " view " << deg;
        }
        EXPECT_LE(SampledAlbedo(bsdf, wo, 48).maxCoeff(), 1.01)
            << "specular " << specular << " roughness " << roughness << " view " << deg;
        EXPECT_LE(bsdf.Albedo(wo).maxCoeff(), 1.0f + 1e-5f);
      }
    }
  }
}

TEST(BsdfSampling, SampleAgreesWithPdfAndEval) {
  PbrMaterial m;
  m.base_color = {0.9f, 0.5f, 0.2f};
  m.metallic = 0.3f;
  m.roughness = 0.4f;
  m.anisotropy = 0.5f;
  m.anisotropy_rotation = 1.1f;
  m.clearcoat = 0.7f;
  m.clearcoat_roughness = 0.1f;
  const PbrBsdf bsdf(m);
  CounterRng rng(11, 0, "sample_pdf");
  int below = 0;
  for (int k = 0; k < 2000; ++k) {
    const Eigen::Vector3f wo = Spherical(std::acos(rng.Uniform(0.02, 1.0)), rng.Uniform(0, 7));
    const BsdfSample s =
        bsdf.Sample(wo, static_cast<float>(rng.Uniform()), static_cast<float>(rng.Uniform()),
                    static_cast<float>(rng.Uniform()));
    ASSERT_GT(s.pdf, 0.0f);
    EXPECT_NEAR(s.wi.norm(), 1.0f, 1e-5f);
    EXPECT_EQ(s.pdf, bsdf.Pdf(wo, s.wi));
    EXPECT_EQ(s.value, bsdf.Eval(wo, s.wi));
    if (s.wi.z() <= 0.0f) {
      ++below;
      EXPECT_EQ(s.value, Eigen::Vector3f::Zero());
    }
  }
  EXPECT_GT(below, 0);  // grazing views reflect some visible normals below the horizon
  EXPECT_EQ(bsdf.Sample(View(100.0), 0.5f, 0.5f, 0.5f).pdf, 0.0f);
  EXPECT_EQ(bsdf.Eval(View(30.0), View(95.0)), Eigen::Vector3f::Zero());
}

TEST(BsdfSampling, PdfIntegratesToOneOverTheSphere) {
  // A Monte Carlo estimate (uniform directions on the sphere, jittered on a 512 x 512 grid in
  // (cos theta, phi), a fixed seed) of the integral of Pdf over wi.
  std::vector<PbrMaterial> materials = {WhiteDiffuse(), WhiteMetal(0.3f), WhiteMetal(1.0f)};
  PbrMaterial mixed;
  mixed.base_color = {0.2f, 0.6f, 0.9f};
  mixed.metallic = 0.5f;
  mixed.roughness = 0.35f;
  mixed.anisotropy = -0.5f;
  mixed.clearcoat = 0.5f;
  mixed.clearcoat_roughness = 0.3f;
  materials.push_back(mixed);
  for (const PbrMaterial& m : materials) {
    const PbrBsdf bsdf(m);
    for (double deg : {0.0, 45.0, 80.0}) {
      const Eigen::Vector3f wo = View(deg, 0.5);
      CounterRng rng(5, 0, "pdf_sphere");
      const int side = 512;
      double sum = 0.0;
      for (int a = 0; a < side; ++a) {
        for (int b = 0; b < side; ++b) {
          const double z = 1.0 - 2.0 * (a + rng.Uniform()) / side;
          const double phi = 2.0 * kPi * (b + rng.Uniform()) / side;
          const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
          const Eigen::Vector3f wi =
              Eigen::Vector3d(r * std::cos(phi), r * std::sin(phi), z).cast<float>();
          sum += bsdf.Pdf(wo, wi);
        }
      }
      EXPECT_NEAR(4.0 * kPi * sum / (side * side), 1.0, 0.01)
          << "metallic " << m.metallic << " roughness " << m.roughness << " view " << deg;
    }
  }
}

TEST(BsdfSampling, SampledWeightsAverageToTheQuadratureAlbedo) {
  PbrMaterial red_plastic;
  red_plastic.base_color = {0.8f, 0.1f, 0.05f};
  red_plastic.roughness = 0.4f;
  PbrMaterial gold;
  gold.base_color = {1.0f, 0.78f, 0.34f};
  gold.metallic = 1.0f;
  gold.roughness = 0.5f;
  PbrMaterial car_paint = red_plastic;
  car_paint.metallic = 0.5f;
  car_paint.clearcoat = 1.0f;
  car_paint.clearcoat_roughness = 0.3f;
  PbrMaterial brushed = gold;
  brushed.anisotropy = 0.8f;
  for (const PbrMaterial& m : {red_plastic, gold, car_paint, brushed}) {
    const PbrBsdf bsdf(m);
    for (double deg : {0.0, 50.0, 75.0}) {
      const Eigen::Vector3f wo = View(deg, 0.7);
      const Eigen::Vector3d quadrature = QuadratureAlbedo(bsdf, wo);
      const Eigen::Vector3d sampled = SampledAlbedo(bsdf, wo, 128);
      for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(sampled[c], quadrature[c], 0.01 * std::max(quadrature[c], 0.05))
            << "metallic " << m.metallic << " clearcoat " << m.clearcoat << " view " << deg;
      }
      // The tables' prediction, exact up to their error for the isotropic materials.
      if (m.anisotropy == 0.0f) {
        EXPECT_TRUE(bsdf.Albedo(wo).cast<double>().isApprox(quadrature, 0.01));
      }
    }
  }
}

TEST(BsdfMaterial, CheckNamesTheField) {
  const auto key_of = [](const PbrMaterial& m) -> std::string {
    try {
      m.Check();
    } catch (const OptionError& e) {
      return e.key();
    }
    return "";
  };
  EXPECT_EQ(key_of(PbrMaterial{}), "");
  PbrMaterial m;
  m.roughness = 1.5f;
  EXPECT_EQ(key_of(m), "roughness");
  m = {};
  m.base_color.y() = -0.1f;
  EXPECT_EQ(key_of(m), "base_color");
  m = {};
  m.metallic = std::nanf("");
  EXPECT_EQ(key_of(m), "metallic");
  m = {};
  m.anisotropy = -1.2f;
  EXPECT_EQ(key_of(m), "anisotropy");
  m = {};
  m.clearcoat_roughness = 2.0f;
  EXPECT_EQ(key_of(m), "clearcoat_roughness");
  m = {};
  m.specular = -0.01f;
  EXPECT_EQ(key_of(m), "specular");
  m = {};
  m.emission.x() = -1.0f;
  EXPECT_EQ(key_of(m), "emission");
  m = {};
  m.clearcoat = 1.1f;
  EXPECT_THROW(PbrBsdf{m}, std::invalid_argument);
}

}  // namespace
}  // namespace sparksim
