// Night in the renderer: floodlights (spot lights picked through the light hierarchy of
// sparksim/shading/lights.h, each pick with a shadow ray) and emissive surfaces, against
// known answers. One floodlight lights a plane exactly as its intensity over the distance
// squared (the flat model's Lambert and the physically based model's BRDF); under sixty, the
// picks give every pixel its exact sum over all the lights (no shadow, no specular lobe), and
// no pixel that no light reaches gets any; an occluder's shadow is black; emission adds its
// radiance (night-only lamps only at night); the image is the same bytes for any thread count; and
// night leaves a frame's labels, ids and depth as they are by day.
#include <tbb/global_control.h>

#include <cmath>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "sparksim/asset/asset.h"
#include "sparksim/geometry/option_error.h"
#include "sparksim/io/labels_json.h"
#include "sparksim/render/frame.h"
#include "sparksim/render/renderer.h"
#include "sparksim/render/stage.h"
#include "sparksim/scene/scenario.h"
#include "sparksim/scene/track_geometry.h"
#include "sparksim/shading/bsdf.h"
#include "sparksim/shading/lights.h"
#include "test_lighting.h"
#include "test_meshes.h"

namespace sparksim {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kHeight = 12.0;  // the camera above the plane, m

// A camera kHeight above the origin looking straight down (image x along world x, image y
// along world -y), 160 x 120 px, 77 deg across.
CameraIntrinsics DownCamera() {
  CameraIntrinsics in;
  in.width = 160;
  in.height = 120;
  in.fx = in.fy = 100.0;
  in.cx = 79.5;
  in.cy = 59.5;
  return in;
}

Eigen::Isometry3d LookingDown() {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear().col(0) = Eigen::Vector3d::UnitX();
  pose.linear().col(1) = -Eigen::Vector3d::UnitY();
  pose.linear().col(2) = -Eigen::Vector3d::UnitZ();
  pose.translation() = Eigen::Vector3d(0.0, 0.0, kHeight);
  return pose;
}

// The plane point each pixel centre sees.
Eigen::Vector3d PlanePoint(const Camera& camera, int x, int y) {
  const Eigen::Vector3d d = LookingDown().linear() * *camera.PixelRay(x, y);
  return LookingDown().translation() + (kHeight / -d.z()) * d;
}

// Linear radiance, one photosite per pixel, every pixel traced once at its centre.
RenderOptions Linear(const CameraIntrinsics& in) {
  RenderOptions o;
  o.exposure = 1.0f;
  o.spp = o.edge_spp = 1;
  o.photosites.per_pixel = 1;
  o.photosites.cx = static_cast<float>(in.cx);
  o.photosites.cy = static_cast<float>(in.cy);
  return o;
}

// Night: no sun, a black sky, no haze; the floodlights `spots`.
Lighting Night(std::vector<SpotLight> spots, ShadingModel model = ShadingModel::kFlat) {
  Lighting l;
  l.sun_radiance.setZero();
  l.sky_zenith = l.sky_horizon = l.ground_below_horizon = Eigen::Vector3f::Zero();
  l.ambient = 0.0f;
  l.haze_per_m = 0.0f;
  l.night = true;
  l.shading = model;
  if (!spots.empty()) l.floodlights = std::make_shared<const LightSampler>(std::move(spots));
  return l;
}

using testing::OneMaterial;

// The camera looking down at a 200 m plane, and `extra` triangles on it.
struct DownView {
  explicit DownView(const TriangleMesh& extra = {})
      : in(DownCamera()),
        camera(in),
        rays(camera),
        mesh(Mesh(extra)),
        triangles(mesh.triangles.size()),
        world(mesh, TriangleMesh{}) {}
  static TriangleMesh Mesh(const TriangleMesh& extra) {
    TriangleMesh mesh;
    testing::AddGroundSquare(mesh, 100.0f);
    const int base = static_cast<int>(mesh.vertices.size());
    for (const Eigen::Vector3f& v : extra.vertices) mesh.vertices.push_back(v);
    for (const Eigen::Vector3i& t : extra.triangles) {
      mesh.triangles.push_back(t + Eigen::Vector3i::Constant(base));
    }
    return mesh;
  }
  RenderResult Shoot(const ShadingMaterial& m, const Lighting& l, const RenderOptions& o) const {
    return Render(world, rays, LookingDown(), OneMaterial(m, triangles), l, o);
  }
  CameraIntrinsics in;
  Camera camera;
  RayTable rays;
  TriangleMesh mesh;
  std::size_t triangles;
  World world;
};

// A grey Lambertian plate for the flat model (no Blinn-Phong lobe).
ShadingMaterial Grey() {
  ShadingMaterial m = ShadingMaterial::FromPbr(Eigen::Vector3f::Constant(0.7f), 0.04f, 1.0f);
  m.specular = 0.0f;
  return m;
}

SpotLight Spot(const Eigen::Vector3f& position, const Eigen::Vector3f& axis, float intensity,
               float outer_deg = 60.0f) {
  SpotLight s;
  s.position = position;
  s.axis = axis.normalized();
  s.cos_outer = std::cos(outer_deg * static_cast<float>(kPi) / 180.0f);
  s.cos_inner = std::cos(0.6f * outer_deg * static_cast<float>(kPi) / 180.0f);
  s.intensity = Eigen::Vector3f::Constant(intensity);
  return s;
}

// The flat model's radiance at plane point p under every light: albedo E / pi.
double FlatRadiance(const std::vector<SpotLight>& spots, const Eigen::Vector3d& p, double albedo) {
  double e = 0.0;
  for (const SpotLight& s : spots) {
    e += s.IrradianceAt(p.cast<float>(), Eigen::Vector3f::UnitZ()).x();
  }
  return albedo * e / kPi;
}

TEST(FloodlightRenderTest, OneFloodlightLightsThePlaneAsIntensityOverDistanceSquared) {
  const DownView view;
  const CameraIntrinsics& in = view.in;
  const std::vector<SpotLight> spots = {
      Spot({-3.0f, 2.0f, 6.0f}, {0.3f, -0.2f, -1.0f}, 150.0f, 50.0f)};
  for (const bool pbr : {false, true}) {
    ShadingMaterial m = pbr ? ShadingMaterial::FromPbr({0.8f, 0.6f, 0.4f}, 0.04f, 0.5f) : Grey();
    const RenderResult r =
        view.Shoot(m, Night(spots, pbr ? ShadingModel::kPbr : ShadingModel::kFlat), Linear(in));
    PbrMaterial bsdf_material;
    bsdf_material.base_color = m.base_color;
    bsdf_material.roughness = m.roughness;
    const PbrBsdf bsdf(bsdf_material);
    double worst = 0.0, worst_inside = 0.0;  // everywhere; well inside the beam
    int lit = 0, dark = 0;
    for (int y = 0; y < in.height; ++y) {
      for (int x = 0; x < in.width; ++x) {
        const Eigen::Vector3d p = PlanePoint(view.camera, x, y);
        const int colour = (y % 2) + (x % 2);  // RGGB: 0 red, 1 green, 2 blue
        double expected;
        if (pbr) {
          const Eigen::Vector3d to_light = spots[0].position.cast<double>() - p;
          const Eigen::Vector3f l = to_light.normalized().cast<float>();
          const Eigen::Vector3f v = (LookingDown().translation() - p).normalized().cast<float>();
          const double i = spots[0].IntensityToward(-l).x() / to_light.squaredNorm();
          expected = l.z() > 0.0f ? bsdf.Eval(v, l)[colour] * i : 0.0;
        } else {
          expected = FlatRadiance(spots, p, 0.7);
        }
        const double got = r.mosaic.at(x, y);
        if (expected == 0.0) {
          EXPECT_EQ(got, 0.0) << x << ", " << y;
          ++dark;
          continue;
        }
        // Relative, and absolute in the beam's last fade to none (the peak is about 1). The
        // renderer's rays come from its ray table, interpolated, so the point it shades is
        // not exactly the pixel ray's: near the beam's edge, where the light falls steeply,
        // that alone is 0.2 %.
        worst = std::max(worst, std::abs(got - expected) / std::max(expected, 1e-3));
        if (expected > 0.05) worst_inside = std::max(worst_inside, std::abs(got / expected - 1.0));
        ++lit;
      }
    }
    EXPECT_GT(lit, 4000);
    EXPECT_GT(dark, 500);  // beyond the beam's edge
    EXPECT_LT(worst, 5e-3) << (pbr ? "pbr" : "flat");
    EXPECT_LT(worst_inside, 2e-4) << (pbr ? "pbr" : "flat");
    RecordProperty(pbr ? "worst_pbr" : "worst_flat", std::to_string(worst));
  }
}

// Sixty floodlights in two rows along x, 14 m up, aimed across and down, as on a straight.
std::vector<SpotLight> Straight() {
  std::vector<SpotLight> spots;
  for (int k = 0; k < 30; ++k) {
    const float x = -60.0f + 4.0f * k;
    for (const float side : {1.0f, -1.0f}) {
      spots.push_back(Spot({x, side * 14.0f, 14.0f - 0.1f * (k % 3)},
                           {0.2f * ((k % 5) - 2), -side * 1.0f, -0.9f}, 400.0f + 10.0f * k));
    }
  }
  return spots;
}

TEST(FloodlightRenderTest, SixtyFloodlightsArePickedWithoutBias) {
  const DownView view;
  const CameraIntrinsics& in = view.in;
  const std::vector<SpotLight> spots = Straight();
  RenderOptions options = Linear(in);
  double sum_got = 0.0, sum_expected = 0.0, squared_error = 0.0;
  for (int seed = 0; seed < 4; ++seed) {
    options.seed = static_cast<std::uint64_t>(seed);
    const RenderResult r = view.Shoot(Grey(), Night(spots), options);
    EXPECT_EQ(r.stats.invalid_pixels, 0u);
    for (int y = 0; y < in.height; ++y) {
      for (int x = 0; x < in.width; ++x) {
        const double expected = FlatRadiance(spots, PlanePoint(view.camera, x, y), 0.7);
        const double got = r.mosaic.at(x, y);
        if (expected == 0.0) EXPECT_EQ(got, 0.0);
        sum_got += got;
        sum_expected += expected;
        squared_error += (got - expected) * (got - expected);
      }
    }
  }
  EXPECT_NEAR(sum_got / sum_expected, 1.0, 0.01);
  // Without shadows or a specular lobe each light's pick weight is its exact share of the
  // pixel's light, so each pick returns the whole sum: no noise.
  const double n = 4.0 * in.width * in.height;
  const double rms = std::sqrt(squared_error / n) / (sum_expected / n);
  EXPECT_LT(rms, 1e-3);
  RecordProperty("relative_rms", std::to_string(rms));
}

TEST(FloodlightRenderTest, AnOccluderCastsABlackShadow) {
  // A 2 m table top at 2 m, under a floodlight straight above it at 4 m.
  TriangleMesh table;
  testing::AddBox(table, {-1.0f, -1.0f, 2.0f}, {1.0f, 1.0f, 2.1f});
  const DownView view(table);
  const CameraIntrinsics& in = view.in;
  const std::vector<SpotLight> spots = {Spot({0.0f, 0.0f, 4.0f}, {0.0f, 0.0f, -1.0f}, 200.0f)};
  const RenderResult r = view.Shoot(Grey(), Night(spots), Linear(in));
  // The shadow on the plane: the table's square seen from the light, twice as wide (2 m a side
  // from the centre); the camera sees the plane from 1.21 m out (over the table's edge).
  // Beyond the shadow, the plane is lit exactly.
  int shadowed = 0, lit = 0;
  for (int y = 0; y < in.height; ++y) {
    for (int x = 0; x < in.width; ++x) {
      const double depth = r.depth.at(x, y);
      if (std::abs(depth - kHeight) > 1e-3) continue;  // the table
      const Eigen::Vector3d p = PlanePoint(view.camera, x, y);
      const double reach = std::max(std::abs(p.x()), std::abs(p.y()));
      if (reach > 1.3 && reach < 1.9) {
        EXPECT_EQ(r.mosaic.at(x, y), 0.0f) << x << ", " << y;
        ++shadowed;
      } else if (reach > 2.1 && reach < 4.0) {
        EXPECT_NEAR(r.mosaic.at(x, y) / FlatRadiance(spots, p, 0.7), 1.0, 2e-4);
        ++lit;
      }
    }
  }
  EXPECT_GT(shadowed, 50);
  EXPECT_GT(lit, 1000);
}

TEST(FloodlightRenderTest, EmissionAddsItsRadianceAndNightOnlyLampsWaitForTheNight) {
  const DownView view;
  const CameraIntrinsics& in = view.in;
  ShadingMaterial lamp = Grey();
  lamp.emission = Eigen::Vector3f(0.5f, 0.5f, 0.5f);
  for (const bool pbr : {false, true}) {
    const ShadingModel model = pbr ? ShadingModel::kPbr : ShadingModel::kFlat;
    Lighting day = Night({}, model);
    day.night = false;
    for (const bool night_only : {false, true}) {
      lamp.night_only = night_only;
      const RenderResult by_day = view.Shoot(lamp, day, Linear(in));
      const RenderResult at_night = view.Shoot(lamp, Night({}, model), Linear(in));
      for (int y = 0; y < in.height; y += 7) {
        for (int x = 0; x < in.width; x += 7) {
          EXPECT_NEAR(at_night.mosaic.at(x, y), 0.5f, 1e-6f);
          EXPECT_NEAR(by_day.mosaic.at(x, y), night_only ? 0.0f : 0.5f, 1e-6f);
        }
      }
    }
  }
}

TEST(FloodlightRenderTest, TheImageIsTheSameForAnyThreadCount) {
  TriangleMesh sphere;
  testing::AddSphere(sphere, Eigen::Vector3f(2.0f, 1.0f, 1.0f), 1.0f, 3);
  const DownView view(sphere);
  RenderOptions options;  // adaptive: the sphere's edges supersampled
  options.edge_spp = 9;
  std::vector<std::uint8_t> images[2];
  for (const int threads : {1, 2}) {
    const tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    for (const ShadingModel model : {ShadingModel::kFlat, ShadingModel::kPbr}) {
      const RenderResult r = view.Shoot(Grey(), Night(Straight(), model), options);
      images[threads - 1].insert(images[threads - 1].end(), r.rgb.data.begin(), r.rgb.data.end());
    }
  }
  EXPECT_EQ(images[0], images[1]);
}

// Ambient occlusion: under an endless ceiling at height H, a cosine-distributed ray from the
// floor escapes within distance D when cos(theta) < H / D, so the floor keeps (H / D)^2 of its
// sky; with nothing around, all of it (the same bytes as without the rays).
TEST(FloodlightRenderTest, AmbientOcclusionUnderACeilingIsHOverDSquared) {
  TriangleMesh ceiling;
  testing::AddGroundSquare(ceiling, 100.0f, 1.0f);  // at z = 1 m
  const DownView open_sky, covered(ceiling);
  Lighting l;  // the sky's ambient only, the flat model: albedo x ambient x the open share
  l.sun_radiance.setZero();
  l.haze_per_m = 0.0f;
  RenderOptions options = Linear(open_sky.in);
  Eigen::Isometry3d pose = LookingDown();
  pose.translation().z() = 0.9;  // under the ceiling
  const auto mean = [&](const DownView& view, int ao) {
    options.ao_rays = ao;
    const RenderResult r =
        Render(view.world, view.rays, pose, OneMaterial(Grey(), view.triangles), l, options);
    double sum = 0.0;
    for (const float v : r.mosaic.data) sum += v;
    return std::make_pair(sum / static_cast<double>(r.mosaic.data.size()), r.mosaic.data);
  };
  const auto [none, none_bytes] = mean(open_sky, 0);
  const auto [all_open, all_open_bytes] = mean(open_sky, 16);
  EXPECT_EQ(none_bytes, all_open_bytes);
  const auto [under, under_bytes] = mean(covered, 16);
  EXPECT_NEAR(under / none, 0.25, 0.01);  // H = 1 m, D = 2 m
  options.ao_distance_m = 4.0f;
  const auto [under_far, far_bytes] = mean(covered, 16);
  EXPECT_NEAR(under_far / none, 1.0 / 16.0, 0.005);  // (1 / 4)^2
  options.ao_rays = 3;
  EXPECT_THROW(options.Check(), OptionError);
}

std::string Source(const std::string& relative) {
  return std::string(SPARKSIM_SOURCE_DIR) + "/" + relative;
}

// The night of a track scene: two floodlights on each light pole's head; a night frame has
// the day frame's labels, ids and depth, and another image, under either model.
TEST(FloodlightRenderTest, NightLightsTheLampsAndLeavesTheLabelsAlone) {
  Scene day = LoadScene(Source("scenes/yas_marina_straight.yaml"));
  Scene night = day;
  night.night.on = true;
  // 18 poles on the left (30 .. 1080 m every 60 m) and 11 on the right (60 .. 660 m).
  const std::vector<Floodlight> lights = SceneFloodlights(night);
  ASSERT_EQ(lights.size(), 2u * (18 + 11));
  for (const Floodlight& f : lights) {
    EXPECT_NEAR(f.axis.norm(), 1.0, 1e-12);
    EXPECT_NEAR(std::asin(-f.axis.z()), night.night.aim, 1e-9);
    const TrackCoordinates c = night.track.ProjectToTrack(f.position);
    EXPECT_NEAR(std::abs(c.d), 0.5 * 15.0 + 4.5 - 1.95, 1e-6);  // the head's middle
    EXPECT_LT(c.d * f.axis.dot(night.track.WorldFromTrack(c.s).linear().col(1)), 0.0);
  }
  const CarAsset car = LoadCarAsset(Source("assets/eav24/eav24.glb"));
  const std::unique_ptr<Scenario> scenario =
      LoadScenario(Source("scenarios/approach_120m.yaml"), ScenarioLoadOptions::ForCar(car.dims));
  CameraConfig rig = scenario->camera();
  rig.intrinsics = ScaleIntrinsics(rig.intrinsics, 0.25);
  FrameOptions options;
  options.render.edge_spp = 4;
  const FramePipeline pipeline(car, rig, options);
  const FramePlan plan = scenario->Plan(10, 0);
  for (const bool pbr : {false, true}) {
    day.sky.pbr = night.sky.pbr = pbr;
    Stage day_stage(day, car), night_stage(night, car);
    EXPECT_TRUE(night_stage.lighting().night);
    ASSERT_TRUE(night_stage.lighting().floodlights);
    EXPECT_EQ(night_stage.lighting().floodlights->lights().size(), lights.size());
    EXPECT_FALSE(day_stage.lighting().floodlights);
    Frame a, b;
    pipeline.Shoot(day_stage, plan, pipeline.Place(day_stage, plan), 7, 0, a);
    pipeline.Shoot(night_stage, plan, pipeline.Place(night_stage, plan), 7, 0, b);
    EXPECT_EQ(FrameLabelsToJson(a.labels), FrameLabelsToJson(b.labels));
    EXPECT_EQ(a.image.ids.data, b.image.ids.data);
    EXPECT_EQ(a.image.depth.data, b.image.depth.data);
    EXPECT_NE(a.image.rgb.data, b.image.rgb.data);
    EXPECT_GT(b.image.stats.shadow_rays, 0u);  // to the floodlights
  }
}

}  // namespace
}  // namespace sparksim
