// Procedural textures in the renderer (sparksim/shading/texture.h): they change the image
// only, keep a surface's mean colour, and do not shimmer at 120 m when the camera moves by a
// frame's distance at racing speed.
#include <cmath>
#include <memory>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "sparksim/asset/asset.h"
#include "sparksim/geometry/camera.h"
#include "sparksim/io/camera_io.h"
#include "sparksim/render/frame.h"
#include "sparksim/render/renderer.h"
#include "sparksim/render/stage.h"
#include "sparksim/render/world.h"
#include "sparksim/scene/scenario.h"
#include "test_meshes.h"

namespace sparksim {
namespace {

// A camera 0.66 m above the ground looking along +x (the EAV24's front camera's height), its
// image the 40 rows below the horizon: 1371 px focal length as the 1920 px camera, so the rows
// see the ground from 23 m (row 39) to beyond 1 km.
CameraIntrinsics RoadCamera() {
  CameraIntrinsics in;
  in.width = 320;
  in.height = 40;
  in.fx = in.fy = 1371.0;
  in.cx = 159.5;
  in.cy = -0.5;
  return in;
}

Eigen::Isometry3d CameraAt(double x) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = VehicleFromCamRotation(0.0, 0.0, 0.0);
  pose.translation() = Eigen::Vector3d(x, 0.0, 0.66);
  return pose;
}

ShadingTables Asphalt(std::size_t triangles, bool textured, bool filtered = true) {
  ShadingTables t;
  t.static_materials = {ShadingMaterial::FromPbr({0.08f, 0.08f, 0.085f}, 0.04f, 0.8f)};
  t.static_triangle_material.assign(triangles, 0);
  t.car_materials = {{t.static_materials[0]}};
  if (textured) {
    t.static_texture = {static_cast<std::uint8_t>(SurfaceTexture::kAsphalt)};
    t.texture.filtered = filtered;
    t.texture_seed = 3;
  }
  return t;
}

// Linear radiance, one photosite per pixel: no tone curve between the texture and the test.
RenderOptions Linear(const CameraIntrinsics& in) {
  RenderOptions o;
  o.exposure = 1.0f;
  o.photosites.per_pixel = 1;
  o.photosites.cx = static_cast<float>(in.cx);
  o.photosites.cy = static_cast<float>(in.cy);
  return o;
}

// The pixels' luminance in rows [first, last).
std::vector<double> Rows(const RenderResult& r, int first, int last) {
  std::vector<double> v;
  for (int y = first; y < last; ++y) {
    for (int x = 0; x < r.mosaic.width; ++x) v.push_back(r.mosaic.at(x, y, 0));
  }
  return v;
}

// The camera over a 4 km asphalt square, without haze, in linear radiance.
struct Road {
  Road() : camera(RoadCamera()), rays(camera), world(Ground(), TriangleMesh{}) {
    light.haze_per_m = 0.0f;
  }
  static TriangleMesh Ground() {
    TriangleMesh ground;
    testing::AddGroundSquare(ground, 2000.0f);
    return ground;
  }
  RenderResult Shoot(double x, const ShadingTables& tables) const {
    return Render(world, rays, CameraAt(x), tables, light, options);
  }

  Camera camera;
  RayTable rays;
  World world;
  std::size_t triangles = Ground().triangles.size();
  Lighting light;
  RenderOptions options = Linear(RoadCamera());
};

TEST(TextureRenderTest, TexturesChangeTheImageOnlyAndKeepTheMeanColour) {
  const Road road;
  const RenderResult plain = road.Shoot(0.0, Asphalt(road.triangles, false));
  const RenderResult textured = road.Shoot(0.0, Asphalt(road.triangles, true));
  EXPECT_EQ(plain.ids.data, textured.ids.data);
  EXPECT_EQ(plain.depth.data, textured.depth.data);
  EXPECT_NE(plain.mosaic.data, textured.mosaic.data);
  // Near rows (23-40 m: a 17 m stretch of road, which sees one or two of the asphalt's patches
  // of newer asphalt, tens of metres across) and far rows (beyond 100 m, much road): the mean
  // is the plain surface's.
  for (const auto& [first, last, tolerance] : {std::tuple{20, 40, 0.05}, std::tuple{0, 9, 0.02}}) {
    const std::vector<double> a = Rows(plain, first, last), b = Rows(textured, first, last);
    double sa = 0.0, sb = 0.0;
    for (std::size_t i = 0; i < a.size(); ++i) sa += a[i], sb += b[i];
    EXPECT_NEAR(sb / sa, 1.0, tolerance) << first;
  }
}

// Two consecutive frames at 70 m/s and 45 Hz: the camera 1.56 m further along. Where the road is
// 100-140 m away (rows 6-9), a filtered texture changes each pixel by a fraction of a percent
// of the road's brightness; the same texture unfiltered changes it several times more (it
// aliases: each pixel samples another stone).
TEST(TextureRenderTest, TheRoadAt120mDoesNotShimmerBetweenFrames) {
  const Road road;
  const auto change = [&](const ShadingTables& tables) {
    const RenderResult a = road.Shoot(0.0, tables);
    const RenderResult b = road.Shoot(70.0 / 45.0, tables);
    const std::vector<double> va = Rows(a, 6, 10), vb = Rows(b, 6, 10);
    double sum2 = 0.0, mean = 0.0;
    for (std::size_t i = 0; i < va.size(); ++i) {
      sum2 += (vb[i] - va[i]) * (vb[i] - va[i]);
      mean += va[i];
    }
    mean /= static_cast<double>(va.size());
    return std::sqrt(sum2 / static_cast<double>(va.size())) / mean;
  };
  const std::size_t n = road.triangles;
  const double plain = change(Asphalt(n, false));
  const double filtered = change(Asphalt(n, true));
  const double unfiltered = change(Asphalt(n, true, false));
  EXPECT_LT(plain, 1e-6);  // a uniform plane: no noise floor at all
  EXPECT_LT(filtered, 0.01);
  EXPECT_LT(filtered, unfiltered / 4.0);
  RecordProperty("filtered_change", std::to_string(filtered));
  RecordProperty("unfiltered_change", std::to_string(unfiltered));
}

std::string Source(const std::string& relative) {
  return std::string(SPARKSIM_SOURCE_DIR) + "/" + relative;
}

// The same on approach_120m itself: between consecutive frames (the ego 3.5 m further at 70
// m/s and 20 Hz) the change that the textures add to the road 100-140 m ahead (the change of
// the textured frames less that of the untextured ones, pixel by pixel) stays within 1 % of
// the road's brightness, the filter taking the detail below a pixel's footprint away; the
// same texture unfiltered adds several times more. (At 960x540 the road there is ~700 pixels;
// the filtered texture adds nothing at all: at a grazing 0.3 deg every detail's period is
// below the footprint, so the road is its mean colour.)
TEST(TextureRenderTest, ApproachAt120mDoesNotShimmerBetweenFrames) {
  const CarAsset car = LoadCarAsset(Source("assets/eav24/eav24.glb"));
  const std::unique_ptr<Scenario> scenario =
      LoadScenario(Source("scenarios/approach_120m.yaml"), ScenarioLoadOptions::ForCar(car.dims));
  CameraConfig rig = scenario->camera();
  rig.intrinsics = ScaleIntrinsics(rig.intrinsics, 0.5);
  Stage stage(scenario->scenes().front(), car);
  const FramePipeline pipeline(car, rig, FrameOptions{});
  const auto tables = [&](bool textured, bool filtered) {
    auto t = std::make_shared<ShadingTables>(stage.shading());
    if (textured) t->static_texture = stage.texture_roles();
    t->texture_seed = 3;
    t->texture.filtered = filtered;
    return t;
  };
  // Frames k and k + 1 under `shading`.
  const auto shoot = [&](const std::shared_ptr<const ShadingTables>& shading, Frame(&out)[2]) {
    for (int i = 0; i < 2; ++i) {
      const FramePlan plan = scenario->Plan(40 + i, 0);
      PlacedFrame placed = pipeline.Place(stage, plan);
      placed.shading = shading;
      pipeline.Shoot(stage, plan, placed, 1, 0, out[i]);
    }
  };
  Frame plain[2], filtered[2], unfiltered[2];
  shoot(tables(false, true), plain);
  shoot(tables(true, true), filtered);
  shoot(tables(true, false), unfiltered);
  const auto luma = [](const Frame& f, int x, int y) {
    return 0.2126 * f.image.rgb.at(x, y, 0) + 0.7152 * f.image.rgb.at(x, y, 1) +
           0.0722 * f.image.rgb.at(x, y, 2);
  };
  const auto added = [&](const Frame(&t)[2]) {
    double sum2 = 0.0, mean = 0.0;
    int n = 0;
    const Image<float>& d0 = plain[0].image.depth;
    for (int y = 0; y < d0.height; ++y) {
      for (int x = 0; x < d0.width; ++x) {
        const bool road = [&] {
          for (int i = 0; i < 2; ++i) {
            const float d = plain[i].image.depth.at(x, y);
            if (plain[i].image.ids.at(x, y) != 0 || !(d > 100.0f && d < 140.0f)) return false;
          }
          return true;
        }();
        if (!road) continue;
        const double change =
            (luma(t[1], x, y) - luma(t[0], x, y)) - (luma(plain[1], x, y) - luma(plain[0], x, y));
        sum2 += change * change;
        mean += luma(plain[0], x, y);
        ++n;
      }
    }
    EXPECT_GT(n, 500);
    return std::sqrt(sum2 / n) / (mean / n);
  };
  const double with_filter = added(filtered), without = added(unfiltered);
  EXPECT_LT(with_filter, 0.01);
  EXPECT_LT(with_filter, without / 3.0);
  RecordProperty("filtered_added_change", std::to_string(with_filter));
  RecordProperty("unfiltered_added_change", std::to_string(without));
}

}  // namespace
}  // namespace sparksim
