// The renderer's physically based shading model (sparksim/render/pbr_shading.h) against known
// answers: its sun term is the BRDF's Eval, a white furnace (white spheres under a uniform
// sky) renders at the sky's radiance, a plate lit by the sun alone renders at f cos E_sun
// (E_sun = pi sun_radiance; the flat model's Lambert plate at albedo sun_radiance cos, the
// same for a Lambertian BRDF), a flat render does not see the model's fields, and the labels
// of a frame do not depend on its shading.
#include "sparksim/render/pbr_shading.h"

#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "sparksim/asset/asset.h"
#include "sparksim/io/camera_io.h"
#include "sparksim/io/labels_json.h"
#include "sparksim/render/frame.h"
#include "sparksim/render/renderer.h"
#include "sparksim/render/sky_light.h"
#include "sparksim/scene/scenario.h"
#include "sparksim/sensor/sensor.h"
#include "sparksim/shading/bsdf.h"
#include "test_lighting.h"
#include "test_meshes.h"

namespace sparksim {
namespace {

constexpr float kPi = std::numbers::pi_v<float>;

ShadingMaterial Material(const Eigen::Vector3f& base, float metallic, float roughness,
                         float f0 = 0.04f, float clearcoat = 0.0f, float coat_roughness = 0.0f) {
  ShadingMaterial m = ShadingMaterial::FromPbr(base, f0, roughness, metallic);
  m.clearcoat = clearcoat;
  m.clearcoat_roughness = coat_roughness;
  return m;
}

PbrMaterial BsdfMaterial(const ShadingMaterial& m) {
  PbrMaterial p;
  p.base_color = m.base_color;
  p.metallic = m.metallic;
  p.roughness = m.roughness;
  // Under a coat, the base's F0 against the coat (pbr_shading.h).
  p.specular = (1.0f - m.clearcoat) * m.f0 + m.clearcoat * CoatedSpecular(m.f0);
  p.clearcoat = m.clearcoat;
  p.clearcoat_roughness = m.clearcoat_roughness;
  return p;
}

TEST(PbrShadingTest, TheSunTermIsTheBsdfsEval) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  const std::vector<ShadingMaterial> materials = {
      Material({0.8f, 0.2f, 0.1f}, 0.0f, 0.5f),
      Material({0.9f, 0.6f, 0.3f}, 1.0f, 0.3f),
      Material({0.5f, 0.5f, 0.5f}, 0.4f, 0.9f, 0.06f),
      Material({0.7f, 0.04f, 0.04f}, 0.0f, 0.4f, 0.04f, 1.0f, 0.05f),
  };
  for (const ShadingMaterial& m : materials) {
    const PbrSurface s = PbrSurfaceOf(m);
    const PbrBsdf bsdf(BsdfMaterial(m));
    for (int k = 0; k < 200; ++k) {
      const auto direction = [&] {
        const float z = 0.05f + 0.95f * u(rng), phi = 2.0f * kPi * u(rng);
        const float r = std::sqrt(1.0f - z * z);
        return Eigen::Vector3f(r * std::cos(phi), r * std::sin(phi), z);
      };
      const Eigen::Vector3f wo = direction(), wi = direction();
      const Eigen::Vector3f h = (wo + wi).normalized();
      const Eigen::Vector3f expected = bsdf.Eval(wo, wi);
      const Eigen::Vector3f got = PbrDirect(s, wo.z(), wi.z(), h.z(), wo.dot(h));
      for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(got[c], expected[c], 1e-4f + 1e-4f * expected[c]) << k << " channel " << c;
      }
    }
  }
}

TEST(PbrShadingTest, AUniformSkyIsItsOwnIrradianceAndReflection) {
  Lighting l;
  l.shading = ShadingModel::kPbr;
  l.sun_radiance.setZero();
  l.sky_zenith = l.sky_horizon = l.ground_below_horizon = Eigen::Vector3f(0.2f, 0.5f, 1.0f);
  const SkyLight sky(l);
  for (const Eigen::Vector3f& d : {Eigen::Vector3f(0, 0, 1), Eigen::Vector3f(0.6f, 0, -0.8f),
                                   Eigen::Vector3f(0.48f, 0.6f, 0.64f)}) {
    EXPECT_TRUE(sky.IrradianceOverPi(d).isApprox(l.sky_zenith, 1e-3f));
    for (const float r : {0.0f, 0.05f, 0.3f, 0.5f, 1.0f}) {
      EXPECT_TRUE(sky.Prefiltered(d, r).isApprox(l.sky_zenith, 1e-4f)) << r;
    }
  }
}

// A camera at the origin looking along +x, 160 x 120 px.
CameraIntrinsics SmallCamera() {
  CameraIntrinsics in;
  in.width = 160;
  in.height = 120;
  in.fx = in.fy = 150.0;
  in.cx = 79.5;
  in.cy = 59.5;
  return in;
}

Eigen::Isometry3d LookAlongX(double height = 0.0) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = VehicleFromCamRotation(0.0, 0.0, 0.0);
  pose.translation() = Eigen::Vector3d(0.0, 0.0, height);
  return pose;
}

// Linear radiance per pixel (one photosite per pixel, exposure 1): photosites of every colour
// see the same grey.
RenderOptions LinearOptions() {
  RenderOptions o;
  o.exposure = 1.0f;
  o.photosites.per_pixel = 1;
  o.photosites.cx = 79.5f;
  o.photosites.cy = 59.5f;
  return o;
}

using testing::OneMaterial;

// The white furnace: white spheres under a sky of radiance L everywhere (no sun, no haze) are
// L within 1 % over their pixels away from the silhouette.
TEST(PbrShadingTest, WhiteSpheresUnderAUniformSkyAreTheSkysRadiance) {
  const CameraIntrinsics in = SmallCamera();
  const Camera camera(in);
  const RayTable rays(camera);
  TriangleMesh sphere;
  const Eigen::Vector3f centre(5.0f, 0.0f, 0.0f);
  testing::AddSphere(sphere, centre, 1.0f, 4);
  const World world(sphere, TriangleMesh{});
  Lighting l;
  l.shading = ShadingModel::kPbr;
  l.sun_radiance.setZero();
  const float radiance = 0.7f;
  l.sky_zenith = l.sky_horizon = l.ground_below_horizon = Eigen::Vector3f::Constant(radiance);
  l.haze_per_m = 0.0f;
  const double radius_px = in.fx / std::sqrt(25.0 - 1.0);
  struct Case {
    const char* name;
    ShadingMaterial material;
  };
  const std::vector<Case> cases = {
      {"white dielectric, roughness 0.5", Material(Eigen::Vector3f::Ones(), 0.0f, 0.5f)},
      {"white diffuse, f0 0", Material(Eigen::Vector3f::Ones(), 0.0f, 0.5f, 0.0f)},
      {"white metal, roughness 0.5", Material(Eigen::Vector3f::Ones(), 1.0f, 0.5f)},
      {"white metal, roughness 1.0", Material(Eigen::Vector3f::Ones(), 1.0f, 1.0f)},
      {"clear coat over white", Material(Eigen::Vector3f::Ones(), 0.0f, 0.4f, 0.04f, 1.0f, 0.05f)},
  };
  for (const Case& c : cases) {
    const RenderResult r =
        Render(world, rays, LookAlongX(), OneMaterial(c.material, sphere.triangles.size()), l,
               LinearOptions());
    double worst = 0.0, sum = 0.0;
    int n = 0;
    for (int y = 0; y < in.height; ++y) {
      for (int x = 0; x < in.width; ++x) {
        if (std::hypot(x - in.cx, y - in.cy) > 0.8 * radius_px) continue;
        ASSERT_TRUE(std::isfinite(r.depth.at(x, y))) << c.name;
        const double v = r.mosaic.at(x, y) / radiance;
        worst = std::max(worst, std::abs(v - 1.0));
        sum += v;
        ++n;
      }
    }
    ASSERT_GT(n, 1000);
    EXPECT_LT(worst, 0.01) << c.name << ": mean " << sum / n;
    std::cout << c.name << ": mean " << sum / n << ", worst |L / L_sky - 1| " << worst << "\n";
  }
}

// A plate lit by the sun alone (black sky and ground, no haze) seen from 1.5 m above it:
// the pbr model renders f(wo, wi) cos E_sun with E_sun = pi sun_radiance (PbrBsdf::Eval);
// the flat model a white plate at albedo sun_radiance cos theta_i, which is what a Lambertian
// BRDF gives, albedo E_sun cos / pi: both models share the convention.
TEST(PbrShadingTest, APlateInTheSunIsTheBrdfTimesTheSunsIrradiance) {
  const CameraIntrinsics in = SmallCamera();
  const Camera camera(in);
  const RayTable rays(camera);
  TriangleMesh plate;
  testing::AddGroundSquare(plate, 200.0f);
  const World world(plate, TriangleMesh{});
  const Eigen::Isometry3d world_from_cam = LookAlongX(1.5);
  Lighting l;
  l.sun_direction = Eigen::Vector3f(-0.3f, 0.4f, 0.8f).normalized();
  l.sun_radiance = Eigen::Vector3f(3.0f, 2.5f, 2.0f);
  l.sky_zenith = l.sky_horizon = l.ground_below_horizon = Eigen::Vector3f::Zero();
  l.ambient = 0.0f;
  l.haze_per_m = 0.0f;
  const float cos_i = l.sun_direction.z();
  for (const bool pbr : {false, true}) {
    for (const ShadingMaterial& m : {Material(Eigen::Vector3f(0.8f, 0.6f, 0.4f), 0.0f, 0.6f),
                                     Material(Eigen::Vector3f(0.9f, 0.7f, 0.5f), 1.0f, 0.4f)}) {
      ShadingMaterial material = m;
      if (!pbr) {  // the flat model's Lambert plate
        material.specular = 0.0f;
        if (m.metallic > 0.0f) continue;
      }
      l.shading = pbr ? ShadingModel::kPbr : ShadingModel::kFlat;
      const RenderResult r =
          Render(world, rays, world_from_cam, OneMaterial(material, plate.triangles.size()), l,
                 LinearOptions());
      const PbrBsdf bsdf(BsdfMaterial(material));
      double worst = 0.0;
      int n = 0;
      for (int y = 70; y < in.height; y += 3) {
        for (int x = 2; x < in.width; x += 3) {
          const Eigen::Vector3d ray = *camera.PixelRay(x, y);
          const Eigen::Vector3f d = (world_from_cam.linear() * ray).normalized().cast<float>();
          const int colour = MosaicColour(x, y);
          const float e = kPi * l.sun_radiance[colour];
          const float expected = pbr ? bsdf.Eval(-d, l.sun_direction)[colour] * e
                                     : material.albedo[colour] * e * cos_i / kPi;
          worst = std::max(worst, std::abs(r.mosaic.at(x, y) / expected - 1.0));
          ++n;
        }
      }
      ASSERT_GT(n, 500);
      EXPECT_LT(worst, 0.005) << (pbr ? "pbr" : "flat") << " metallic " << m.metallic;
    }
  }
}

// The flat model reads none of the physically based fields: a flat render is the same bytes
// with them set (and a sky light built) as without.
TEST(PbrShadingTest, AFlatRenderIgnoresThePbrFields) {
  const Camera camera(SmallCamera());
  const RayTable rays(camera);
  TriangleMesh mesh;
  testing::AddGroundSquare(mesh, 50.0f);
  testing::AddSphere(mesh, Eigen::Vector3f(6.0f, 0.5f, 1.0f), 1.0f, 3);
  const World world(mesh, TriangleMesh{});
  ShadingMaterial plain = ShadingMaterial::FromPbr({0.6f, 0.3f, 0.2f}, 0.04f, 0.3f);
  ShadingMaterial coated = plain;
  coated.clearcoat = 1.0f;
  coated.clearcoat_roughness = 0.05f;
  const Lighting flat;
  Lighting with = flat;
  with.sky_model = SkyModel::kPreetham;
  with.turbidity = 5.0f;
  with.sky_light = BuildSkyLight(with);
  RenderOptions options;
  options.edge_spp = 4;
  const RenderResult a = Render(world, rays, LookAlongX(1.0),
                                OneMaterial(plain, mesh.triangles.size()), flat, options);
  const RenderResult b = Render(world, rays, LookAlongX(1.0),
                                OneMaterial(coated, mesh.triangles.size()), with, options);
  EXPECT_EQ(a.rgb.data, b.rgb.data);
  with.shading = ShadingModel::kPbr;
  const RenderResult c = Render(world, rays, LookAlongX(1.0),
                                OneMaterial(coated, mesh.triangles.size()), with, options);
  EXPECT_NE(a.rgb.data, c.rgb.data);
  EXPECT_EQ(a.ids.data, c.ids.data);
  EXPECT_EQ(a.depth.data, c.depth.data);
}

std::string Source(const std::string& relative) {
  return std::string(SPARKSIM_SOURCE_DIR) + "/" + relative;
}

// Frame 30 of car_train (a train of cars, mutual occlusion) at a quarter of the resolution.
struct CarTrainFrame {
  CarTrainFrame()
      : car(LoadCarAsset(Source("assets/eav24/eav24.glb"))),
        scenario(LoadScenario(Source("scenarios/car_train.yaml"),
                              ScenarioLoadOptions::ForCar(car.dims))),
        stage(scenario->scenes().front(), car),
        pipeline(car, Rig(*scenario), Options()),
        plan(scenario->Plan(30, 0)) {}
  static CameraConfig Rig(const Scenario& s) {
    CameraConfig rig = s.camera();
    rig.intrinsics = ScaleIntrinsics(rig.intrinsics, 0.25);
    return rig;
  }
  static FrameOptions Options() {
    FrameOptions options;
    options.render.edge_spp = 4;
    return options;
  }
  CarAsset car;
  std::unique_ptr<Scenario> scenario;
  Stage stage;
  FramePipeline pipeline;
  FramePlan plan;
};

// Appearance never changes labels: a frame shot flat and pbr (with Preetham's sky) has the same
// labels.json, ids and depth, and another image.
TEST(PbrShadingTest, LabelsAreTheSameForEveryShadingModel) {
  CarTrainFrame f;
  Stage& stage = f.stage;
  const FramePipeline& pipeline = f.pipeline;
  const FramePlan& plan = f.plan;
  const PlacedFrame placed = pipeline.Place(stage, plan);
  PlacedFrame pbr = placed;
  pbr.lighting.shading = ShadingModel::kPbr;
  pbr.lighting.sky_model = SkyModel::kPreetham;
  pbr.lighting.sky_light = BuildSkyLight(pbr.lighting);
  Frame a, b;
  pipeline.Shoot(stage, plan, placed, 7, 0, a);
  pipeline.Shoot(stage, plan, pbr, 7, 0, b);
  EXPECT_EQ(FrameLabelsToJson(a.labels), FrameLabelsToJson(b.labels));
  EXPECT_EQ(a.image.ids.data, b.image.ids.data);
  EXPECT_EQ(a.image.depth.data, b.image.depth.data);
  EXPECT_NE(a.image.rgb.data, b.image.rgb.data);
}

// A frame's own appearance (FramePlan::appearance: physically based under Preetham's sky,
// with textures) changes its image only: the same labels.json, ids and depth.
TEST(PbrShadingTest, AFramesAppearanceLeavesItsLabels) {
  CarTrainFrame f;
  Stage& stage = f.stage;
  const FramePipeline& pipeline = f.pipeline;
  const FramePlan& plan = f.plan;
  FramePlan looked = plan;
  looked.appearance = Appearance{true, 4.5f, true, 77};
  Frame a, b;
  pipeline.Shoot(stage, plan, pipeline.Place(stage, plan), 7, 0, a);
  const PlacedFrame placed = pipeline.Place(stage, looked);
  ASSERT_TRUE(placed.shading);
  EXPECT_EQ(placed.shading->static_texture, stage.texture_roles());
  EXPECT_EQ(placed.shading->texture_seed, 77u);
  EXPECT_EQ(placed.lighting.shading, ShadingModel::kPbr);
  EXPECT_EQ(placed.lighting.sky_model, SkyModel::kPreetham);
  EXPECT_EQ(placed.lighting.turbidity, 4.5f);
  pipeline.Shoot(stage, looked, placed, 7, 0, b);
  EXPECT_EQ(FrameLabelsToJson(a.labels), FrameLabelsToJson(b.labels));
  EXPECT_EQ(a.image.ids.data, b.image.ids.data);
  EXPECT_EQ(a.image.depth.data, b.image.depth.data);
  EXPECT_NE(a.image.rgb.data, b.image.rgb.data);
  // The stage's own tables are untouched: the next plain frame is the first one's bytes.
  Frame c;
  pipeline.Shoot(stage, plan, pipeline.Place(stage, plan), 7, 0, c);
  EXPECT_EQ(a.image.rgb.data, c.image.rgb.data);
}

}  // namespace
}  // namespace sparksim
