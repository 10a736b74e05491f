// The renderer against closed forms: a tiny sphere's centroid lands on Project() of its centre
// under strong barrel distortion, the depth of a ground plane, instance masks against the
// projected mesh, and byte-identical output for any thread count.
#include "sparksim/render/renderer.h"

#include <tbb/global_control.h>

#include <cmath>

#include <gtest/gtest.h>

#include "sparksim/io/camera_io.h"
#include "test_lighting.h"
#include "test_meshes.h"

namespace sparksim {
namespace {

using testing::AddBox;
using testing::AddGroundSquare;
using testing::AddSphere;

CameraIntrinsics StrongBarrel() {
  CameraIntrinsics in;
  in.dist = {-0.35, 0.12, 0.0, 0.0, -0.015};
  return in;
}

// A camera 0.66 m above the world origin looking along +x (the ego vehicle frame).
Eigen::Isometry3d WorldFromCam(double height = 0.66) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = VehicleFromCamRotation(0.0, 0.0, 0.0);
  pose.translation() = Eigen::Vector3d(0.0, 0.0, height);
  return pose;
}

using testing::CoverageLighting;
using testing::SrgbDecode;
using testing::UniformShading;

TEST(RendererTest, TinySphereCentroidMatchesProjectionUnderStrongBarrel) {
  const Camera camera(StrongBarrel());
  const RayTable table(camera);
  const Eigen::Isometry3d world_from_cam = WorldFromCam();
  // Spheres along the rays of the centre and of points near the four corners, 10 m deep.
  const std::vector<Eigen::Vector2d> targets = {
      {960.3, 540.6}, {90.2, 70.7}, {1830.6, 80.1}, {100.9, 1010.4}, {1840.4, 1005.8}};
  TriangleMesh spheres;
  std::vector<Eigen::Vector3d> centres_cam;
  for (const Eigen::Vector2d& uv : targets) {
    const Eigen::Vector3d ray = *camera.PixelRay(uv.x(), uv.y());
    const Eigen::Vector3d centre_cam = ray * 10.0;  // depth 10 m
    centres_cam.push_back(centre_cam);
    AddSphere(spheres, (world_from_cam * centre_cam).cast<float>(), 0.03f, 4);
  }
  World world(spheres, TriangleMesh{});
  RenderOptions options;
  options.edge_spp = 64;
  const RenderResult r =
      Render(world, table, world_from_cam, UniformShading(spheres.triangles.size(), 0),
             CoverageLighting(), options);
  for (std::size_t k = 0; k < targets.size(); ++k) {
    const Eigen::Vector2d expected = camera.Project(centres_cam[k]).uv;
    double sum = 0.0, su = 0.0, sv = 0.0;
    const int x0 = static_cast<int>(expected.x()) - 12;
    const int y0 = static_cast<int>(expected.y()) - 12;
    for (int y = std::max(y0, 0); y < std::min(y0 + 25, 1080); ++y) {
      for (int x = std::max(x0, 0); x < std::min(x0 + 25, 1920); ++x) {
        const double value = SrgbDecode(r.rgb.at(x, y, 0) / 255.0);
        sum += value;
        su += value * x;
        sv += value * y;
      }
    }
    ASSERT_GT(sum, 10.0) << "sphere " << k << " not rendered";
    const Eigen::Vector2d centroid(su / sum, sv / sum);
    EXPECT_LT((centroid - expected).norm(), 0.05)
        << "sphere " << k << " centroid " << centroid.transpose() << " expected "
        << expected.transpose();
  }
}

TEST(RendererTest, GroundPlaneDepthMatchesTheClosedForm) {
  const Camera camera(StrongBarrel());
  const RayTable table(camera);
  TriangleMesh ground;
  AddGroundSquare(ground, 2000.0f);
  World world(ground, TriangleMesh{});
  const RenderResult r = Render(world, table, WorldFromCam(0.66),
                                UniformShading(ground.triangles.size(), 0), Lighting{});
  // Camera frame: y is down and the camera is 0.66 m up, so the ground is at depth 0.66 / y.
  int checked = 0;
  double max_error = 0.0;
  for (int v = 541; v < 1080; ++v) {
    for (int u = 0; u < 1920; u += 7) {
      const UndistortResult exact = camera.Undistort(u, v);
      ASSERT_TRUE(exact.valid);
      const double depth = 0.66 / exact.xy.y();
      if (depth < 40.0 || depth > 60.0) continue;
      max_error = std::max(max_error, std::abs(r.depth.at(u, v) - depth));
      ++checked;
    }
  }
  EXPECT_GT(checked, 500);
  EXPECT_LT(max_error, 1e-3);
  // Above the horizon nothing is hit.
  EXPECT_TRUE(std::isinf(r.depth.at(960, 100)));
}

TEST(RendererTest, SupersampleBoxesForceEdgeSamplingInside) {
  const Camera camera(CameraIntrinsics{320, 180, 228.5, 228.5, 159.5, 89.5, {}});
  const RayTable table(camera);
  TriangleMesh ground;
  AddGroundSquare(ground, 2000.0f);
  World world(ground, TriangleMesh{});
  Lighting lighting;
  lighting.haze_per_m = 0.0f;
  RenderOptions options;
  const RenderResult plain =
      Render(world, table, WorldFromCam(), UniformShading(2, 0), lighting, options);
  // A box on the smooth ground, well below the horizon: 10 x 10 pixel centres, plus the 1 px
  // margin on each side.
  options.supersample_boxes = {{{100.0, 150.0, 109.0, 159.0}}};
  const RenderResult boxed =
      Render(world, table, WorldFromCam(), UniformShading(2, 0), lighting, options);
  EXPECT_EQ(boxed.stats.edge_pixels, plain.stats.edge_pixels + 12 * 12);
  EXPECT_EQ(boxed.stats.primary_rays, plain.stats.primary_rays + 12 * 12 * 16);
}

// A shadow's border on flat ground is neither an object, material nor depth edge: only the
// luminance test (edge_luminance > 0) supersamples it; off by default. The samples map shows
// which pixels were supersampled.
TEST(RendererTest, LuminanceEdgesSupersampleAShadowBorder) {
  const Camera camera(CameraIntrinsics{320, 180, 228.5, 228.5, 159.5, 89.5, {}});
  const RayTable table(camera);
  TriangleMesh ground;
  AddGroundSquare(ground, 2000.0f);
  // A high plate that shades the ground in front of the camera, seen by no pixel (above the
  // camera, behind it): the sun is straight overhead.
  TriangleMesh scene = ground;
  AddBox(scene, Eigen::Vector3f(8.0f, -2.0f, 30.0f), Eigen::Vector3f(12.0f, 2.0f, 30.1f));
  World world(scene, TriangleMesh{});
  Lighting lighting;
  lighting.haze_per_m = 0.0f;
  lighting.sun_direction = Eigen::Vector3f::UnitZ();
  RenderOptions options;
  const ShadingTables shading = UniformShading(scene.triangles.size(), 0);
  const RenderResult off = Render(world, table, WorldFromCam(), shading, lighting, options);
  options.edge_luminance = 0.03f;
  const RenderResult on = Render(world, table, WorldFromCam(), shading, lighting, options);
  // Off: the horizon is the only edge. On: the border of the 4 x 4 m shadow too (about 90 px
  // wide, 6 rows tall at 8-12 m).
  EXPECT_GT(on.stats.edge_pixels, off.stats.edge_pixels + 150);
  EXPECT_EQ(off.samples.at(160, 105), 1);
  EXPECT_EQ(on.samples.at(160, 105), 1);  // inside the shadow: no step
  int supersampled = 0;
  for (int y = 0; y < 180; ++y) {
    for (int x = 0; x < 320; ++x) supersampled += on.samples.at(x, y) == options.edge_spp;
  }
  EXPECT_EQ(static_cast<std::uint64_t>(supersampled), on.stats.edge_pixels);
  EXPECT_EQ(on.samples.at(160, 10), 1);  // the sky
}

TEST(RendererTest, InstanceMaskBoxMatchesProjectedVertices) {
  const Camera camera(StrongBarrel());
  const RayTable table(camera);
  TriangleMesh ground;
  AddGroundSquare(ground, 500.0f);
  TriangleMesh car;
  AddBox(car, {-2.6f, -0.95f, 0.0f}, {2.6f, 0.95f, 0.96f});
  World world(ground, car);
  const Eigen::Isometry3d world_from_cam = WorldFromCam();
  std::vector<Eigen::Isometry3d> cars(2, Eigen::Isometry3d::Identity());
  cars[0].translation() = Eigen::Vector3d(14, 4, 0);
  cars[0].linear() = Eigen::AngleAxisd(0.6, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  cars[1].translation() = Eigen::Vector3d(40, -9, 0);
  cars[1].linear() = Eigen::AngleAxisd(2.2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  world.SetCars(cars);
  const RenderResult r =
      Render(world, table, world_from_cam,
             UniformShading(ground.triangles.size(), car.triangles.size()), Lighting{});
  for (int c = 0; c < 2; ++c) {
    // The box of the projected vertices (a convex solid: its silhouette's extremes are
    // vertices, except along edges that bend under distortion, hence 1 px).
    Eigen::AlignedBox2d projected;
    for (const Eigen::Vector3f& v : car.vertices) {
      const Eigen::Vector3d p_cam = world_from_cam.inverse() * (cars[c] * v.cast<double>());
      projected.extend(camera.Project(p_cam).uv);
    }
    Eigen::AlignedBox2d mask;
    for (int y = 0; y < 1080; ++y) {
      for (int x = 0; x < 1920; ++x) {
        if (r.ids.at(x, y) == c + 1) mask.extend(Eigen::Vector2d(x, y));
      }
    }
    ASSERT_FALSE(mask.isEmpty()) << c;
    // Pixel centres inside the silhouette span at most [ceil(min - 0.5), floor(max + 0.5)].
    EXPECT_NEAR(mask.min().x(), projected.min().x(), 1.0) << c;
    EXPECT_NEAR(mask.min().y(), projected.min().y(), 1.0) << c;
    EXPECT_NEAR(mask.max().x(), projected.max().x(), 1.0) << c;
    EXPECT_NEAR(mask.max().y(), projected.max().y(), 1.0) << c;
  }
}

RenderResult RenderBusyScene(int threads) {
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
  const Camera camera(
      CameraIntrinsics{1920, 1080, 1371, 1371, 959.5, 539.5, {-0.08, 0.012, 0, 0, 0}});
  const RayTable table(camera);
  TriangleMesh scene;
  AddGroundSquare(scene, 800.0f);
  AddBox(scene, {5, 6, 0}, {200, 6.4f, 1.0f});  // a wall on the left
  AddSphere(scene, {25, -3, 1}, 1.0f, 3);
  TriangleMesh car;
  AddBox(car, {-2.6f, -0.95f, 0.0f}, {2.6f, 0.95f, 0.96f});
  World world(scene, car);
  std::vector<Eigen::Isometry3d> cars(3, Eigen::Isometry3d::Identity());
  for (int i = 0; i < 3; ++i) {
    cars[i].translation() = Eigen::Vector3d(15 + 35 * i, 2.0 - 2.5 * i, 0);
    cars[i].linear() = Eigen::AngleAxisd(0.4 * i, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  }
  world.SetCars(cars);
  RenderOptions options;
  options.seed = 1234;
  return Render(world, table, WorldFromCam(),
                UniformShading(scene.triangles.size(), car.triangles.size()), Lighting{}, options);
}

TEST(RendererTest, OutputIsByteIdenticalForOneOrTwoThreadsAndRepeats) {
  const RenderResult one = RenderBusyScene(1);
  const RenderResult two = RenderBusyScene(2);
  const RenderResult again = RenderBusyScene(2);
  EXPECT_GT(one.stats.edge_pixels, 1000u);
  EXPECT_GT(one.stats.shadow_rays, 100000u);
  for (const RenderResult* other : {&two, &again}) {
    EXPECT_EQ(one.rgb.data, other->rgb.data);
    EXPECT_EQ(std::memcmp(one.depth.data.data(), other->depth.data.data(),
                          one.depth.data.size() * sizeof(float)),
              0);
    EXPECT_EQ(one.ids.data, other->ids.data);
  }
}

}  // namespace
}  // namespace sparksim
