// Camera model: Project() against cv::projectPoints, the inverse PixelRay() over the whole
// image, the valid region of the distortion model, the ray table, and camera YAML.
#include "sparksim/geometry/camera.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include "sparksim/core/error.h"
#include "sparksim/io/camera_io.h"

namespace sparksim {
namespace {

struct DistortionSet {
  const char* name;
  std::vector<double> dist;
};

// The sets every test runs over: none, the shipped mild barrel, a strong barrel (k1 = -0.35,
// stabilised by k2 and k3 so the whole 70 deg image stays inside the valid region), tangential
// terms, and the 8-coefficient rational model.
const std::vector<DistortionSet>& Sets() {
  static const std::vector<DistortionSet> sets = {
      {"pinhole", {}},
      {"mild_barrel", {-0.08, 0.012, 0.0, 0.0, 0.0}},
      {"strong_barrel", {-0.35, 0.12, 0.0, 0.0, -0.015}},
      {"tangential", {-0.12, 0.03, 0.0025, -0.0018, 0.0}},
      {"rational", {0.25, -0.08, 0.001, 0.0015, 0.01, 0.6, -0.05, 0.02}},
  };
  return sets;
}

CameraIntrinsics Intrinsics(const std::vector<double>& dist) {
  CameraIntrinsics in;  // 1920x1080, fx = fy = 1371, principal point at the centre
  in.cx = 962.25;       // slightly off-centre, so cx/cy cannot be confused with w/2
  in.cy = 537.75;
  in.fy = 1369.5;
  in.dist = dist;
  return in;
}

void PrintTo(const DistortionSet& set, std::ostream* os) { *os << set.name; }

class CameraSetTest : public ::testing::TestWithParam<DistortionSet> {};

TEST_P(CameraSetTest, ProjectEqualsCvProjectPoints) {
  const CameraIntrinsics in = Intrinsics(GetParam().dist);
  const Camera camera(in);
  std::vector<cv::Point3d> points;
  // A dense grid of directions covering the image and beyond, at several depths.
  for (double x = -0.9; x <= 0.9; x += 0.03) {
    for (double y = -0.55; y <= 0.55; y += 0.03) {
      for (double z : {0.7, 5.0, 58.0, 120.0}) points.emplace_back(x * z, y * z, z);
    }
  }
  std::vector<cv::Point2d> expected;
  const cv::Mat k = (cv::Mat_<double>(3, 3) << in.fx, 0, in.cx, 0, in.fy, in.cy, 0, 0, 1);
  cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), k, in.dist, expected);
  double max_error = 0.0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Projection p = camera.Project({points[i].x, points[i].y, points[i].z});
    EXPECT_TRUE(p.in_front);
    max_error = std::max(max_error, std::hypot(p.uv.x() - expected[i].x, p.uv.y() - expected[i].y));
  }
  EXPECT_LE(max_error, 1e-6) << GetParam().name;
}

TEST_P(CameraSetTest, PixelRayRoundTripsOverTheWholeImage) {
  const Camera camera(Intrinsics(GetParam().dist));
  double max_error = 0.0;
  int count = 0;
  auto check = [&](double u, double v) {
    const std::optional<Eigen::Vector3d> ray = camera.PixelRay(u, v);
    ASSERT_TRUE(ray.has_value()) << GetParam().name << " at " << u << "," << v;
    EXPECT_DOUBLE_EQ(ray->z(), 1.0);
    const Projection p = camera.Project(*ray * 37.0);
    EXPECT_TRUE(p.in_model);
    max_error = std::max(max_error, (p.uv - Eigen::Vector2d(u, v)).norm());
    ++count;
  };
  // Every 4th pixel, plus the exact image border (pixel edges at -0.5 and size - 0.5).
  for (int v = 0; v < 1080; v += 4)
    for (int u = 0; u < 1920; u += 4) check(u + 0.25, v + 0.75);
  for (double u : {-0.5, 1919.5})
    for (int v = 0; v <= 1080; v += 8) check(u, v - 0.5);
  for (double v : {-0.5, 1079.5})
    for (int u = 0; u <= 1920; u += 8) check(u - 0.5, v);
  EXPECT_GT(count, 130000);
  EXPECT_LE(max_error, 1e-4) << GetParam().name;
}

TEST_P(CameraSetTest, RayTableInterpolatesTheExactInverse) {
  const Camera camera(Intrinsics(GetParam().dist));
  const RayTable table(camera);
  EXPECT_DOUBLE_EQ(table.valid_fraction(), 1.0);
  double max_error = 0.0;
  for (double v = -0.5; v < 1079.5; v += 13.37) {
    for (double u = -0.5; u < 1919.5; u += 17.71) {
      const std::optional<Eigen::Vector3f> ray = table.Ray(u, v);
      ASSERT_TRUE(ray.has_value());
      const Projection p = camera.Project(ray->cast<double>());
      max_error = std::max(max_error, (p.uv - Eigen::Vector2d(u, v)).norm());
    }
  }
  // Measured: 1.4e-4 px (pinhole: float storage) to 1.6e-3 px (rational model: bilinear
  // interpolation of its stronger curvature).
  EXPECT_LE(max_error, 2.5e-3) << GetParam().name;
}

// The bound holds the projection of every point of the rectangle (a 33 x 33 grid, edges and
// corners included) for rectangles across the image, and is tight for a small one (about
// 5 x 3 px): beyond the grid's own box by the margin and less than its size (|x| times the
// spread of the distortion factor over the rectangle: under 10 % with the shipped lens, mild
// barrel; up to 55 % with the rational model far off-centre).
TEST_P(CameraSetTest, BoundProjectionHoldsEveryPointOfTheRectangle) {
  const bool shipped = std::string(GetParam().name) == "mild_barrel";
  const Camera camera(Intrinsics(GetParam().dist));
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> centre(-0.65, 0.65), size(0.0, 0.25);
  int bounded = 0;
  for (int i = 0; i < 300; ++i) {
    const bool small = i % 3 == 0;
    const Eigen::Vector2d c(centre(rng), 0.6 * centre(rng));
    const Eigen::Vector2d half =
        small ? Eigen::Vector2d(0.002, 0.001) : Eigen::Vector2d(size(rng), size(rng));
    const Eigen::AlignedBox2d xy(c - half, c + half);
    const std::optional<Eigen::AlignedBox2d> bound = camera.BoundProjection(xy, 1e-3);
    if (!bound) {
      // Only where the rectangle reaches the edge of the valid region.
      ASSERT_GE((c.cwiseAbs() + half).norm(), camera.valid_radius() * (1.0 - 1e-6)) << i;
      continue;
    }
    ++bounded;
    Eigen::AlignedBox2d points;
    for (int a = 0; a <= 32; ++a) {
      for (int b = 0; b <= 32; ++b) {
        const Eigen::Vector2d q =
            xy.min() + (xy.max() - xy.min()).cwiseProduct(Eigen::Vector2d(a / 32.0, b / 32.0));
        const Projection p = camera.Project(Eigen::Vector3d(q.x(), q.y(), 1.0));
        ASSERT_TRUE(bound->contains(p.uv)) << i << " " << a << " " << b;
        points.extend(p.uv);
      }
    }
    if (small) {
      for (int k = 0; k < 2; ++k) {
        const double slack = 1e-3 + (points.max()[k] - points.min()[k]);
        EXPECT_LT(points.min()[k] - bound->min()[k], slack) << i;
        EXPECT_LT(bound->max()[k] - points.max()[k], slack) << i;
        if (shipped) {
          EXPECT_LT(bound->max()[k] - points.max()[k],
                    1e-3 + 0.1 * (points.max()[k] - points.min()[k]));
        }
      }
    }
  }
  EXPECT_GT(bounded, 200);
}

INSTANTIATE_TEST_SUITE_P(DistortionSets, CameraSetTest, ::testing::ValuesIn(Sets()),
                         [](const auto& info) { return std::string(info.param.name); });

TEST(CameraTest, PointsBehindTheCameraAreFlagged) {
  const Camera camera(Intrinsics({-0.08, 0.012, 0, 0, 0}));
  EXPECT_FALSE(camera.Project({1.0, 0.5, -10.0}).in_front);
  EXPECT_FALSE(camera.Project({1.0, 0.5, 0.0}).in_front);
  EXPECT_TRUE(camera.Project({1.0, 0.5, 1e-9}).in_front);
}

TEST(CameraTest, PinholeHasNoFold) {
  const Camera camera(Intrinsics({}));
  EXPECT_TRUE(std::isinf(camera.valid_radius()));
}

// k1 = -0.35 alone folds at r = 1/sqrt(3 * 0.35): d/dr [r (1 - 0.35 r^2)] = 0. Its largest
// distorted radius, 0.6507, is inside the image's corner radius (0.80), so the corners have no
// ray; they must be reported, while everything inside still round-trips.
TEST(CameraTest, StrongBarrelWithoutHigherTermsReportsRaysOutsideTheValidRegion) {
  const Camera camera(Intrinsics({-0.35, 0.0, 0.0, 0.0, 0.0}));
  const double fold = 1.0 / std::sqrt(3.0 * 0.35);
  EXPECT_NEAR(camera.valid_radius(), fold, 1e-9);
  const double max_distorted = fold * (1.0 - 0.35 * fold * fold);
  int valid = 0;
  int invalid = 0;
  for (int v = 0; v < 1080; v += 6) {
    for (int u = 0; u < 1920; u += 6) {
      const double m = std::hypot((u - 962.25) / 1371.0, (v - 537.75) / 1369.5);
      const std::optional<Eigen::Vector3d> ray = camera.PixelRay(u, v);
      if (m < max_distorted - 1e-3) {
        ASSERT_TRUE(ray.has_value()) << u << "," << v;
        EXPECT_LE((camera.Project(*ray).uv - Eigen::Vector2d(u, v)).norm(), 1e-4);
        ++valid;
      } else if (m > max_distorted + 1e-3) {
        EXPECT_FALSE(ray.has_value()) << u << "," << v;
        ++invalid;
      }
    }
  }
  EXPECT_GT(valid, 10000);
  EXPECT_GT(invalid, 1000);
  // A point beyond the fold projects (as OpenCV would) but is flagged outside the model.
  EXPECT_FALSE(camera.Project({1.2, 0.0, 1.0}).in_model);
  EXPECT_TRUE(camera.Project({0.9, 0.0, 1.0}).in_model);
  const RayTable table(camera);
  EXPECT_GT(table.valid_fraction(), 0.5);
  EXPECT_LT(table.valid_fraction(), 1.0);
  EXPECT_FALSE(table.Ray(-0.5, -0.5).has_value());
}

// Project flags in_model exactly when |xy| < valid_radius(), also within a few ulps of the
// radius (it compares the squared norm with a threshold found at construction).
TEST(CameraTest, InModelIsExactAtTheValidRadius) {
  const Camera camera(Intrinsics({-0.35, 0.0, 0.0, 0.0, 0.0}));
  const double r = camera.valid_radius();
  ASSERT_TRUE(std::isfinite(r));
  int inside = 0, outside = 0;
  for (const double angle : {0.0, 0.3, 0.7854, 1.0, 2.0, 3.0, 4.5, 6.0}) {
    for (int step = -40; step <= 40; ++step) {
      const double radius = r * (1.0 + step * 1e-16);
      const Eigen::Vector3d p(radius * std::cos(angle), radius * std::sin(angle), 1.0);
      const bool expected = Eigen::Vector2d(p.x(), p.y()).norm() < r;
      ASSERT_EQ(camera.Project(p).in_model, expected) << angle << " " << step;
      (expected ? inside : outside) += 1;
    }
  }
  EXPECT_GT(inside, 100);
  EXPECT_GT(outside, 100);
}

// A lens whose valid radius is zero or tiny (an absurd tangential term passes Check) is built
// at once and flags in_model as |xy| < valid_radius() does.
TEST(CameraTest, TinyValidRadiusIsExactToo) {
  for (const double p1 : {1e20, 1e30}) {
    const Camera camera(Intrinsics({0.0, 0.0, p1, 0.0}));
    const double r = camera.valid_radius();
    ASSERT_LT(r, 1e-19) << p1;
    for (const double x : {0.0, 0.5 * r, r, 2.0 * r, 1e-30, 0.01}) {
      const Eigen::Vector3d p(x, 0.0, 1.0);
      EXPECT_EQ(camera.Project(p).in_model, std::abs(x) < r) << p1 << " " << x;
    }
  }
}

// A rectangle reaching the edge of the valid region has no bound; one just inside it has.
TEST(CameraTest, BoundProjectionStopsAtTheValidRadius) {
  CameraIntrinsics in;
  in.dist = {-0.35, 0.0, 0.0, 0.0, 0.0};  // r (1 - 0.35 r^2) folds at r = 1 / sqrt(1.05)
  const Camera camera(in);
  const double r = camera.valid_radius();
  ASSERT_NEAR(r, 1.0 / std::sqrt(1.05), 1e-6);
  const Eigen::Vector2d half(0.01, 0.01);
  for (const double angle : {0.0, 0.7, 2.0, 4.0}) {
    const Eigen::Vector2d dir(std::cos(angle), std::sin(angle));
    const Eigen::Vector2d inside = dir * (r - 0.05), across = dir * r;
    EXPECT_TRUE(camera.BoundProjection(Eigen::AlignedBox2d(inside - half, inside + half), 0.0))
        << angle;
    EXPECT_FALSE(camera.BoundProjection(Eigen::AlignedBox2d(across - half, across + half), 0.0))
        << angle;
  }
}

TEST(CameraTest, ImageBorderFollowsThePixelCentreConvention) {
  const Camera camera(Intrinsics({}));
  EXPECT_TRUE(camera.InImage({-0.5, -0.5}));
  EXPECT_FALSE(camera.InImage({-0.5 - 1e-9, 10}));
  EXPECT_TRUE(camera.InImage({1919.5 - 1e-9, 1079.5 - 1e-9}));
  EXPECT_FALSE(camera.InImage({1919.5, 10}));
  EXPECT_FALSE(camera.InImage({10, 1079.5}));
}

TEST(CameraTest, CheckRejectsBadIntrinsics) {
  CameraIntrinsics in;
  in.dist = {0.1, 0.2, 0.3};
  EXPECT_THROW(Camera{in}, std::invalid_argument);
  in.dist = {};
  in.fx = 0;
  EXPECT_THROW(Camera{in}, std::invalid_argument);
  in.fx = 1000;
  in.width = 0;
  EXPECT_THROW(Camera{in}, std::invalid_argument);
}

TEST(CameraYamlTest, ShippedDefaultCameraMatchesTheDesign) {
  const CameraConfig c =
      LoadCameraYaml(std::string(SPARKSIM_SOURCE_DIR) + "/assets/cameras/eav24_front_left.yaml");
  EXPECT_EQ(c.name, "eav24_front_left");
  EXPECT_EQ(c.intrinsics.width, 1920);
  EXPECT_EQ(c.intrinsics.height, 1080);
  EXPECT_NEAR(c.intrinsics.fx, 960.0 / std::tan(35.0 * M_PI / 180.0), 0.5);  // 70 deg HFOV
  EXPECT_DOUBLE_EQ(c.intrinsics.cx, 959.5);
  EXPECT_DOUBLE_EQ(c.intrinsics.cy, 539.5);
  EXPECT_LT(c.intrinsics.dist[0], 0.0);  // barrel
  EXPECT_TRUE(c.vehicle_from_cam.translation().isApprox(Eigen::Vector3d(0.62, 0.16, 0.66)));
  // Looking forward: the optical axis is vehicle +x, image right is vehicle -y, down is -z.
  const Eigen::Matrix3d r = c.vehicle_from_cam.linear();
  EXPECT_TRUE((r * Eigen::Vector3d::UnitZ()).isApprox(Eigen::Vector3d::UnitX()));
  EXPECT_TRUE((r * Eigen::Vector3d::UnitX()).isApprox(-Eigen::Vector3d::UnitY()));
  EXPECT_TRUE((r * Eigen::Vector3d::UnitY()).isApprox(-Eigen::Vector3d::UnitZ()));
  // The whole image is inside the valid region of the shipped distortion.
  const Camera camera(c.intrinsics);
  EXPECT_TRUE(camera.PixelRay(-0.5, -0.5).has_value());
}

TEST(CameraYamlTest, PitchDownLooksBelowTheHorizon) {
  const Eigen::Matrix3d r = VehicleFromCamRotation(0.0, 10.0 * M_PI / 180.0, 0.0);
  const Eigen::Vector3d axis = r * Eigen::Vector3d::UnitZ();
  EXPECT_NEAR(axis.z(), -std::sin(10.0 * M_PI / 180.0), 1e-12);
  const Eigen::Matrix3d yawed = VehicleFromCamRotation(0.3, 0.0, 0.0);
  EXPECT_NEAR((yawed * Eigen::Vector3d::UnitZ()).y(), std::sin(0.3), 1e-12);  // left
}

std::string WriteTemp(const std::string& name, const std::string& text) {
  const std::string path = (std::filesystem::temp_directory_path() / name).string();
  std::ofstream(path) << text;
  return path;
}

TEST(CameraYamlTest, HfovSetsTheFocalLength) {
  const std::string path = WriteTemp("cam_hfov.yaml", "width: 1000\nheight: 500\nhfov_deg: 90\n");
  const CameraConfig c = LoadCameraYaml(path);
  EXPECT_NEAR(c.intrinsics.fx, 500.0, 1e-9);
  EXPECT_DOUBLE_EQ(c.intrinsics.cx, 499.5);
}

TEST(CameraYamlTest, BadFilesNameFileLineAndKey) {
  auto error_of = [](const std::string& text) {
    const std::string path = WriteTemp("cam_bad.yaml", text);
    try {
      LoadCameraYaml(path);
    } catch (const InputError& e) {
      return std::make_pair(std::string(e.what()), e.line());
    }
    return std::make_pair(std::string("no error"), 0);
  };
  auto [unknown, unknown_line] = error_of("width: 100\nheight: 50\nfocal: 3\n");
  EXPECT_NE(unknown.find("cam_bad.yaml:3"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("'focal'"), std::string::npos) << unknown;
  EXPECT_EQ(unknown_line, 3);
  auto [nested, nested_line] = error_of("width: 100\nvehicle_from_cam:\n  translation: [1, 2]\n");
  EXPECT_NE(nested.find("vehicle_from_cam.translation"), std::string::npos) << nested;
  EXPECT_EQ(nested_line, 3);
  auto [dist, dist_line] = error_of("distortion: [0.1, 0.2, 0.3]\n");
  EXPECT_NE(dist.find("'distortion'"), std::string::npos) << dist;
  auto [type, type_line] = error_of("width: wide\n");
  EXPECT_NE(type.find("expected an integer"), std::string::npos) << type;
  auto [typo, typo_line] = error_of("vehicle_from_cam:\n  yaw: 3\n");
  EXPECT_NE(typo.find("vehicle_from_cam.yaw"), std::string::npos) << typo;
  EXPECT_EQ(typo_line, 2);
  EXPECT_THROW(LoadCameraYaml("/nonexistent/camera.yaml"), InputError);
}

}  // namespace
}  // namespace sparksim

namespace sparksim {
namespace {

// A camera whose image would not fit in memory, or whose field of view images no car, is
// refused before anything is allocated.
TEST(CameraBoundsTest, HugeImagesAndDegenerateFieldsOfViewAreRefused) {
  CameraIntrinsics c;
  c.width = 1920;
  c.height = 1080;
  c.fx = c.fy = 1371.0;
  c.cx = 959.5;
  c.cy = 539.5;
  EXPECT_NO_THROW(c.Check());
  CameraIntrinsics huge = c;
  huge.width = 100000;
  EXPECT_THROW(huge.Check(), std::invalid_argument);
  huge.width = 16000;
  huge.height = 16000;  // 256 M pixels, each side within bounds
  EXPECT_THROW(huge.Check(), std::invalid_argument);
  CameraIntrinsics wide = c;
  wide.fx = 1.0;  // a field of view of 179.9 deg
  EXPECT_THROW(wide.Check(), std::invalid_argument);
  CameraIntrinsics narrow = c;
  narrow.fx = narrow.fy = 1e9;
  EXPECT_THROW(narrow.Check(), std::invalid_argument);
}

}  // namespace
}  // namespace sparksim
