#include "sparksim/detector/pnp.h"

#include <cmath>
#include <limits>
#include <numbers>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>

#include "detector_test_util.h"

namespace sparksim {
namespace {

using testing::AngleDifference;
using testing::DefaultVehicleFromCam;
using testing::Eav24Model;
using testing::EgoFromCar;
using testing::ProjectedDetection;

constexpr double kDeg = std::numbers::pi / 180.0;

CameraIntrinsics StrongBarrel() {
  CameraIntrinsics c;  // 1920 x 1080, fx = fy = 1371
  c.dist = {-0.35, 0.12, 0.0, 0.0, -0.02};
  return c;
}

struct Scene {
  CameraIntrinsics intrinsics;
  Eigen::Isometry3d vehicle_from_cam = DefaultVehicleFromCam();
  CarModel car = Eav24Model();

  Eigen::Isometry3d CamFromCar(double x, double y, double yaw) const {
    return vehicle_from_cam.inverse() * EgoFromCar(x, y, yaw);
  }
};

TEST(Pnp, ExactKeypointsAreExactAtEveryRangeAndHeadingUnderStrongBarrel) {
  const Scene s{StrongBarrel()};
  const Camera camera(s.intrinsics);
  const PnpEstimator pnp(s.intrinsics, s.vehicle_from_cam, s.car);
  double worst_t = 0.0, worst_yaw = 0.0, worst_t_bare = 0.0;
  int cells = 0;
  for (double range = 5.0; range <= 120.0 + 1e-9; range += 5.0) {
    for (int heading_deg = 0; heading_deg < 360; heading_deg += 15) {
      // Off the optical axis (the distortion is strongest away from the centre): 14 deg to
      // the left at every range, and 2 m down the road's camber... the ground stays flat.
      const double x = range, y = 0.25 * range;
      const double yaw = heading_deg * kDeg;
      const Eigen::Isometry3d truth = s.CamFromCar(x, y, yaw);
      const KeypointDetection det = ProjectedDetection(camera, s.car, truth);
      const PoseEstimate e = pnp.Estimate(det);
      ASSERT_EQ(e.status, PoseStatus::kOk) << range << " m, " << heading_deg << " deg";
      const Detection3D& d = e.detection;
      EXPECT_EQ(d.num_points, 9);
      const double t_err = (d.cam_from_car.translation() - truth.translation()).norm();
      const double yaw_err = AngleDifference(d.yaw_ego, yaw);
      EXPECT_LT(t_err, 0.01) << range << " m, " << heading_deg << " deg";
      EXPECT_LT(yaw_err, 1e-3) << range << " m, " << heading_deg << " deg";
      EXPECT_LT((d.position_ego - Eigen::Vector3d(x, y, 0.0)).norm(), 0.01);
      EXPECT_LT(d.reprojection_rmse_px, 1e-3);
      worst_t = std::max(worst_t, t_err);
      worst_yaw = std::max(worst_yaw, yaw_err);

      // The bare OpenCV call on the same distorted pixels, for the record.
      std::vector<cv::Point3d> object;
      std::vector<cv::Point2d> image;
      for (int i = 0; i < kNumKeypoints; ++i) {
        object.emplace_back(s.car.keypoints[i].x(), s.car.keypoints[i].y(), s.car.keypoints[i].z());
        image.emplace_back(det.keypoints[i].uv.x(), det.keypoints[i].uv.y());
      }
      cv::Mat k(3, 3, CV_64F), rvec, tvec;
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) k.at<double>(r, c) = s.intrinsics.K()(r, c);
      cv::solvePnP(object, image, k, s.intrinsics.dist, rvec, tvec, false, cv::SOLVEPNP_SQPNP);
      worst_t_bare =
          std::max(worst_t_bare,
                   (Eigen::Vector3d(tvec.at<double>(0), tvec.at<double>(1), tvec.at<double>(2)) -
                    truth.translation())
                       .norm());
      ++cells;
    }
  }
  EXPECT_EQ(cells, 24 * 24);
  // Why the estimator undistorts by itself: cv::solvePnP's own undistortion (5 fixed-point
  // iterations) is centimetres off under this lens (3.8 cm measured with OpenCV 4.6). Should
  // this start failing, OpenCV's undistortion became exact and the detour could go.
  EXPECT_GT(worst_t_bare, 0.01);
  RecordProperty("worst_translation_error_m", std::to_string(worst_t));
  RecordProperty("worst_yaw_error_rad", std::to_string(worst_yaw));
  RecordProperty("bare_solvepnp_worst_translation_error_m", std::to_string(worst_t_bare));
  std::printf(
      "exact keypoints, strong barrel: worst translation %.3g m, yaw %.3g rad; bare "
      "cv::solvePnP with the distortion: %.3g m\n",
      worst_t, worst_yaw, worst_t_bare);
}

TEST(Pnp, EveryMethodRecoversExactKeypoints) {
  const Scene s{StrongBarrel()};
  const Camera camera(s.intrinsics);
  const Eigen::Isometry3d truth = s.CamFromCar(25.0, -4.0, 40.0 * kDeg);
  const KeypointDetection det = ProjectedDetection(camera, s.car, truth);
  for (const PnpMethod method :
       {PnpMethod::kSqpnp, PnpMethod::kEpnp, PnpMethod::kIterative, PnpMethod::kRansac}) {
    for (const bool refine : {false, true}) {
      PnpOptions o;
      o.method = method;
      o.refine_lm = refine;
      const PoseEstimate e = PnpEstimator(s.intrinsics, s.vehicle_from_cam, s.car, o).Estimate(det);
      ASSERT_EQ(e.status, PoseStatus::kOk) << PnpMethodName(method);
      EXPECT_LT((e.detection.cam_from_car.translation() - truth.translation()).norm(), 0.01)
          << PnpMethodName(method) << " refine " << refine;
      EXPECT_LT(AngleDifference(e.detection.yaw_ego, 40.0 * kDeg), 1e-3) << PnpMethodName(method);
    }
  }
}

// A car 40 m ahead at 81 deg seen by 4 keypoints (rear wheel, top camera, both rear-wing
// tips): OpenCV 4.6's SQPnP and EPnP both return poses about 1 m off (9.7 and 13 px RMSE) on
// these exact pixels; the estimator's four-point check finds the exact one.
TEST(Pnp, FourPointCaseWhereSqpnpAloneFails) {
  Scene s{CameraIntrinsics{.dist = {-0.08, 0.012, 0.0, 0.0, 0.0}}};
  KeypointDetection det;
  const std::array<std::pair<int, Eigen::Vector2d>, 4> pixels = {{
      {2, {1057.9622457113574, 551.7562695489389}},
      {4, {1026.9624280561884, 529.2793432145581}},
      {7, {1101.6929542594216, 529.4193008463653}},
      {8, {1103.605720790676, 529.6537740492375}},
  }};
  for (const auto& [i, uv] : pixels) det.keypoints[i] = {uv, 1.0};
  const Eigen::Vector3d truth(1.5854520281956486, 0.66, 40.29879397363645);
  for (const PnpMethod method : {PnpMethod::kSqpnp, PnpMethod::kEpnp, PnpMethod::kIterative}) {
    PnpOptions o;
    o.method = method;
    const PoseEstimate e = PnpEstimator(s.intrinsics, s.vehicle_from_cam, s.car, o).Estimate(det);
    ASSERT_EQ(e.status, PoseStatus::kOk);
    EXPECT_LT((e.detection.cam_from_car.translation() - truth).norm(), 1e-3)
        << PnpMethodName(method);
    EXPECT_LT(e.detection.reprojection_rmse_px, 1e-3);
  }
}

TEST(Pnp, FewerThanFourPointsAfterTheFilterIsADiscardNotAnError) {
  const Scene s{CameraIntrinsics{}};
  const Camera camera(s.intrinsics);
  KeypointDetection det = ProjectedDetection(camera, s.car, s.CamFromCar(30.0, 2.0, 0.3));
  for (int i = 3; i < kNumKeypoints; ++i) det.keypoints[i].vis_score = 0.49;  // below 0.5
  const PnpEstimator pnp(s.intrinsics, s.vehicle_from_cam, s.car);
  EXPECT_EQ(pnp.Estimate(det).status, PoseStatus::kTooFewPoints);
  det.keypoints[3].vis_score = 0.5;  // t_vis is inclusive: 4 points
  EXPECT_EQ(pnp.Estimate(det).status, PoseStatus::kOk);
  EXPECT_EQ(pnp.Estimate(det).detection.num_points, 4);

  det.keypoints[3].vis_score = 0.1;
  const FrameDetections all = pnp.EstimateAll({det, det});
  EXPECT_TRUE(all.detections.empty());
  EXPECT_EQ(all.discarded.too_few_points, 2);
  EXPECT_EQ(all.discarded.discarded(), 2);
  // Without the filter the same detection has 9 points.
  PnpOptions no_filter;
  no_filter.t_vis = 0.0;
  EXPECT_EQ(PnpEstimator(s.intrinsics, s.vehicle_from_cam, s.car, no_filter)
                .Estimate(det)
                .detection.num_points,
            9);
}

TEST(Pnp, RansacRemovesAFiftyPixelOutlierThatSqpnpDoesNotSurvive) {
  const Scene s{CameraIntrinsics{.dist = {-0.08, 0.012, 0.0, 0.0, 0.0}}};
  const Camera camera(s.intrinsics);
  const Eigen::Isometry3d truth = s.CamFromCar(20.0, 1.5, 35.0 * kDeg);
  KeypointDetection det = ProjectedDetection(camera, s.car, truth);
  det.keypoints[4].uv += Eigen::Vector2d(50.0, 0.0);  // top camera 50 px off

  const PoseEstimate plain = PnpEstimator(s.intrinsics, s.vehicle_from_cam, s.car).Estimate(det);
  ASSERT_EQ(plain.status, PoseStatus::kOk);
  const double plain_err =
      (plain.detection.cam_from_car.translation() - truth.translation()).norm();
  EXPECT_GT(plain_err, 0.5) << "the outlier must spoil plain SQPnP for this test to mean anything";
  EXPECT_TRUE(plain.detection.used[4]);
  EXPECT_GT(plain.detection.reprojection_rmse_px, 5.0);

  PnpOptions ransac;
  ransac.method = PnpMethod::kRansac;
  const PoseEstimate robust =
      PnpEstimator(s.intrinsics, s.vehicle_from_cam, s.car, ransac).Estimate(det);
  ASSERT_EQ(robust.status, PoseStatus::kOk);
  EXPECT_LT((robust.detection.cam_from_car.translation() - truth.translation()).norm(), 0.01);
  EXPECT_FALSE(robust.detection.used[4]);
  EXPECT_EQ(robust.detection.num_points, 8);
  EXPECT_LT(robust.detection.reprojection_rmse_px, 1e-3);
}

TEST(Pnp, SubsetUsesExactlyTheNamedKeypoints) {
  const Scene s{StrongBarrel()};
  const Camera camera(s.intrinsics);
  const Eigen::Isometry3d truth = s.CamFromCar(15.0, 3.0, 120.0 * kDeg);
  const KeypointDetection det = ProjectedDetection(camera, s.car, truth);
  PnpOptions o;
  o.subset.assign(kPaperKeypointSubset.begin(), kPaperKeypointSubset.end());
  const PoseEstimate e = PnpEstimator(s.intrinsics, s.vehicle_from_cam, s.car, o).Estimate(det);
  ASSERT_EQ(e.status, PoseStatus::kOk);
  EXPECT_EQ(e.detection.num_points, 5);
  const std::array<bool, kNumKeypoints> expected = {true,  true,  true,  true, true,
                                                    false, false, false, false};
  EXPECT_EQ(e.detection.used, expected);
  EXPECT_LT((e.detection.cam_from_car.translation() - truth.translation()).norm(), 0.01);

  // A subset keypoint filtered out leaves 4 points; two leave 3: discarded.
  KeypointDetection hidden = det;
  hidden.keypoints[1].vis_score = 0.0;
  EXPECT_EQ(PnpEstimator(s.intrinsics, s.vehicle_from_cam, s.car, o).Estimate(hidden).status,
            PoseStatus::kOk);
  hidden.keypoints[3].vis_score = 0.0;
  EXPECT_EQ(PnpEstimator(s.intrinsics, s.vehicle_from_cam, s.car, o).Estimate(hidden).status,
            PoseStatus::kTooFewPoints);
}

TEST(Pnp, NonFiniteAndEmptyInputIsDroppedNeverACrash) {
  const Scene s{CameraIntrinsics{}};
  const Camera camera(s.intrinsics);
  const Eigen::Isometry3d truth = s.CamFromCar(30.0, -2.0, 200.0 * kDeg);
  const PnpEstimator pnp(s.intrinsics, s.vehicle_from_cam, s.car);
  KeypointDetection det = ProjectedDetection(camera, s.car, truth);
  det.keypoints[0].uv.x() = std::numeric_limits<double>::quiet_NaN();
  det.keypoints[1].uv.y() = std::numeric_limits<double>::infinity();
  det.keypoints[2].vis_score = std::numeric_limits<double>::quiet_NaN();
  const PoseEstimate e = pnp.Estimate(det);
  ASSERT_EQ(e.status, PoseStatus::kOk);
  EXPECT_EQ(e.nonfinite_keypoints, 3);
  EXPECT_EQ(e.detection.num_points, 6);
  EXPECT_LT((e.detection.cam_from_car.translation() - truth.translation()).norm(), 0.01);

  for (DetectedKeypoint& k : det.keypoints) k.uv.setConstant(std::nan(""));
  const FrameDetections all = pnp.EstimateAll({det});
  EXPECT_TRUE(all.detections.empty());
  EXPECT_EQ(all.discarded.too_few_points, 1);
  EXPECT_EQ(all.discarded.nonfinite_keypoints, 9);

  EXPECT_TRUE(pnp.EstimateAll({}).detections.empty());
  // Keypoints beyond the fold of a strong barrel lens (no ray through them), and a degenerate
  // detection with every keypoint on one pixel.
  KeypointDetection far = ProjectedDetection(camera, s.car, truth);
  for (DetectedKeypoint& k : far.keypoints) k.uv = Eigen::Vector2d(1e7, -1e7);
  EXPECT_EQ(PnpEstimator(StrongBarrel(), s.vehicle_from_cam, s.car).Estimate(far).status,
            PoseStatus::kTooFewPoints);
  EXPECT_NE(pnp.Estimate(far).status, PoseStatus::kOk);
  KeypointDetection same = ProjectedDetection(camera, s.car, truth);
  for (DetectedKeypoint& k : same.keypoints) k.uv = Eigen::Vector2d(900.0, 500.0);
  const PoseStatus degenerate = pnp.Estimate(same).status;
  EXPECT_NE(degenerate, PoseStatus::kOk);
}

TEST(Pnp, PosesBelowTheRoadOrBehindTheCameraAreRejected) {
  Scene s{CameraIntrinsics{}};
  const Camera camera(s.intrinsics);
  // A car 8 m below the ego's ground plane, 40 m ahead (seen through the road): more than
  // 1 m + 0.1 x 40 m.
  Eigen::Isometry3d ego_from_car = EgoFromCar(40.0, 0.0, 0.2);
  ego_from_car.translation().z() = -8.0;
  const KeypointDetection det =
      ProjectedDetection(camera, s.car, s.vehicle_from_cam.inverse() * ego_from_car);
  PnpEstimator pnp(s.intrinsics, s.vehicle_from_cam, s.car);
  EXPECT_EQ(pnp.Estimate(det).status, PoseStatus::kBelowRoad);
  PnpOptions lenient;
  lenient.max_below_road_m = 3.5;  // 3.5 + 0.1 x 40 = 7.5 m: still below
  EXPECT_EQ(PnpEstimator(s.intrinsics, s.vehicle_from_cam, s.car, lenient).Estimate(det).status,
            PoseStatus::kBelowRoad);
  lenient.max_road_slope = 0.2;  // 3.5 + 8 m
  const PoseEstimate ok =
      PnpEstimator(s.intrinsics, s.vehicle_from_cam, s.car, lenient).Estimate(det);
  ASSERT_EQ(ok.status, PoseStatus::kOk);
  EXPECT_NEAR(ok.detection.position_ego.z(), -8.0, 0.01);

  // min_depth_m beyond the car: the same check that rejects cars behind the camera.
  PnpOptions near;
  near.min_depth_m = 45.0;
  near.max_below_road_m = 20.0;
  EXPECT_EQ(PnpEstimator(s.intrinsics, s.vehicle_from_cam, s.car, near).Estimate(det).status,
            PoseStatus::kBehindCamera);
}

// Under a 30 ms rolling shutter on an ego at 70 m/s turning at 0.5 rad/s past an opponent at
// rest, each keypoint is where the row whose time images it puts it (solved by fixed-point
// iteration to 1e-12 px). SPARK as published (every keypoint at the timestamp) is off by up to
// 0.18 m; row-time-aware PnP with the camera's full motion recovers the pose at the timestamp
// exactly, and with its rotation alone keeps only the translation's error.
TEST(Pnp, RowTimeAwarePnpRecoversThePoseUnderARollingShutter) {
  const Scene s{CameraIntrinsics{}};
  const Camera camera(s.intrinsics);
  CameraMotion motion;
  const double readout = 0.030;
  motion.row_time_per_row_s = readout / s.intrinsics.height;
  motion.row_time_offset_s = -0.5 * readout + 0.5 * motion.row_time_per_row_s;  // middle
  // The ego's yaw rate about the camera's -y axis (up), its speed along the optical axis.
  motion.angular_velocity = Eigen::Vector3d(0.0, -0.5, 0.0);
  motion.velocity = Eigen::Vector3d(0.0, 0.0, 70.0);
  PnpOptions global_options, aware_options, rotation_options;
  aware_options.row_time = PnpOptions::RowTime::kFull;
  rotation_options.row_time = PnpOptions::RowTime::kRotation;
  const PnpEstimator global(s.intrinsics, s.vehicle_from_cam, s.car, global_options);
  const PnpEstimator aware(s.intrinsics, s.vehicle_from_cam, s.car, aware_options);
  const PnpEstimator rotation(s.intrinsics, s.vehicle_from_cam, s.car, rotation_options);
  double worst_global = 0.0, worst_aware = 0.0, worst_yaw = 0.0;
  for (double range : {8.0, 20.0, 40.0, 80.0}) {
    for (int heading_deg : {0, 30, 90, 150, 200}) {
      const Eigen::Isometry3d truth = s.CamFromCar(range, 0.15 * range, heading_deg * kDeg);
      KeypointDetection det;
      det.score = 1.0;
      for (int i = 0; i < kNumKeypoints; ++i) {
        const Eigen::Vector3d p = truth * s.car.keypoints[i];
        Eigen::Vector2d uv = camera.Project(p).uv;
        for (int iteration = 0; iteration < 60; ++iteration) {
          uv = camera.Project(motion.CamAtFromCam(motion.RowTime(uv.y())) * p).uv;
        }
        det.keypoints[i] = {uv, 1.0};
      }
      const PoseEstimate g = global.Estimate(det, motion);  // not row-time aware: ignores it
      const PoseEstimate a = aware.Estimate(det, motion);
      ASSERT_EQ(g.status, PoseStatus::kOk);
      ASSERT_EQ(a.status, PoseStatus::kOk) << range << " m, " << heading_deg << " deg";
      worst_global = std::max(
          worst_global, (g.detection.cam_from_car.translation() - truth.translation()).norm());
      worst_aware = std::max(
          worst_aware, (a.detection.cam_from_car.translation() - truth.translation()).norm());
      const Eigen::Vector3d forward = (s.vehicle_from_cam * truth).linear().col(0);
      worst_yaw = std::max(worst_yaw,
                           AngleDifference(a.detection.yaw_ego, std::atan2(forward.y(), forward.x())));
      EXPECT_LT(a.detection.reprojection_rmse_px, 1e-6);
      // Still motion: row-time-aware is SPARK as published.
      const PoseEstimate still = aware.Estimate(det, CameraMotion{});
      EXPECT_EQ(still.detection.cam_from_car.matrix(), g.detection.cam_from_car.matrix());
      // The rotation alone: exact for the same frame without the camera's translation.
      CameraMotion turning = motion;
      turning.velocity.setZero();
      KeypointDetection turned = det;
      for (int i = 0; i < kNumKeypoints; ++i) {
        const Eigen::Vector3d p = truth * s.car.keypoints[i];
        Eigen::Vector2d uv = camera.Project(p).uv;
        for (int iteration = 0; iteration < 60; ++iteration) {
          uv = camera.Project(turning.CamAtFromCam(turning.RowTime(uv.y())) * p).uv;
        }
        turned.keypoints[i].uv = uv;
      }
      const PoseEstimate r = rotation.Estimate(turned, motion);
      ASSERT_EQ(r.status, PoseStatus::kOk);
      EXPECT_LT((r.detection.cam_from_car.translation() - truth.translation()).norm(), 1e-6);
    }
  }
  EXPECT_GT(worst_global, 0.1);  // what the rolling shutter costs SPARK as published (0.18 m)
  EXPECT_LT(worst_aware, 1e-6);
  EXPECT_LT(worst_yaw, 1e-7);
}

TEST(Pnp, OptionsAreChecked) {
  const auto bad = [](auto edit) {
    PnpOptions o;
    edit(o);
    EXPECT_THROW(o.Check(), std::invalid_argument);
  };
  bad([](PnpOptions& o) { o.t_vis = 1.5; });
  bad([](PnpOptions& o) { o.t_vis = std::nan(""); });
  bad([](PnpOptions& o) { o.min_points = 3; });
  bad([](PnpOptions& o) { o.subset = {"wheel_front_left", "spoiler"}; });
  bad([](PnpOptions& o) {
    o.subset = {"top_camera", "top_camera", "wheel_rear_left", "wheel_rear_right"};
  });
  bad([](PnpOptions& o) { o.subset = {"top_camera", "wheel_rear_left", "wheel_rear_right"}; });
  bad([](PnpOptions& o) { o.ransac_confidence = 1.0; });
  bad([](PnpOptions& o) { o.ransac_iterations = 0; });
  bad([](PnpOptions& o) { o.ransac_reprojection_px = 0.0; });
  PnpOptions good;
  EXPECT_NO_THROW(good.Check());
  EXPECT_EQ(ParsePnpMethod("ransac"), PnpMethod::kRansac);
  EXPECT_EQ(ParsePnpMethod("p3p"), std::nullopt);
  EXPECT_EQ(PnpMethodName(PnpMethod::kSqpnp), "sqpnp");
}

}  // namespace
}  // namespace sparksim
