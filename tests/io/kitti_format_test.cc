// The KITTI writer against the real EAV24 asset and the shipped camera: every label_2 line,
// read back and rebuilt the devkit's way (asset keypoints in KITTI's object frame, R_y(ry),
// location, P2 from the calib text), reprojects onto the labelled keypoints within 0.01 px,
// with and without the 1242 x 375 crop; plus truncation and occlusion fields, cars cropped
// out, the crop geometry, the calib format and the parsers.
#include "sparksim/io/kitti_format.h"

#include <cmath>
#include <cstdio>
#include <numbers>
#include <regex>
#include <set>
#include <sstream>

#include <gtest/gtest.h>

#include "sparksim/asset/asset.h"
#include "sparksim/io/camera_io.h"
#include "sparksim/render/labeler.h"
#include "sparksim/render/world.h"
#include "test_meshes.h"

namespace sparksim {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDeg = kPi / 180.0;

const CarAsset& Eav24() {
  static const CarAsset car = LoadCarAsset(SPARKSIM_SOURCE_DIR "/assets/eav24/eav24.glb");
  return car;
}

const CameraConfig& FrontLeft() {
  static const CameraConfig config =
      LoadCameraYaml(SPARKSIM_SOURCE_DIR "/assets/cameras/eav24_front_left.yaml");
  return config;
}

Eigen::Isometry3d CarPose(double x, double y, double yaw_deg) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(x, y, 0.0);
  pose.linear() = Eigen::AngleAxisd(yaw_deg * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return pose;
}

// Indices into Cars() of the cars the tests single out.
constexpr int kTrainBack = 8;
constexpr int kCroppedOut = 9;
constexpr int kAcrossCropEdge = 10;

// The ego vehicle sits at the world origin on flat ground, so the world frame is its vehicle
// frame. Cars at 5-100 m, all headings, left and right, a car hiding another, a car only in
// the uncropped image and one across the crop's left edge.
std::vector<Eigen::Isometry3d> Cars() {
  return {CarPose(5.0, 0.5, 10.0),    CarPose(12.0, -3.5, 90.0), CarPose(25.0, 4.0, 200.0),
          CarPose(40.0, -6.0, -45.0), CarPose(60.0, 2.0, 135.0), CarPose(80.0, -1.0, 0.0),
          CarPose(100.0, 5.0, 300.0), CarPose(30.0, -1.2, 0.0),  CarPose(42.0, -1.2, 0.0),
          CarPose(20.0, 12.0, 0.0),   CarPose(20.0, 9.1, 0.0)};
}

class KittiSceneTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    TriangleMesh ground;
    testing::AddGroundSquare(ground, 1000.0f, -0.001f);  // just below the tyres' contact
    world_ = new World(ground, Eav24().mesh);
    world_->SetCars(Cars());
    labeler_ = new Labeler(Eav24());
  }
  static void TearDownTestSuite() {
    delete labeler_;
    delete world_;
  }

  // world_from_cam = world_from_ego * vehicle_from_cam with the ego at the origin.
  static Eigen::Isometry3d WorldFromCam() { return FrontLeft().vehicle_from_cam; }

  static FrameLabels Label(const CameraIntrinsics& kitti) {
    return labeler_->Label(*world_, Camera(kitti), WorldFromCam());
  }

  static World* world_;
  static Labeler* labeler_;
};

World* KittiSceneTest::world_ = nullptr;
Labeler* KittiSceneTest::labeler_ = nullptr;

KittiOptions Options(bool crop) {
  KittiOptions options;
  options.crop = crop;
  return options;
}

// The devkit's box: corners R_y(ry) * c + location, R_y = [[cos, 0, sin], [0, 1, 0],
// [-sin, 0, cos]]; written out here independently of kitti_format.cc.
Eigen::Vector3d DevkitCamFromObject(const KittiObject& o, const Eigen::Vector3d& c) {
  const double cs = std::cos(o.rotation_y), sn = std::sin(o.rotation_y);
  return Eigen::Vector3d(cs * c.x() + sn * c.z(), c.y(), -sn * c.x() + cs * c.z()) + o.location;
}

Eigen::Vector2d ProjectP(const Eigen::Matrix<double, 3, 4>& p, const Eigen::Vector3d& x) {
  const Eigen::Vector3d h = p * x.homogeneous();
  return h.head<2>() / h.z();
}

TEST_F(KittiSceneTest, LabelLinesReprojectTheAssetKeypointsThroughP2) {
  for (bool crop : {false, true}) {
    SCOPED_TRACE(crop ? "cropped 1242 x 375" : "uncropped 1920 x 1080");
    const CameraIntrinsics kitti = KittiCamera(FrontLeft().intrinsics, Options(crop));
    const FrameLabels labels = Label(kitti);
    const std::vector<KittiObject> objects =
        ParseKittiLabelText(KittiLabelText(labels, KittiOptions::Box::kAmodal));
    const KittiCalib calib =
        ParseKittiCalibText(KittiCalibText(kitti, FrontLeft().vehicle_from_cam.inverse()));

    std::vector<const CarLabel*> in_view;
    for (const CarLabel& car : labels.cars) {
      if (car.in_view) in_view.push_back(&car);
    }
    ASSERT_EQ(objects.size(), in_view.size());
    EXPECT_GE(in_view.size(), crop ? 9u : 11u);

    double worst_box = 0.0, worst_ego = 0.0;
    int compared = 0;
    for (std::size_t i = 0; i < objects.size(); ++i) {
      const KittiObject& o = objects[i];
      const CarLabel& car = *in_view[i];
      SCOPED_TRACE("car " + std::to_string(car.id));
      EXPECT_EQ(o.type, "Car");
      EXPECT_FALSE(o.score.has_value());
      EXPECT_NEAR(o.truncated, car.truncation, 1e-6);
      EXPECT_EQ(o.occluded, car.kitti_occluded);
      EXPECT_NEAR(o.h, Eav24().dims.height, 1e-6);
      EXPECT_NEAR(o.w, Eav24().dims.width, 1e-6);
      EXPECT_NEAR(o.l, Eav24().dims.length, 1e-6);
      EXPECT_LT((o.location - car.cam_from_car.translation()).norm(), 1e-6);
      for (int j = 0; j < 4; ++j) EXPECT_NEAR(o.bbox[j], car.box2d[j], 1e-6);
      EXPECT_GE(o.rotation_y, -kPi);
      EXPECT_LT(o.rotation_y, kPi);
      EXPECT_GE(o.alpha, -kPi);
      EXPECT_LT(o.alpha, kPi);
      const double alpha =
          std::remainder(o.rotation_y - std::atan2(o.location.x(), o.location.z()), 2 * kPi);
      EXPECT_NEAR(std::remainder(o.alpha - alpha, 2 * kPi), 0.0, 2e-6);

      for (int k = 0; k < kNumKeypoints; ++k) {
        const KeypointLabel& kp = car.keypoints[k];
        if (kp.depth_m <= 0.1) continue;  // behind the camera: no pixel to compare
        // The asset's keypoint, vehicle frame (x forward, y left, z up) -> KITTI object frame
        // (x forward, y down, z left) = (x, -z, y), then the devkit's box pose and P2.
        const Eigen::Vector3d v = Eav24().keypoints[k];
        const Eigen::Vector3d object(v.x(), -v.z(), v.y());
        const Eigen::Vector2d uv = ProjectP(calib.P[2], DevkitCamFromObject(o, object));
        const double error = (uv - kp.uv).norm();
        EXPECT_LT(error, 0.01) << kKeypointNames[k] << " at " << kp.uv.transpose();
        worst_box = std::max(worst_box, error);
        ++compared;
        // The ego frame through Tr_velo_to_cam and R0_rect: the full KITTI chain.
        const Eigen::Vector3d ego = car.world_from_car * v;  // world = ego frame here
        const Eigen::Vector3d cam = calib.R0_rect * (calib.Tr_velo_to_cam * ego.homogeneous());
        const double ego_error = (ProjectP(calib.P[2], cam) - kp.uv).norm();
        EXPECT_LT(ego_error, 0.01) << kKeypointNames[k];
        worst_ego = std::max(worst_ego, ego_error);
      }
    }
    EXPECT_GE(compared, 9 * static_cast<int>(objects.size()) - 9);
    RecordProperty(crop ? "worst_reprojection_px_cropped" : "worst_reprojection_px",
                   std::to_string(worst_box));
    std::printf("KITTI %s: %d keypoints, worst reprojection %.2e px (box), %.2e px (ego chain)\n",
                crop ? "cropped" : "uncropped", compared, worst_box, worst_ego);
  }
}

TEST_F(KittiSceneTest, TheYawOnlyBoxIsExactForCarsOnTheCamerasPlane) {
  const FrameLabels labels = Label(KittiCamera(FrontLeft().intrinsics, Options(false)));
  for (const CarLabel& car : labels.cars) {
    const KittiObject o = MakeKittiObject(car, KittiOptions::Box::kAmodal);
    const Eigen::Isometry3d box = KittiCamFromCar(o);
    EXPECT_LT((box.linear() - car.cam_from_car.linear()).norm(), 1e-12) << car.id;
    EXPECT_LT((box.translation() - car.cam_from_car.translation()).norm(), 1e-12);
  }
}

TEST_F(KittiSceneTest, CarCroppedOutIsNotWrittenAndACarAcrossTheEdgeIsTruncated) {
  const FrameLabels full = Label(KittiCamera(FrontLeft().intrinsics, Options(false)));
  const FrameLabels cropped = Label(KittiCamera(FrontLeft().intrinsics, Options(true)));
  ASSERT_EQ(full.cars.size(), Cars().size());
  ASSERT_EQ(cropped.cars.size(), Cars().size());

  // In the full pinhole image, out of the crop.
  EXPECT_TRUE(full.cars[kCroppedOut].in_view);
  EXPECT_FALSE(cropped.cars[kCroppedOut].in_view);
  const std::vector<KittiObject> objects =
      ParseKittiLabelText(KittiLabelText(cropped, KittiOptions::Box::kAmodal));
  const Eigen::Vector3d cropped_out = cropped.cars[kCroppedOut].cam_from_car.translation();
  for (const KittiObject& o : objects) EXPECT_GT((o.location - cropped_out).norm(), 1.0);
  const std::vector<KittiObject> all_objects =
      ParseKittiLabelText(KittiLabelText(full, KittiOptions::Box::kAmodal));
  EXPECT_EQ(all_objects.size(), objects.size() + 1);

  // Across the crop's left edge: whole in the full image, partly cut in the crop.
  const CarLabel& whole = full.cars[kAcrossCropEdge];
  const CarLabel& cut = cropped.cars[kAcrossCropEdge];
  EXPECT_TRUE(cut.in_view);
  EXPECT_DOUBLE_EQ(whole.truncation, 0.0);
  EXPECT_GT(cut.truncation, 0.1);
  EXPECT_LT(cut.truncation, 0.9);
  EXPECT_DOUBLE_EQ(cut.box2d[0], -0.5);  // clipped at the crop's left edge
  bool found = false;
  for (const KittiObject& o : objects) {
    if ((o.location - cut.cam_from_car.translation()).norm() > 1e-5) continue;
    found = true;
    EXPECT_NEAR(o.truncated, cut.truncation, 1e-6);
    EXPECT_DOUBLE_EQ(o.bbox[0], -0.5);
  }
  EXPECT_TRUE(found);
  // The near car's bottom leaves the 375 px tall crop.
  EXPECT_GT(cropped.cars[0].truncation, full.cars[0].truncation + 0.1);
}

TEST_F(KittiSceneTest, OccludedIsTheLabelsKittiLevel) {
  const FrameLabels labels = Label(KittiCamera(FrontLeft().intrinsics, Options(false)));
  // The car behind the train's front car has keypoints hidden by other cars.
  const CarLabel& back = labels.cars[kTrainBack];
  EXPECT_GE(back.kitti_occluded, 1);
  int hidden_by_cars = 0;
  for (const KeypointLabel& k : back.keypoints) hidden_by_cars += k.occluder == Occluder::kCar;
  EXPECT_GT(hidden_by_cars, 0);
  const std::vector<KittiObject> objects =
      ParseKittiLabelText(KittiLabelText(labels, KittiOptions::Box::kAmodal));
  std::set<int> levels;
  std::size_t i = 0;
  for (const CarLabel& car : labels.cars) {
    if (!car.in_view) continue;
    ASSERT_LT(i, objects.size());
    EXPECT_EQ(objects[i++].occluded, car.kitti_occluded);
    levels.insert(car.kitti_occluded);
  }
  EXPECT_GE(levels.size(), 2u);
}

TEST(KittiFormatTest, KittiCameraIsThePinholeCentreCropped) {
  const CameraIntrinsics camera = FrontLeft().intrinsics;
  ASSERT_FALSE(camera.dist.empty());
  const CameraIntrinsics full = KittiCamera(camera, Options(false));
  EXPECT_TRUE(full.dist.empty());
  EXPECT_EQ(full.width, 1920);
  EXPECT_EQ(full.height, 1080);
  EXPECT_EQ(full.K(), camera.K());

  const CameraIntrinsics crop = KittiCamera(camera, Options(true));
  EXPECT_EQ(crop.width, 1242);
  EXPECT_EQ(crop.height, 375);
  EXPECT_DOUBLE_EQ(crop.cx, 959.5 - 339);  // (1920 - 1242) / 2 = 339
  EXPECT_DOUBLE_EQ(crop.cy, 539.5 - 352);  // (1080 - 375) / 2 = 352.5, rounded down
  EXPECT_EQ(crop.fx, camera.fx);
  EXPECT_EQ(crop.fy, camera.fy);
  // A point's pixel moves by exactly the integer offset.
  const Eigen::Vector3d p(1.3, -0.4, 17.0);
  const Eigen::Vector2d a = Camera(full).Project(p).uv, b = Camera(crop).Project(p).uv;
  EXPECT_NEAR(a.x() - b.x(), 339.0, 1e-9);
  EXPECT_NEAR(a.y() - b.y(), 352.0, 1e-9);

  CameraIntrinsics odd = camera;
  odd.width = 1245;
  odd.height = 378;
  const CameraIntrinsics odd_crop = KittiCamera(odd, Options(true));
  EXPECT_DOUBLE_EQ(odd_crop.cx, camera.cx - 1);
  EXPECT_DOUBLE_EQ(odd_crop.cy, camera.cy - 1);
  odd.width = 1241;  // narrower than the crop
  EXPECT_THROW(KittiCamera(odd, Options(true)), std::invalid_argument);
  EXPECT_NO_THROW(KittiCamera(odd, Options(false)));
  KittiOptions bad = Options(true);
  bad.crop_height = 0;
  EXPECT_THROW(bad.Check(), std::invalid_argument);
  EXPECT_THROW(KittiCamera(camera, bad), std::invalid_argument);
}

TEST(KittiFormatTest, VehicleFrameMapsToKittisObjectFrameByARotation) {
  // Forward stays forward, up becomes KITTI's -y (y is down), left becomes KITTI's z.
  EXPECT_EQ(KittiObjectFromVehicle({1, 0, 0}), Eigen::Vector3d(1, 0, 0));
  EXPECT_EQ(KittiObjectFromVehicle({0, 0, 1}), Eigen::Vector3d(0, -1, 0));
  EXPECT_EQ(KittiObjectFromVehicle({0, 1, 0}), Eigen::Vector3d(0, 0, 1));
  Eigen::Matrix3d m;
  for (int i = 0; i < 3; ++i) m.col(i) = KittiObjectFromVehicle(Eigen::Vector3d::Unit(i));
  EXPECT_DOUBLE_EQ(m.determinant(), 1.0);
  // Our box corners are the devkit's corners x = +-l/2, y in {0, -h}, z = +-w/2.
  const double l = 5.233, w = 1.9, h = 0.96;
  std::set<std::array<double, 3>> ours, devkit;
  for (const Eigen::Vector3d& c : BoxCorners(l, w, h)) {
    const Eigen::Vector3d k = KittiObjectFromVehicle(c);
    ours.insert({k.x(), k.y() + 0.0, k.z()});
  }
  for (double x : {l / 2, -l / 2})
    for (double y : {0.0, -h})
      for (double z : {w / 2, -w / 2}) devkit.insert({x, y, z});
  EXPECT_EQ(ours, devkit);
  // R_y(ry) e_x is the forward direction (cos ry, 0, -sin ry).
  const Eigen::Vector3d f = KittiRotationY(0.3) * Eigen::Vector3d::UnitX();
  EXPECT_LT((f - Eigen::Vector3d(std::cos(0.3), 0, -std::sin(0.3))).norm(), 1e-15);
}

TEST(KittiFormatTest, YawOfAPitchedCarIsItsForwardProjectedOnTheXZPlane) {
  CarLabel car;
  car.in_view = true;
  car.length = 5.233;
  car.width = 1.9;
  car.height = 0.96;
  // Camera frame: a car heading 30 deg to the right of the optical axis, pitched nose-up 8 deg
  // and rolled 5 deg: its up axis is no longer the camera's -y.
  // Upright and along the optical axis: forward = camera z, left = -x, up = -y.
  const Eigen::Matrix3d upright = (Eigen::Matrix3d() << 0, -1, 0, 0, 0, -1, 1, 0, 0).finished();
  const Eigen::Matrix3d cam_from_car_rotation =
      Eigen::AngleAxisd(-30 * kDeg, -Eigen::Vector3d::UnitY()).toRotationMatrix() * upright *
      Eigen::AngleAxisd(-8 * kDeg, Eigen::Vector3d::UnitY()).toRotationMatrix() *
      Eigen::AngleAxisd(5 * kDeg, Eigen::Vector3d::UnitX()).toRotationMatrix();
  car.cam_from_car.linear() = cam_from_car_rotation;
  car.cam_from_car.translation() = Eigen::Vector3d(3.0, 0.6, 20.0);
  const KittiObject o = MakeKittiObject(car, KittiOptions::Box::kAmodal);
  Eigen::Vector3d f = cam_from_car_rotation.col(0);
  EXPECT_GT(std::abs(f.y()), 0.1);  // really pitched
  f.y() = 0.0;
  f.normalize();
  EXPECT_LT((KittiRotationY(o.rotation_y) * Eigen::Vector3d::UnitX() - f).norm(), 1e-12);
  // ry = 0 faces the camera's +x (right), ry = -90 deg away from the camera along +z; 30 deg
  // right of the optical axis is ry = -60 deg.
  EXPECT_NEAR(o.rotation_y, -60 * kDeg, 1e-12);
  EXPECT_EQ(o.location, car.cam_from_car.translation());
  // The box is no longer the car's exact pose: it stays upright.
  EXPECT_GT((KittiCamFromCar(o).linear() - cam_from_car_rotation).norm(), 0.1);
}

TEST(KittiFormatTest, BoxChoices) {
  CarLabel car;
  car.in_view = true;
  car.box2d = {10, 20, 110, 80};
  const auto box = [&](KittiOptions::Box b) { return MakeKittiObject(car, b).bbox; };
  EXPECT_EQ(box(KittiOptions::Box::kMask), car.box2d);  // no mask: the amodal box
  car.box2d_visible = std::array<double, 4>{30.5, 40.5, 100.5, 79.5};
  EXPECT_EQ(box(KittiOptions::Box::kMask), *car.box2d_visible);
  EXPECT_EQ(box(KittiOptions::Box::kAmodal), car.box2d);
  car.keypoints[2].uv = {50, 60};
  car.keypoints[2].vis = kOccluded;
  car.keypoints[3].uv = {500, 500};  // outside: ignored
  car.keypoints[3].vis = kOutside;
  EXPECT_EQ(box(KittiOptions::Box::kKeypoints), car.box2d);  // one keypoint: the amodal box
  car.keypoints[6].uv = {40, 70.25};
  car.keypoints[6].vis = kVisible;
  car.keypoints[8].uv = {45, 65};
  car.keypoints[8].vis = kVisible;
  EXPECT_EQ(box(KittiOptions::Box::kKeypoints), (std::array<double, 4>{40, 60, 50, 70.25}));
}

TEST(KittiFormatTest, LabelTextHasFifteenColumnsAndSixDecimals) {
  FrameLabels labels;
  CarLabel car;
  car.in_view = true;
  car.truncation = 0.25;
  car.kitti_occluded = 2;
  car.box2d = {100.25, 200.5, 300.125, 400};
  car.length = 5.233;
  car.width = 1.9;
  car.height = 0.96;
  // Facing the camera (forward = camera -z), 10 m ahead and 2 m right: ry = atan2(1, 0) = pi/2,
  // alpha = pi/2 - atan2(2, 10).
  car.cam_from_car.linear() = (Eigen::Matrix3d() << 0, 1, 0, 0, 0, -1, -1, 0, 0).finished();
  car.cam_from_car.translation() = Eigen::Vector3d(2.0, 1.5, 10.0);
  labels.cars = {car};
  labels.cars.push_back(car);
  labels.cars.back().in_view = false;
  const std::string text = KittiLabelText(labels, KittiOptions::Box::kAmodal);
  char expected[256];
  std::snprintf(expected, sizeof(expected),
                "Car 0.250000 2 %.6f 100.250000 200.500000 300.125000 400.000000 0.960000 "
                "1.900000 5.233000 2.000000 1.500000 10.000000 1.570796\n",
                kPi / 2 - std::atan2(2.0, 10.0));
  EXPECT_EQ(text, expected);
  // Driving right to left (forward = camera -x): ry = -pi, written inside [-pi, pi].
  labels.cars.back().in_view = true;
  labels.cars.back().cam_from_car.linear() =
      (Eigen::Matrix3d() << -1, 0, 0, 0, 0, -1, 0, -1, 0).finished();
  const std::string crossing = KittiLabelText(labels, KittiOptions::Box::kAmodal);
  EXPECT_EQ(crossing.substr(crossing.size() - 11), " -3.141592\n");
  EXPECT_GE(ParseKittiLabelText(crossing)[1].rotation_y, -kPi);

  // Labels of a distorted camera are not KITTI labels.
  labels.camera.dist = {-0.08, 0.012, 0.0, 0.0, 0.0};
  EXPECT_THROW(KittiLabelText(labels, KittiOptions::Box::kAmodal), std::invalid_argument);

  // Parser: a score column, and errors naming the line.
  const std::vector<KittiObject> with_score = ParseKittiLabelText(
      "\nCar 0 0 0 1 2 3 4 1 2 3 4 5 6 0.5 0.9\nPedestrian 0.1 1 0 1 2 3 4 1 2 3 4 5 6 0.5\n");
  ASSERT_EQ(with_score.size(), 2u);
  EXPECT_EQ(*with_score[0].score, 0.9);
  EXPECT_EQ(with_score[1].type, "Pedestrian");
  EXPECT_FALSE(with_score[1].score);
  const auto message = [](const std::string& t) {
    try {
      ParseKittiLabelText(t);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message(text + "Car 0 0 0 1 2 3\n").find("line 2"), std::string::npos);
  EXPECT_NE(message("Car 0 0.5 0 1 2 3 4 1 2 3 4 5 6 0.5\n").find("occluded"), std::string::npos);
  EXPECT_NE(message("Car 0 0 0 1 2 x 4 1 2 3 4 5 6 0.5\n").find("field 7"), std::string::npos);

  // Negative dimensions: an error naming line and column, except on DontCare lines (KITTI's
  // own ground truth writes -1 there).
  try {
    ParseKittiLabelText(text + "Car 0 0 0 1 2 3 4 1.5 -1.9 5.2 4 5 6 0.5 0.9\n");
    ADD_FAILURE() << "negative width accepted";
  } catch (const KittiParseError& e) {
    EXPECT_EQ(e.line, 2);
    EXPECT_EQ(e.field, "w");
    EXPECT_NE(std::string(e.what()).find("negative"), std::string::npos) << e.what();
  }
  const std::vector<KittiObject> dont_care =
      ParseKittiLabelText("DontCare -1 -1 -10 500 180 520 200 -1 -1 -1 -1000 -1000 -1000 -10\n");
  ASSERT_EQ(dont_care.size(), 1u);
  EXPECT_EQ(dont_care[0].h, -1.0);
  EXPECT_EQ(dont_care[0].line, 1);
}

TEST(KittiFormatTest, CalibTextIsKittisFormat) {
  const CameraIntrinsics kitti = KittiCamera(FrontLeft().intrinsics, Options(true));
  const Eigen::Isometry3d cam_from_vehicle = FrontLeft().vehicle_from_cam.inverse();
  const std::string text = KittiCalibText(kitti, cam_from_vehicle);
  const std::regex number(R"([-]?[0-9]\.[0-9]{12}e[+-][0-9]{2})");
  const std::vector<std::pair<std::string, int>> lines = {{"P0", 12},
                                                          {"P1", 12},
                                                          {"P2", 12},
                                                          {"P3", 12},
                                                          {"R0_rect", 9},
                                                          {"Tr_velo_to_cam", 12},
                                                          {"Tr_imu_to_velo", 12}};
  std::istringstream in(text);
  std::string line;
  for (const auto& [key, count] : lines) {
    ASSERT_TRUE(std::getline(in, line));
    ASSERT_EQ(line.rfind(key + ": ", 0), 0u) << line;
    std::istringstream words(line.substr(key.size() + 2));
    std::string word;
    int n = 0;
    while (words >> word) {
      EXPECT_TRUE(std::regex_match(word, number)) << word;
      ++n;
    }
    EXPECT_EQ(n, count) << key;
  }
  EXPECT_FALSE(std::getline(in, line));
  EXPECT_NE(text.find("P2: 1.371000000000e+03 0.000000000000e+00 6.205000000000e+02 "
                      "0.000000000000e+00 0.000000000000e+00 1.371000000000e+03 "
                      "1.875000000000e+02 0.000000000000e+00 0.000000000000e+00 "
                      "0.000000000000e+00 1.000000000000e+00 0.000000000000e+00\n"),
            std::string::npos);

  const KittiCalib calib = ParseKittiCalibText(text);
  Eigen::Matrix<double, 3, 4> p = Eigen::Matrix<double, 3, 4>::Zero();
  p.leftCols<3>() = kitti.K();
  for (int i = 0; i < 4; ++i) EXPECT_EQ(calib.P[i], p);
  EXPECT_EQ(calib.R0_rect, Eigen::Matrix3d::Identity());
  EXPECT_LT((calib.Tr_velo_to_cam - cam_from_vehicle.matrix().topRows<3>()).norm(), 1e-12);
  EXPECT_EQ(calib.Tr_imu_to_velo, (Eigen::Matrix<double, 3, 4>::Identity()));
  // The camera's centre: 0.62 m ahead, 0.16 m left, 0.66 m up in the ego frame.
  const Eigen::Vector3d centre =
      -calib.Tr_velo_to_cam.leftCols<3>().transpose() * calib.Tr_velo_to_cam.col(3);
  EXPECT_LT((centre - Eigen::Vector3d(0.62, 0.16, 0.66)).norm(), 1e-12);

  // A distorted camera has no KITTI P.
  EXPECT_THROW(KittiCalibText(FrontLeft().intrinsics, cam_from_vehicle), std::invalid_argument);
  // Parser: P2 alone is enough; wrong counts and missing P2 are errors naming the line.
  const KittiCalib p2_only = ParseKittiCalibText("P2: 1 0 2 0 0 1 3 0 0 0 1 0\nfoo: bar\n");
  EXPECT_EQ(p2_only.P[0](0, 2), 2.0);
  EXPECT_EQ(p2_only.Tr_velo_to_cam, (Eigen::Matrix<double, 3, 4>::Identity()));
  EXPECT_THROW(ParseKittiCalibText("P0: 1 0 2 0 0 1 3 0 0 0 1 0\n"), std::invalid_argument);
  try {
    ParseKittiCalibText("P2: 1 0 2 0 0 1 3 0 0 0 1 0\nR0_rect: 1 0 0 0 1 0 0 0\n");
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("line 2"), std::string::npos) << e.what();
  }
}

TEST(KittiFormatTest, WrapAngleIsHalfOpen) {
  EXPECT_DOUBLE_EQ(KittiWrapAngle(kPi), -kPi);
  EXPECT_DOUBLE_EQ(KittiWrapAngle(-kPi), -kPi);
  EXPECT_NEAR(KittiWrapAngle(3 * kPi / 2), -kPi / 2, 1e-15);
  EXPECT_NEAR(KittiWrapAngle(-7.0), -7.0 + 2 * kPi, 1e-15);
  EXPECT_DOUBLE_EQ(KittiWrapAngle(0.25), 0.25);
}

}  // namespace
}  // namespace sparksim
