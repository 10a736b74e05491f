// The camera's shutter: its times against the conventions; rolling-shutter labels against a
// brute-force search over rows; a tiny sphere's rendered centroid under a rolling shutter on
// its label; the length of a motion-blur streak against the projected displacement.
#include <cmath>
#include <numbers>

#include <gtest/gtest.h>

#include "sparksim/core/error.h"
#include "sparksim/geometry/option_error.h"
#include "sparksim/geometry/shutter.h"
#include "sparksim/io/camera_io.h"
#include "sparksim/io/labels_json.h"
#include "sparksim/render/frame.h"
#include "sparksim/render/renderer.h"
#include "test_lighting.h"
#include "test_meshes.h"

namespace sparksim {
namespace {

std::string Source(const std::string& relative) {
  return std::string(SPARKSIM_SOURCE_DIR) + "/" + relative;
}

Shutter Rolling(double readout_s, double exposure_s = 0.0) {
  Shutter s;
  s.readout_s = readout_s;
  s.exposure_s = exposure_s;
  return s;
}

TEST(ShutterTest, TimesFollowTheTimestampConvention) {
  Shutter s = Rolling(0.030, 0.004);
  const int h = 1080;
  // middle: the middle row's mid-exposure is the timestamp; the window is symmetric.
  EXPECT_NEAR(s.MidExposureAt(0.5 * h - 0.5, h), 0.0, 1e-15);
  EXPECT_NEAR(s.WindowStart(), -0.017, 1e-15);
  EXPECT_NEAR(s.WindowEnd(), 0.017, 1e-15);
  // Row r is read out at the time of its centre: 30 ms / 1080 rows apart.
  EXPECT_NEAR(s.ReadoutAt(1.0, h) - s.ReadoutAt(0.0, h), 0.030 / h, 1e-15);
  EXPECT_NEAR(s.MidExposureOffset(h) + s.MidExposureSlope(h) * 700.0, s.MidExposureAt(700.0, h),
              1e-15);
  // readout_start: the top edge is read out at the timestamp.
  s.timestamp = Shutter::Timestamp::kReadoutStart;
  EXPECT_EQ(s.ReadoutAt(-0.5, h), 0.0);
  EXPECT_NEAR(s.WindowStart(), -0.004, 1e-15);
  EXPECT_NEAR(s.WindowEnd(), 0.030, 1e-15);
  // exposure_start: the top edge starts its exposure at the timestamp.
  s.timestamp = Shutter::Timestamp::kExposureStart;
  EXPECT_EQ(s.WindowStart(), 0.0);
  EXPECT_NEAR(s.WindowEnd(), 0.034, 1e-15);
  EXPECT_TRUE(Shutter{}.still());
  EXPECT_FALSE(Rolling(0.0, 0.001).still());
  EXPECT_THROW(Rolling(-0.001).Check(), OptionError);
  EXPECT_EQ(ParseShutterTimestamp("readout_start"), Shutter::Timestamp::kReadoutStart);
  EXPECT_THROW(ParseShutterTimestamp("sof"), std::invalid_argument);
}

// The camera YAML's shutter block, and a still shutter writes nothing new.
TEST(ShutterTest, CameraYamlReadsTheShutterAndAStillOneLeavesTheRecordAsItWas) {
  CameraConfig rig = LoadCameraYaml(Source("assets/cameras/eav24_front_left.yaml"));
  EXPECT_TRUE(rig.shutter.still());
  EXPECT_FALSE(CameraConfigJson(rig).contains("shutter"));
  YamlFile file = YamlFile::FromString(
      "width: 640\nheight: 360\nshutter: {exposure_ms: 2.5, readout_ms: 20, timestamp: "
      "readout_start}\n",
      "cam.yaml");
  const CameraConfig c = ParseCamera(file.Root());
  EXPECT_DOUBLE_EQ(c.shutter.exposure_s, 0.0025);
  EXPECT_DOUBLE_EQ(c.shutter.readout_s, 0.020);
  EXPECT_EQ(c.shutter.timestamp, Shutter::Timestamp::kReadoutStart);
  EXPECT_EQ(CameraConfigJson(c)["shutter"]["timestamp"], "readout_start");
  YamlFile bad = YamlFile::FromString("shutter: {readout_ms: -1}\n", "bad.yaml");
  try {
    ParseCamera(bad.Root());
    ADD_FAILURE() << "negative readout accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 1);
    EXPECT_EQ(e.key(), "shutter.readout_ms");
  }
}

struct RollingFixture {
  CarAsset car = LoadCarAsset(Source("assets/eav24/eav24.glb"));
  Stage stage{LoadScene(Source("scenes/yas_marina_straight.yaml")), car};
};

RollingFixture& Shared() {
  static RollingFixture f;
  return f;
}

// The image row of car 0's point `p_car` seen at time t along the placed frame's poses.
double RowAt(const Camera& camera, const World& world, const PoseTrajectory& world_from_cam,
             const Eigen::Vector3d& p_car, double t) {
  return camera.Project(world_from_cam.At(t).inverse() * (world.WorldFromCar(0, t) * p_car)).uv.y();
}

// Brute force: every row of the image at its own time; the point is where the row it lands on
// is the row it was traced at. Scans in quarter rows for the sign change nearest `near_v`,
// then bisects.
std::optional<Eigen::Vector2d> BruteForceImage(const Camera& camera, const World& world,
                                               const PoseTrajectory& world_from_cam,
                                               const Shutter& shutter,
                                               const Eigen::Vector3d& p_car, double near_v) {
  const int h = camera.intrinsics().height;
  const auto g = [&](double v) {
    return RowAt(camera, world, world_from_cam, p_car, shutter.MidExposureAt(v, h)) - v;
  };
  std::optional<std::pair<double, double>> bracket;
  double prev_v = -0.5, prev_g = g(prev_v);
  for (double v = -0.25; v <= h - 0.5; v += 0.25) {
    const double gv = g(v);
    if ((prev_g <= 0.0) != (gv <= 0.0)) {
      if (!bracket || std::abs(v - near_v) < std::abs(bracket->second - near_v)) {
        bracket = std::make_pair(prev_v, v);
      }
    }
    prev_v = v;
    prev_g = gv;
  }
  if (!bracket) return std::nullopt;
  double lo = bracket->first, hi = bracket->second;
  const bool lo_negative = g(lo) <= 0.0;
  for (int i = 0; i < 80; ++i) {
    const double mid = 0.5 * (lo + hi);
    ((g(mid) <= 0.0) == lo_negative ? lo : hi) = mid;
  }
  const double t = shutter.MidExposureAt(0.5 * (lo + hi), h);
  return camera.Project(world_from_cam.At(t).inverse() * (world.WorldFromCar(0, t) * p_car)).uv;
}

// A keypoint's label is the image of the row whose time puts it on that row: against the
// brute-force search, 5-120 m, ego yaw rates to 1 rad/s, 30 ms readout, the car moving across.
TEST(RollingShutterLabelTest, KeypointsAreOnTheRowWhoseTimeImagesThem) {
  RollingFixture& f = Shared();
  CameraConfig rig = LoadCameraYaml(Source("assets/cameras/eav24_front_left.yaml"));
  rig.shutter = Rolling(0.030, 0.002);
  FrameOptions options;
  options.images = false;
  const FramePipeline pipeline(f.car, rig, options);
  const Camera& camera = pipeline.camera().camera();
  int checked = 0;
  double largest_shift = 0.0;  // against the still camera's labels at the timestamp
  for (const double yaw_rate : {0.0, 0.5, 1.0}) {
    for (const double range : {5.0, 10.0, 20.0, 40.0, 80.0, 120.0}) {
      FramePlan plan;
      plan.ego = {200.0, 0.0, 0.0};
      plan.ego_rate = {70.0, 0.0, yaw_rate};
      PlannedCar car;
      car.pose = {200.0 + range + 2.0, std::min(0.25 * range, 5.0), 0.4};
      car.rate = {55.0, 4.0, -0.3};  // closing at 15 m/s, moving left, turning
      plan.cars = {car};
      const PlacedFrame placed = pipeline.Place(f.stage, plan);
      Frame frame;
      pipeline.Shoot(f.stage, plan, placed, 0, 0, frame);
      ASSERT_EQ(frame.labels.cars.size(), 1u);
      const CarLabel& label = frame.labels.cars[0];
      ASSERT_TRUE(label.label_time_s.has_value());
      EXPECT_GE(*label.label_time_s, rig.shutter.WindowStart());
      EXPECT_LE(*label.label_time_s, rig.shutter.WindowEnd());
      const FrameLabels still = pipeline.labeler().Label(f.stage.world(), camera,
                                                         placed.world_from_cam, 0.0);
      for (int k = 0; k < kNumKeypoints; ++k) {
        const KeypointLabel& kp = label.keypoints[k];
        if (kp.vis == 0) continue;
        const std::optional<Eigen::Vector2d> expected =
            BruteForceImage(camera, f.stage.world(), placed.world_from_cam_motion, rig.shutter,
                            f.car.keypoints[k], kp.uv.y());
        ASSERT_TRUE(expected.has_value()) << range << " m, keypoint " << k;
        EXPECT_LT((kp.uv - *expected).norm(), 1e-3)
            << range << " m, " << yaw_rate << " rad/s, keypoint " << k << ": " << kp.uv.transpose()
            << " against " << expected->transpose();
        largest_shift = std::max(largest_shift, (kp.uv - still.cars[0].keypoints[k].uv).norm());
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 100);
  EXPECT_GT(largest_shift, 5.0);  // the rolling shutter moves keypoints by pixels here
}

// Labels-only frames through a rolling shutter are the labels of the rendered frame, and
// labels.json carries the label time.
TEST(RollingShutterLabelTest, LabelTimeIsWrittenAndReadBack) {
  RollingFixture& f = Shared();
  CameraConfig rig = LoadCameraYaml(Source("assets/cameras/eav24_front_left.yaml"));
  rig.shutter = Rolling(0.020);
  FrameOptions options;
  options.images = false;
  const FramePipeline pipeline(f.car, rig, options);
  FramePlan plan;
  plan.ego = {200.0, 0.0, 0.0};
  plan.ego_rate = {60.0, 0.0, 0.3};
  PlannedCar car;
  car.pose = {230.0, 2.0, 0.0};
  car.rate = {50.0, 0.0, 0.0};
  plan.cars = {car};
  Frame frame;
  pipeline.Make(f.stage, plan, 0, frame);
  const std::string text = FrameLabelsToJson(frame.labels);
  EXPECT_NE(text.find("\"label_time_s\""), std::string::npos);
  const FrameLabels back = FrameLabelsFromJson(text);
  ASSERT_TRUE(back.cars[0].label_time_s.has_value());
  EXPECT_EQ(*back.cars[0].label_time_s, *frame.labels.cars[0].label_time_s);
  EXPECT_EQ(FrameLabelsToJson(back), text);
  // world_from_car is the pose at the timestamp; cam_from_car the car as seen at its time.
  const Eigen::Isometry3d at_timestamp = f.stage.world().WorldFromCar(0, 0.0);
  EXPECT_TRUE(frame.labels.cars[0].world_from_car.isApprox(at_timestamp, 1e-12));
  // The camera's motion: the rows' times (20 ms over 1080 rows, the middle row's mid-exposure
  // at the timestamp) and the ego's odometry in the camera frame (60 m/s along the optical
  // axis, 0.3 rad/s about the camera's -y, up), read back by both readers.
  const CameraMotion& m = frame.labels.camera_motion;
  EXPECT_NEAR(m.row_time_per_row_s, 0.020 / rig.intrinsics.height, 1e-15);
  EXPECT_NEAR(m.RowTime(0.5 * rig.intrinsics.height - 0.5), 0.0, 1e-12);
  EXPECT_NEAR(m.velocity.z(), 60.0, 0.05);
  EXPECT_NEAR(m.angular_velocity.y(), -0.3, 1e-3);
  EXPECT_NE(text.find("\"camera_motion\""), std::string::npos);
  EXPECT_EQ(back.camera_motion.velocity, m.velocity);
  EXPECT_EQ(back.camera_motion.angular_velocity, m.angular_velocity);
  EXPECT_EQ(back.camera_motion.row_time_offset_s, m.row_time_offset_s);
  // A still frame has none.
  Frame still;
  FramePipeline(f.car, LoadCameraYaml(Source("assets/cameras/eav24_front_left.yaml")), options)
      .Make(f.stage, plan, 0, still);
  EXPECT_TRUE(still.labels.camera_motion.still());
  EXPECT_EQ(FrameLabelsToJson(still.labels).find("camera_motion"), std::string::npos);
}

// kMotionSamples times spread evenly over the shutter's window, as PlaceFrame samples them.
std::vector<double> WindowTimes(const Shutter& shutter) {
  std::vector<double> times;
  for (int i = 0; i < kMotionSamples; ++i) {
    const double f = i / (kMotionSamples - 1.0);
    times.push_back(shutter.WindowStart() * (1.0 - f) + shutter.WindowEnd() * f);
  }
  return times;
}

// A camera whose axes are those of the vehicle frame looking along +x, 1 m up, turning left at
// `yaw_rate` over the shutter's window.
PoseTrajectory TurningCamera(double yaw_rate, const Shutter& shutter) {
  const std::vector<double> times = WindowTimes(shutter);
  std::vector<Eigen::Isometry3d> poses;
  for (const double t : times) {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = Eigen::AngleAxisd(yaw_rate * t, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
                    VehicleFromCamRotation(0.0, 0.0, 0.0);
    pose.translation() = Eigen::Vector3d(0.0, 0.0, 1.0);
    poses.push_back(pose);
  }
  return PoseTrajectory(times, poses);
}

// A car (here a small sphere at the car frame's origin) at `start` moving at `velocity` (m/s)
// over the shutter's window.
PoseTrajectory MovingPoint(const Eigen::Vector3d& start, const Eigen::Vector3d& velocity,
                           const Shutter& shutter) {
  const std::vector<double> times = WindowTimes(shutter);
  std::vector<Eigen::Isometry3d> poses;
  for (const double t : times) {
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.translation() = start + velocity * t;
    poses.push_back(pose);
  }
  return PoseTrajectory(times, poses);
}

using testing::CoverageLighting;

ShadingTables WhiteShading(std::size_t car_triangles) {
  return testing::UniformShading(0, car_triangles);
}

double Coverage(const RenderResult& r, int x, int y) {
  return testing::SrgbDecode(r.rgb.at(x, y, 0) / 255.0);
}

// Coverage-weighted mean and variance of u and v over a window around `centre`.
struct Moments {
  Eigen::Vector2d mean, variance;
  double sum = 0.0;
};
Moments ImageMoments(const RenderResult& r, const Eigen::Vector2d& centre, int half) {
  Moments m;
  Eigen::Vector2d s1 = Eigen::Vector2d::Zero(), s2 = Eigen::Vector2d::Zero();
  for (int y = std::max(0, int(centre.y()) - half); y <= std::min(r.rgb.height - 1, int(centre.y()) + half); ++y) {
    for (int x = std::max(0, int(centre.x()) - half); x <= std::min(r.rgb.width - 1, int(centre.x()) + half); ++x) {
      const double c = Coverage(r, x, y);
      m.sum += c;
      s1 += c * Eigen::Vector2d(x, y);
      s2 += c * Eigen::Vector2d(double(x) * x, double(y) * y);
    }
  }
  m.mean = s1 / m.sum;
  m.variance = s2 / m.sum - m.mean.cwiseProduct(m.mean);
  return m;
}

// Under a 30 ms rolling shutter with the camera turning at 1 rad/s and the spheres moving
// across, each tiny sphere's rendered centroid lands on its rolling-shutter label (the
// brute-force image of its centre) within 0.1 px, up to 15 px from where a global shutter
// at the timestamp puts it.
TEST(RollingShutterRenderTest, TinySphereCentroidLandsOnItsLabel) {
  CameraIntrinsics in;  // 1920 x 1080, pinhole
  const Camera camera(in);
  const RayTable table(camera);
  const Shutter shutter = Rolling(0.030);
  const PoseTrajectory world_from_cam = TurningCamera(1.0, shutter);
  TriangleMesh sphere;
  testing::AddSphere(sphere, Eigen::Vector3f::Zero(), 0.03f, 4);
  World world(TriangleMesh{}, sphere);
  // Spheres 10 m ahead at several image heights, moving left at 20 m/s.
  std::vector<PoseTrajectory> cars;
  for (const double up : {3.0, 1.5, 0.0, -0.5}) {
    for (const double left : {2.5, -3.0}) {
      cars.push_back(MovingPoint({10.0, left, 1.0 + up}, {0.0, 20.0, 0.0}, shutter));
    }
  }
  world.SetCars(cars);
  RenderOptions options;
  options.edge_spp = 64;
  RenderResult r;
  RenderInto(world, table, world_from_cam, shutter, WhiteShading(sphere.triangles.size()),
             CoverageLighting(), options, r);
  double largest_shift = 0.0;
  for (std::size_t k = 0; k < cars.size(); ++k) {
    // The brute-force image of car k's centre.
    const auto row = [&](double t) {
      return camera.Project(world_from_cam.At(t).inverse() * world.WorldFromCar(int(k), t).translation())
          .uv;
    };
    double lo = -0.5, hi = in.height - 0.5;
    const auto g = [&](double v) { return row(shutter.MidExposureAt(v, in.height)).y() - v; };
    ASSERT_LT(g(lo) * g(hi), 0.0) << "sphere " << k;
    for (int i = 0; i < 80; ++i) {
      const double mid = 0.5 * (lo + hi);
      ((g(mid) > 0.0) == (g(lo) > 0.0) ? lo : hi) = mid;
    }
    const Eigen::Vector2d expected = row(shutter.MidExposureAt(lo, in.height));
    const Moments m = ImageMoments(r, expected, 12);
    ASSERT_GT(m.sum, 10.0) << "sphere " << k << " not rendered";
    EXPECT_LT((m.mean - expected).norm(), 0.1)
        << "sphere " << k << " centroid " << m.mean.transpose() << " expected " << expected.transpose();
    largest_shift = std::max(largest_shift, (expected - row(0.0)).norm());
  }
  EXPECT_GT(largest_shift, 10.0);  // a global shutter at the timestamp would miss by that much
}

// A sphere moving at constant velocity across the image with a 10 ms exposure (global
// shutter): its streak's length, from the growth of the image's variance along the motion
// (a box of length L adds L^2 / 12), equals the projected displacement within 0.5 px.
TEST(MotionBlurRenderTest, StreakLengthIsTheProjectedDisplacement) {
  const CameraIntrinsics in = ScaleIntrinsics(CameraIntrinsics{}, 1.0 / 3.0);  // 640 x 360
  const Camera camera(in);
  const RayTable table(camera);
  const Shutter shutter = Rolling(0.0, 0.010);
  const PoseTrajectory world_from_cam = TurningCamera(0.0, shutter);
  TriangleMesh sphere;
  testing::AddSphere(sphere, Eigen::Vector3f::Zero(), 0.1f, 4);
  World world(TriangleMesh{}, sphere);
  RenderOptions options;
  options.adaptive = false;  // every pixel 64 samples, stratified in time
  options.edge_spp = 64;
  const ShadingTables shading = WhiteShading(sphere.triangles.size());
  for (const double speed : {15.0, 40.0}) {
    const PoseTrajectory moving = MovingPoint({12.0, 0.5, 1.2}, {0.0, speed, 0.0}, shutter);
    const PoseTrajectory at_rest(moving.At(0.0));
    RenderResult blurred, still;
    world.SetCars(std::vector<PoseTrajectory>{moving});
    RenderInto(world, table, world_from_cam, shutter, shading, CoverageLighting(), options,
               blurred);
    world.SetCars(std::vector<PoseTrajectory>{at_rest});
    RenderInto(world, table, world_from_cam, shutter, shading, CoverageLighting(), options, still);
    const auto image = [&](double t) {
      return camera.Project(world_from_cam.At(t).inverse() * moving.At(t).translation()).uv;
    };
    const double displacement = (image(shutter.WindowEnd()) - image(shutter.WindowStart())).norm();
    const Moments b = ImageMoments(blurred, image(0.0), 25);
    const Moments s = ImageMoments(still, image(0.0), 25);
    const double length = std::sqrt(12.0 * (b.variance.x() - s.variance.x()));
    EXPECT_GT(displacement, 5.0);
    EXPECT_NEAR(length, displacement, 0.5) << speed << " m/s";
    EXPECT_NEAR(b.mean.x(), image(0.0).x(), 0.1);  // the exposure is centred on the timestamp
    EXPECT_NEAR(b.sum, s.sum, 0.02 * s.sum);       // blur moves light, it does not make it
  }
}

}  // namespace
}  // namespace sparksim
