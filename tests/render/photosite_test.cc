// The renderer's photosites (PhotositeOptions): a sensor's mosaic at one or two photosites per
// pixel, lateral colour through magnified positions, and the camera YAML's sensor key.
#include <cmath>

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "sparksim/core/error.h"
#include "sparksim/geometry/camera.h"
#include "sparksim/io/camera_io.h"
#include "sparksim/render/frame.h"
#include "sparksim/render/renderer.h"
#include "sparksim/sensor/sensor.h"
#include "sparksim/sensor/tone.h"
#include "test_lighting.h"
#include "test_meshes.h"

namespace sparksim {
namespace {

// Tiny spheres 10 m ahead of a camera at the origin looking along +x (camera z), spread over
// the image.
struct SphereScene {
  CameraIntrinsics in;  // 1920 x 1080, pinhole
  Camera camera{in};
  RayTable table{camera};
  TriangleMesh sphere;
  std::vector<Eigen::Isometry3d> poses;
  Eigen::Isometry3d world_from_cam = Eigen::Isometry3d::Identity();
  std::optional<World> world;

  SphereScene() {
    testing::AddSphere(sphere, Eigen::Vector3f::Zero(), 0.03f, 4);
    world.emplace(TriangleMesh{}, sphere);
    world_from_cam.linear() = VehicleFromCamRotation(0.0, 0.0, 0.0);
    for (const double up : {2.5, 0.0, -2.5}) {
      for (const double left : {4.5, 0.5, -5.0}) {
        Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
        pose.translation() = Eigen::Vector3d(10.0, left, up);
        poses.push_back(pose);
      }
    }
    world->SetCars(poses);
  }
  Eigen::Vector2d Image(int k) const {
    return camera.Project(world_from_cam.inverse() * poses[k].translation()).uv;
  }
};

// The value-weighted centroid, in image coordinates, of the photosites of colour `colour`
// within `half` px of `centre`.
Eigen::Vector2d SiteCentroid(const Image<float>& mosaic, int p, int colour,
                             const Eigen::Vector2d& centre, double half, double* sum = nullptr) {
  Eigen::Vector2d s = Eigen::Vector2d::Zero();
  double total = 0.0;
  for (int row = 0; row < mosaic.height; ++row) {
    const double v = (row + 0.5) / p - 0.5;
    if (std::abs(v - centre.y()) > half) continue;
    for (int col = 0; col < mosaic.width; ++col) {
      const double u = (col + 0.5) / p - 0.5;
      if (std::abs(u - centre.x()) > half || MosaicColour(col, row) != colour) continue;
      const double value = mosaic.at(col, row);
      s += value * Eigen::Vector2d(u, v);
      total += value;
    }
  }
  if (sum) *sum = total;
  return s / total;
}

// Every colour's photosites image each sphere where the camera projects it (within 0.1 px)
// at two photosites per pixel; with lateral colour, red and blue land magnified about the
// principal point. (The photosites of a colour shifted by more than the edge test's reach, a
// pixel, would miss the edges' supersampling: SensorOptions bounds lateral_ca_px to 1 px.)
TEST(PhotositeRenderTest, MosaicImagesWhereTheCameraProjects) {
  const SphereScene s;
  for (const bool lateral_colour : {false, true}) {
    PhotositeOptions sites;
    sites.per_pixel = 2;
    sites.cx = static_cast<float>(s.in.cx);
    sites.cy = static_cast<float>(s.in.cy);
    // Red and blue shifted by 0.9 px at the image's corner, the most SensorOptions allows.
    sites.red_magnification = lateral_colour ? 1.0008f : 1.0f;
    sites.blue_magnification = lateral_colour ? 0.9992f : 1.0f;
    RenderOptions options;
    options.edge_spp = 64;
    options.photosites = sites;
    RenderResult r;
    RenderInto(*s.world, s.table, s.world_from_cam,
               testing::UniformShading(0, s.sphere.triangles.size()), testing::CoverageLighting(),
               options, r);
    ASSERT_EQ(r.mosaic.width, 3840);
    ASSERT_EQ(r.mosaic.height, 2160);
    double largest_shift = 0.0;
    for (int k = 0; k < static_cast<int>(s.poses.size()); ++k) {
      const Eigen::Vector2d uv = s.Image(k);
      const Eigen::Vector2d principal(s.in.cx, s.in.cy);
      for (int colour = 0; colour < 3; ++colour) {
        const double mag = colour == 0 ? sites.red_magnification
                           : colour == 2 ? sites.blue_magnification
                                         : 1.0;
        // A photosite traced at a magnified position sees the point that projects there: the
        // colour's image is the projection shrunk by the magnification.
        const Eigen::Vector2d expected = principal + (uv - principal) / mag;
        double sum = 0.0;
        const Eigen::Vector2d centroid = SiteCentroid(r.mosaic, 2, colour, expected, 8.0, &sum);
        ASSERT_GT(sum, 1.0) << "sphere " << k;
        EXPECT_LT((centroid - expected).norm(), 0.1)
            << "sphere " << k << " colour " << colour << ": " << centroid.transpose()
            << " expected " << expected.transpose();
        largest_shift = std::max(largest_shift, (expected - uv).norm());
      }
    }
    if (lateral_colour) {
      EXPECT_GT(largest_shift, 0.5);  // the test sees lateral colour
    }
  }
}

// One photosite per pixel: the green photosites at pixel centres are the centre samples'
// linear green, so the tone curve of the mosaic's green is the film's own green code.
TEST(PhotositeRenderTest, OnePhotositePerPixelKeepsTheCentreSample) {
  const SphereScene s;
  RenderOptions film;
  film.adaptive = false;
  film.edge_spp = 1;  // every pixel from its centre alone
  RenderOptions sites = film;
  sites.photosites.per_pixel = 1;
  const ShadingTables shading = testing::UniformShading(0, s.sphere.triangles.size());
  RenderResult a, b;
  RenderInto(*s.world, s.table, s.world_from_cam, shading, testing::CoverageLighting(), film, a);
  RenderInto(*s.world, s.table, s.world_from_cam, shading, testing::CoverageLighting(), sites, b);
  EXPECT_EQ(a.ids.data, b.ids.data);
  EXPECT_EQ(a.depth.data, b.depth.data);
  const SrgbQuantizer& quantize = SrgbQuantizer::Get();
  int checked = 0;
  for (int y = 0; y < s.in.height; ++y) {
    for (int x = 0; x < s.in.width; ++x) {
      const int colour = MosaicColour(x, y);
      ASSERT_EQ(quantize(ToneMapAces(b.mosaic.at(x, y))), a.rgb.at(x, y, colour))
          << "pixel " << x << ", " << y;
      checked += b.mosaic.at(x, y) > 0.0f;
    }
  }
  EXPECT_GT(checked, 100);
}

// The photosites are a pure function of the frame: the same mosaic on one thread as on all.
TEST(PhotositeRenderTest, TheMosaicDoesNotDependOnTheThreadCount) {
  const SphereScene s;
  RenderOptions options;
  options.photosites.per_pixel = 2;
  options.photosites.cx = static_cast<float>(s.in.cx);
  options.photosites.cy = static_cast<float>(s.in.cy);
  options.photosites.red_magnification = 1.0005f;
  options.photosites.psf_sigma_px = 0.3f;
  options.seed = 11;
  const ShadingTables shading = testing::UniformShading(0, s.sphere.triangles.size());
  RenderResult all, one;
  RenderInto(*s.world, s.table, s.world_from_cam, shading, testing::CoverageLighting(), options,
             all);
  {
    tbb::global_control single(tbb::global_control::max_allowed_parallelism, 1);
    RenderInto(*s.world, s.table, s.world_from_cam, shading, testing::CoverageLighting(), options,
               one);
  }
  EXPECT_EQ(all.mosaic.data, one.mosaic.data);
  EXPECT_EQ(all.ids.data, one.ids.data);
}

TEST(SensorYaml, PresetsMappingsAndErrors) {
  const auto parse = [](const std::string& text) {
    YamlFile file = YamlFile::FromString(text, "cam.yaml");
    CameraConfig c = ParseCamera(file.Root());
    file.Finish();
    return c;
  };
  EXPECT_TRUE(parse("width: 640\nheight: 480\n").sensor.ideal);
  EXPECT_TRUE(parse("sensor: ideal\n").sensor.ideal);
  const CameraConfig imx = parse("sensor: imx728_like\n");
  EXPECT_FALSE(imx.sensor.ideal);
  EXPECT_EQ(imx.sensor.read_noise_e, SensorPreset("imx728_like").read_noise_e);
  const CameraConfig custom = parse(
      "sensor:\n  preset: imx728_like\n  read_noise_e: 4.5\n  demosaic: edge_aware\n"
      "  lateral_ca_px: [1.0, -0.5]\n  photosites_per_pixel: 1\n");
  EXPECT_EQ(custom.sensor.read_noise_e, 4.5);
  EXPECT_EQ(custom.sensor.demosaic, SensorOptions::Demosaic::kEdgeAware);
  EXPECT_EQ(custom.sensor.lateral_ca_px[1], -0.5);
  EXPECT_EQ(custom.sensor.photosites_per_pixel, 1);
  // The record: every field unless ideal.
  const nlohmann::ordered_json json = CameraConfigJson(custom);
  EXPECT_EQ(json["sensor"]["read_noise_e"], 4.5);
  EXPECT_EQ(json["sensor"]["demosaic"], "edge_aware");
  EXPECT_FALSE(CameraConfigJson(parse("sensor: ideal\n")).contains("sensor"));
  // Errors name the file, the line and the key.
  const auto error = [&](const std::string& text) {
    try {
      parse(text);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(error("sensor: imx999\n").find("cam.yaml:1"), std::string::npos);
  EXPECT_NE(error("sensor: imx999\n").find("unknown sensor preset"), std::string::npos);
  EXPECT_NE(error("sensor:\n  preset: imx728_like\n  read_noise_e: -1\n").find("cam.yaml:3"),
            std::string::npos);
  EXPECT_NE(error("sensor:\n  preset: imx728_like\n  read_noise_e: -1\n").find("sensor.read_noise_e"),
            std::string::npos);
  EXPECT_NE(error("sensor:\n  preset: imx728_like\n  demosaic: vng\n").find("sensor.demosaic"),
            std::string::npos);
  EXPECT_NE(error("sensor:\n  preset: imx728_like\n  noise: 3\n").find("sensor.noise"),
            std::string::npos);
  EXPECT_NE(error("sensor:\n  read_noise_e: 3\n").find("ideal sensor has no parameters"),
            std::string::npos);
}

}  // namespace
}  // namespace sparksim
