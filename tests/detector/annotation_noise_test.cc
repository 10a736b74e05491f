#include "sparksim/detector/annotation_noise.h"

#include <cmath>

#include <gtest/gtest.h>

#include "detector_test_util.h"
#include "sparksim/geometry/camera.h"
#include "sparksim/geometry/option_error.h"

namespace sparksim {
namespace {

// The default front camera (1920 x 1080, 70 deg) with some barrel distortion.
CameraIntrinsics FrontCamera() {
  CameraIntrinsics c;
  c.dist = {-0.12, 0.03, 0.0005, -0.0003, 0.0};
  return c;
}

// A frame with one car per pose (cam_from_car), its 9 keypoints projected exactly; keypoints
// with an index in `occluded` are labelled occluded, the others visible.
FrameLabels MakeLabels(const std::vector<Eigen::Isometry3d>& poses,
                       const std::vector<int>& occluded = {}) {
  FrameLabels labels;
  labels.camera = FrontCamera();
  labels.frame = 7;
  const Camera camera(labels.camera);
  const CarModel model = testing::Eav24Model();
  for (std::size_t i = 0; i < poses.size(); ++i) {
    CarLabel& car = labels.cars.emplace_back();
    car.id = static_cast<int>(i) + 1;
    car.in_view = true;
    car.cam_from_car = poses[i];
    car.world_from_car = poses[i];
    car.length = model.length;
    car.width = model.width;
    car.height = model.height;
    car.distance_m = (poses[i] * Eigen::Vector3d(0, 0, model.height / 2)).norm();
    for (int k = 0; k < kNumKeypoints; ++k) {
      const Eigen::Vector3d p = poses[i] * model.keypoints[k];
      car.keypoints[k].uv = camera.Project(p).uv;
      car.keypoints[k].depth_m = p.z();
      car.keypoints[k].vis = kVisible;
    }
    for (int k : occluded) car.keypoints[k].vis = kOccluded;
  }
  return labels;
}

// A car `range` m ahead of the camera, `lateral` m to its right, with relative heading `yaw`.
Eigen::Isometry3d CamFromCar(double range, double lateral, double yaw) {
  return testing::DefaultVehicleFromCam().inverse() * testing::EgoFromCar(range, -lateral, yaw);
}

TEST(AnnotationNoise, ExactOptionsLeaveTheLabelsUnchanged) {
  const FrameLabels labels = MakeLabels({CamFromCar(30, 1, 0.3), CamFromCar(60, -2, 2.0)}, {4});
  const FrameLabels out = AnnotateLabels(labels, AnnotationOptions{}, 3);
  ASSERT_EQ(out.cars.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_TRUE(out.cars[i].cam_from_car.isApprox(labels.cars[i].cam_from_car, 0.0));
    for (int k = 0; k < kNumKeypoints; ++k) {
      EXPECT_EQ(out.cars[i].keypoints[k].uv, labels.cars[i].keypoints[k].uv);
    }
  }
}

TEST(AnnotationNoise, TimeOffsetMovesTheBoxAlongTheCarByTheRelativeSpeedTimesTheOffset) {
  AnnotationOptions o;
  o.time_offset_bias_ms = 20.0;
  o.relative_speed_mean_mps = -15.0;  // closing at 15 m/s: the LiDAR saw it 0.3 m further back
  const double yaw = 0.7;
  const FrameLabels labels = MakeLabels({CamFromCar(40, 2, yaw)});
  const FrameLabels out = AnnotateLabels(labels, o, 11);
  const Eigen::Isometry3d car_from_annotated =
      labels.cars[0].cam_from_car.inverse() * out.cars[0].cam_from_car;
  EXPECT_NEAR(car_from_annotated.translation().x(), -0.3, 1e-12);
  EXPECT_NEAR(car_from_annotated.translation().y(), 0.0, 1e-12);
  EXPECT_NEAR(car_from_annotated.translation().z(), 0.0, 1e-12);
  EXPECT_TRUE(car_from_annotated.linear().isIdentity(1e-12));
  // The distance follows the box (the car drives away at heading 0.7 from 40 m).
  const Eigen::Vector3d centre = out.cars[0].cam_from_car * Eigen::Vector3d(0, 0, 0.48);
  EXPECT_NEAR(out.cars[0].distance_m, centre.norm(), 1e-12);
  EXPECT_LT(out.cars[0].distance_m, labels.cars[0].distance_m);
  // Visible keypoints stay where the image shows them (no click error).
  for (int k = 0; k < kNumKeypoints; ++k) {
    EXPECT_EQ(out.cars[0].keypoints[k].uv, labels.cars[0].keypoints[k].uv);
  }
}

TEST(AnnotationNoise, AnOccludedKeypointIsTheProjectionOfTheAnnotatedBoxsKeypoint) {
  AnnotationOptions o;
  o.position_sigma_long_m = 0.3;
  o.position_sigma_lat_m = 0.2;
  o.yaw_sigma_rad = 0.05;
  o.pixel_sigma_px = 2.0;
  const std::vector<int> occluded = {1, 3, 6};
  const FrameLabels labels = MakeLabels({CamFromCar(12, -1.5, 2.5), CamFromCar(35, 3, 4.0)}, occluded);
  const FrameLabels out = AnnotateLabels(labels, o, 5);
  const Camera camera(labels.camera);
  const CarModel model = testing::Eav24Model();
  for (const CarLabel& car : out.cars) {
    for (int k : occluded) {
      const Eigen::Vector3d p = car.cam_from_car * model.keypoints[k];
      EXPECT_LT((car.keypoints[k].uv - camera.Project(p).uv).norm(), 1e-6) << "keypoint " << k;
      EXPECT_NEAR(car.keypoints[k].depth_m, p.z(), 1e-6);
      EXPECT_EQ(car.keypoints[k].vis, kOccluded);
    }
  }
}

TEST(AnnotationNoise, VisibleKeypointsGetTheClickErrorAndTheBoxItsPoseError) {
  AnnotationOptions o;
  o.position_sigma_long_m = 0.3;
  o.position_sigma_lat_m = 0.1;
  o.yaw_sigma_rad = 0.02;
  o.pixel_sigma_px = 1.5;
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < 400; ++i) poses.push_back(CamFromCar(20 + i % 50, (i % 7) - 3.0, 0.1 * i));
  const FrameLabels labels = MakeLabels(poses);
  const FrameLabels out = AnnotateLabels(labels, o, 9);
  double sum = 0, sum2 = 0, lon2 = 0, lat2 = 0, yaw2 = 0;
  int n = 0;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    for (int k = 0; k < kNumKeypoints; ++k) {
      const Eigen::Vector2d d = out.cars[i].keypoints[k].uv - labels.cars[i].keypoints[k].uv;
      sum += d.x() + d.y();
      sum2 += d.squaredNorm();
      n += 2;
    }
    const Eigen::Isometry3d t = labels.cars[i].cam_from_car.inverse() * out.cars[i].cam_from_car;
    lon2 += t.translation().x() * t.translation().x();
    lat2 += t.translation().y() * t.translation().y();
    const double yaw = std::atan2(t.linear()(1, 0), t.linear()(0, 0));
    yaw2 += yaw * yaw;
    EXPECT_NEAR(testing::AngleDifference(out.cars[i].heading, labels.cars[i].heading + yaw), 0.0,
                1e-9);
  }
  const double cars = static_cast<double>(poses.size());
  EXPECT_NEAR(sum / n, 0.0, 0.05);                  // 3,600 px values, sigma 1.5: se 0.025
  EXPECT_NEAR(std::sqrt(sum2 / n), 1.5, 0.05);      // relative se 1.2 %
  EXPECT_NEAR(std::sqrt(lon2 / cars), 0.3, 0.03);   // 400 cars: relative se 3.5 %
  EXPECT_NEAR(std::sqrt(lat2 / cars), 0.1, 0.01);
  EXPECT_NEAR(std::sqrt(yaw2 / cars), 0.02, 0.002);
}

TEST(AnnotationNoise, TheBoxErrorGrowsWithRangeByPositionSigmaPerRange) {
  AnnotationOptions o;
  o.position_sigma_long_m = 0.05;
  o.position_sigma_per_range = 0.002;  // 0.07 m at 10 m, 0.25 m at 100 m
  for (const double range : {10.0, 100.0}) {
    double lon2 = 0.0, lat2 = 0.0;
    const int n = 2000;
    for (int id = 1; id <= n; ++id) {
      const Eigen::Vector3d t = CarFromAnnotated(o, 3, 1, id, range).translation();
      lon2 += t.x() * t.x();
      lat2 += t.y() * t.y();
    }
    EXPECT_NEAR(std::sqrt(lon2 / n), 0.05 + 0.002 * range, 0.05 * (0.05 + 0.002 * range));
    EXPECT_NEAR(std::sqrt(lat2 / n), 0.002 * range, 0.05 * 0.002 * range);
  }
}

TEST(AnnotationNoise, ACarsNoiseDependsOnItsIdAndTheSeedAlone) {
  AnnotationOptions o;
  o.time_offset_jitter_ms = 11.1;
  o.relative_speed_sigma_mps = 10.0;
  o.position_sigma_long_m = 0.2;
  o.position_sigma_per_range = 0.002;
  o.pixel_sigma_px = 0.5;
  const Eigen::Isometry3d a = CamFromCar(30, 1, 0.2), b = CamFromCar(50, -2, 3.0);
  const FrameLabels both = AnnotateLabels(MakeLabels({a, b}), o, 4);
  FrameLabels only_b = MakeLabels({a, b});
  only_b.cars.erase(only_b.cars.begin());  // car 2 alone
  only_b = AnnotateLabels(only_b, o, 4);
  EXPECT_TRUE(only_b.cars[0].cam_from_car.isApprox(both.cars[1].cam_from_car, 0.0));
  EXPECT_EQ(only_b.cars[0].keypoints[5].uv, both.cars[1].keypoints[5].uv);
  // The pose change is the same in any camera of the frame: CarFromAnnotated alone.
  const Eigen::Isometry3d t = CarFromAnnotated(o, 4, 7, 2, MakeLabels({a, b}).cars[1].distance_m);
  EXPECT_TRUE(both.cars[1].cam_from_car.isApprox(b * t, 1e-12));
  const FrameLabels other_seed = AnnotateLabels(MakeLabels({a, b}), o, 5);
  EXPECT_FALSE(other_seed.cars[1].cam_from_car.isApprox(both.cars[1].cam_from_car, 1e-9));
}

TEST(AnnotationNoise, CheckNamesTheField) {
  AnnotationOptions o;
  o.pixel_sigma_px = -1.0;
  try {
    o.Check();
    FAIL() << "no error";
  } catch (const OptionError& e) {
    EXPECT_EQ(e.key(), "pixel_sigma_px");
  }
  o = AnnotationOptions{};
  o.time_offset_bias_ms = -25.0;  // the LiDAR earlier than the image: allowed
  EXPECT_NO_THROW(o.Check());
  o.relative_speed_mean_mps = std::nan("");
  EXPECT_THROW(o.Check(), OptionError);
}

}  // namespace
}  // namespace sparksim
