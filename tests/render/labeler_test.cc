// The labeler against known answers: self-occlusion side-on, the image border on both sides of
// the edge, a wall, a car hiding another, truncation, a car behind the camera, the surface
// tolerance, and labels.json round trips.
#include "sparksim/render/labeler.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "sparksim/io/camera_io.h"
#include "sparksim/io/labels_json.h"
#include "sparksim/render/renderer.h"
#include "test_meshes.h"

namespace sparksim {
namespace {

using testing::AddBox;
using testing::AddGroundSquare;
using testing::BoxCar;

const CarAsset& Eav24() {
  static const CarAsset car =
      LoadCarAsset(std::string(SPARKSIM_SOURCE_DIR) + "/assets/eav24/eav24.glb");
  return car;
}

Eigen::Isometry3d CarPose(double x, double y, double yaw_rad) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(x, y, 0.0);
  pose.linear() = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return pose;
}

// A camera at `height` above the origin looking along +x, pitched down by `pitch_rad`.
Eigen::Isometry3d WorldFromCam(double height, double pitch_rad = 0.0) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = VehicleFromCamRotation(0.0, pitch_rad, 0.0);
  pose.translation() = Eigen::Vector3d(0.0, 0.0, height);
  return pose;
}

// The default camera with the distortion `dist`.
CameraIntrinsics Lens(std::vector<double> dist) {
  CameraIntrinsics in;
  in.dist = std::move(dist);
  return in;
}

CameraIntrinsics DefaultIntrinsics() { return Lens({-0.08, 0.012, 0.0, 0.0, 0.0}); }

TriangleMesh Ground() {
  TriangleMesh ground;
  AddGroundSquare(ground, 1000.0f, -0.001f);  // just below the tyres' contact
  return ground;
}

constexpr double kDeg = M_PI / 180.0;

TEST(LabelerTest, SideOnCarHidesItsFarWheelsFromItself) {
  World world(Ground(), Eav24().mesh);
  // Forward along +y: the car's left side faces the camera.
  world.SetCars(std::vector<Eigen::Isometry3d>{CarPose(20.0, 0.0, 90.0 * kDeg)});
  const Camera camera(DefaultIntrinsics());
  const Labeler labeler(Eav24());
  const FrameLabels labels = labeler.Label(world, camera, WorldFromCam(0.66));
  ASSERT_EQ(labels.cars.size(), 1u);
  const CarLabel& car = labels.cars[0];
  const auto vis = [&](Keypoint k) { return car.keypoints[static_cast<int>(k)]; };
  // The near-side wheel keypoints lie on the wheels' own surfaces and are visible.
  EXPECT_EQ(vis(Keypoint::kWheelFrontLeft).vis, kVisible);
  EXPECT_EQ(vis(Keypoint::kWheelRearLeft).vis, kVisible);
  EXPECT_EQ(vis(Keypoint::kFrontWingLeft).vis, kVisible);
  EXPECT_EQ(vis(Keypoint::kRearWingLeft).vis, kVisible);
  for (Keypoint k : {Keypoint::kWheelFrontRight, Keypoint::kWheelRearRight}) {
    EXPECT_EQ(vis(k).vis, kOccluded) << kKeypointNames[static_cast<int>(k)];
    EXPECT_EQ(vis(k).occluder, Occluder::kSelf);
  }
  EXPECT_NEAR(car.heading, 90.0 * kDeg, 1e-9);
  EXPECT_NEAR(car.distance_m, std::hypot(20.0, 0.48 - 0.66), 1e-9);
  EXPECT_NEAR(car.truncation, 0.0, 0.0);
  EXPECT_TRUE(car.in_view);
}

TEST(LabelerTest, RearViewSeesTheRearWingAndTopCamera) {
  World world(Ground(), Eav24().mesh);
  world.SetCars(std::vector<Eigen::Isometry3d>{CarPose(15.0, 0.0, 0.0)});  // driving away
  const Labeler labeler(Eav24());
  const FrameLabels labels = labeler.Label(world, Camera(DefaultIntrinsics()), WorldFromCam(0.66));
  const CarLabel& car = labels.cars[0];
  EXPECT_NEAR(car.heading, 0.0, 1e-12);
  for (Keypoint k : {Keypoint::kTopCamera, Keypoint::kRearWingLeft, Keypoint::kRearWingRight}) {
    EXPECT_EQ(car.keypoints[static_cast<int>(k)].vis, kVisible)
        << kKeypointNames[static_cast<int>(k)];
  }
  // The front wing is hidden behind the car's own body.
  EXPECT_EQ(car.keypoints[static_cast<int>(Keypoint::kFrontWingLeft)].occluder, Occluder::kSelf);
}

// The top camera is the highest point of its lens dome: seen from below at close range the ray
// to it grazes the dome and enters its flat top's rim 5-8 mm before the keypoint, beyond the
// along-ray tolerance, yet the keypoint's pixel shows the dome within a centimetre of it.
TEST(LabelerTest, TopCameraIsVisibleFromBelowAtCloseRange) {
  World world(Ground(), Eav24().mesh);
  const Labeler labeler(Eav24());
  const Camera camera(DefaultIntrinsics());
  const int k = static_cast<int>(Keypoint::kTopCamera);
  for (double range : {3.0, 4.0, 5.0, 6.0, 8.0}) {
    for (double heading_deg : {90.0, 180.0, 270.0}) {
      // The top camera `range` ahead of the camera, the car turned by `heading_deg`.
      const double yaw = heading_deg * kDeg;
      const Eigen::Vector3d kp = Eav24().keypoints[k];
      const Eigen::Vector2d offset = Eigen::Rotation2Dd(yaw) * kp.head<2>();
      world.SetCars(std::vector<Eigen::Isometry3d>{CarPose(range - offset.x(), -offset.y(), yaw)});
      const CarLabel car = labeler.Label(world, camera, WorldFromCam(0.66)).cars[0];
      EXPECT_EQ(car.keypoints[k].vis, kVisible)
          << range << " m, heading " << heading_deg << " deg, occluder "
          << static_cast<int>(car.keypoints[k].occluder);
    }
  }
  // Without the self radius the rim of the dome's flat top hides it at 3 m.
  LabelOptions along_ray_only;
  along_ray_only.self_radius_m = 0.0;
  const Eigen::Vector2d offset = Eigen::Rotation2Dd(M_PI) * Eav24().keypoints[k].head<2>();
  world.SetCars(std::vector<Eigen::Isometry3d>{CarPose(3.0 - offset.x(), -offset.y(), M_PI)});
  const CarLabel car =
      Labeler(Eav24(), along_ray_only).Label(world, camera, WorldFromCam(0.66)).cars[0];
  EXPECT_EQ(car.keypoints[k].vis, kOccluded);
  EXPECT_EQ(car.keypoints[k].occluder, Occluder::kSelf);
}

// Moves a box car sideways until keypoint `k` projects at u = target (bisection), and labels.
CarLabel LabelAtColumn(const CarAsset& asset, int k, double target_u, const Camera& camera,
                       const World* extra = nullptr) {
  const Eigen::Isometry3d world_from_cam = WorldFromCam(0.5);
  const Eigen::Isometry3d cam_from_world = world_from_cam.inverse();
  double lo = -30.0, hi = 30.0;  // lateral offset (world y); u decreases as y grows
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    const Eigen::Vector3d p = cam_from_world * (CarPose(20.0, mid, 0.0) * asset.keypoints[k]);
    (camera.Project(p).uv.x() > target_u ? lo : hi) = mid;
  }
  World world(TriangleMesh{}, asset.mesh);
  world.SetCars(std::vector<Eigen::Isometry3d>{CarPose(20.0, 0.5 * (lo + hi), 0.0)});
  const Labeler labeler(asset);
  return labeler.Label(world, camera, world_from_cam).cars[0];
}

TEST(LabelerTest, KeypointsOnBothSidesOfTheImageBorderGetTheDocumentedFlag) {
  // The rear-left top corner of a box car, seen from behind, visible when inside the image.
  const CarAsset asset = BoxCar(4.0f, 1.8f, 1.0f);
  const Camera camera(DefaultIntrinsics());
  const int k = static_cast<int>(Keypoint::kRearWingLeft);  // (-l, +w, h): the rear top corner
  for (double offset : {0.3, 0.01, 1e-6}) {
    const CarLabel inside = LabelAtColumn(asset, k, -0.5 + offset, camera);
    EXPECT_NEAR(inside.keypoints[k].uv.x(), -0.5 + offset, 1e-7);
    EXPECT_EQ(inside.keypoints[k].vis, kVisible) << offset;
    const CarLabel outside = LabelAtColumn(asset, k, -0.5 - offset, camera);
    EXPECT_EQ(outside.keypoints[k].vis, kOutside) << offset;
    EXPECT_TRUE(outside.in_view);  // the rest of the car is still in the image
  }
  // The right border: u < width - 0.5 is inside.
  const int right = static_cast<int>(Keypoint::kRearWingRight);
  EXPECT_EQ(LabelAtColumn(asset, right, 1919.5 - 0.01, camera).keypoints[right].vis, kVisible);
  EXPECT_EQ(LabelAtColumn(asset, right, 1919.5 + 0.01, camera).keypoints[right].vis, kOutside);
}

TEST(LabelerTest, CarJustOutsideTheImageIsNotInView) {
  const CarAsset asset = BoxCar(4.0f, 1.8f, 1.0f);
  const Camera camera(DefaultIntrinsics());
  // The right-most silhouette point of a car seen from behind on the left is its front right
  // corner (farther away, so nearer the image centre); put it just left of the border, then
  // just right of it.
  const int k = static_cast<int>(Keypoint::kFrontWingRight);
  const CarLabel out = LabelAtColumn(asset, k, -0.5 - 0.05, camera);
  EXPECT_FALSE(out.in_view);
  EXPECT_EQ(out.num_in_image, 0);
  EXPECT_DOUBLE_EQ(out.truncation, 1.0);
  const CarLabel in = LabelAtColumn(asset, k, -0.5 + 0.05, camera);
  EXPECT_TRUE(in.in_view);
  EXPECT_NEAR(in.box2d[0], -0.5, 1e-12);
  EXPECT_NEAR(in.box2d[2], -0.45, 1e-6);
  EXPECT_GT(in.truncation, 0.99);
}

TEST(LabelerTest, CarBehindAWallIsHiddenByTheTrackUntilTheCameraRises) {
  TriangleMesh scene = Ground();
  AddBox(scene, {10.0f, -20.0f, 0.0f}, {10.5f, 20.0f, 2.0f});  // a 2 m wall across the view
  World world(scene, Eav24().mesh);
  world.SetCars(std::vector<Eigen::Isometry3d>{CarPose(25.0, 0.0, 90.0 * kDeg)});
  const Camera camera(DefaultIntrinsics());
  const Labeler labeler(Eav24());
  const CarLabel low = labeler.Label(world, camera, WorldFromCam(0.66)).cars[0];
  for (int k = 0; k < kNumKeypoints; ++k) {
    EXPECT_EQ(low.keypoints[k].vis, kOccluded) << kKeypointNames[k];
    EXPECT_EQ(low.keypoints[k].occluder, Occluder::kTrack) << kKeypointNames[k];
  }
  EXPECT_EQ(low.kitti_occluded, 2);
  // 8 m up, looking down at the car over the wall: the near side is visible again.
  const double pitch = std::atan2(8.0 - 0.5, 25.0);
  const CarLabel high = labeler.Label(world, camera, WorldFromCam(8.0, pitch)).cars[0];
  for (Keypoint k : {Keypoint::kWheelFrontLeft, Keypoint::kWheelRearLeft, Keypoint::kTopCamera,
                     Keypoint::kRearWingLeft}) {
    EXPECT_EQ(high.keypoints[static_cast<int>(k)].vis, kVisible)
        << kKeypointNames[static_cast<int>(k)];
  }
}

TEST(LabelerTest, NearCarHidesExactlyTheFarCarsKeypointsBehindItsSilhouette) {
  // Far car 20 m ahead driving away; a near car 10 m ahead, 0.6 m left, covers the far car's
  // left half. The renderer's instance ids, from independent primary rays through the ray
  // table, say which far-car keypoints lie behind the near car.
  const CarAsset& asset = Eav24();
  TriangleMesh ground = Ground();
  World world(ground, asset.mesh);
  world.SetCars(std::vector<Eigen::Isometry3d>{CarPose(10.0, 0.6, 0.0), CarPose(20.0, 0.0, 0.0)});
  const Camera camera(DefaultIntrinsics());
  const RayTable table(camera);
  const Eigen::Isometry3d world_from_cam = WorldFromCam(0.66);
  const Labeler labeler(asset);
  const FrameLabels labels = labeler.Label(world, camera, world_from_cam);
  ShadingTables shading;
  shading.static_materials = {ShadingMaterial{}};
  shading.static_triangle_material.assign(ground.triangles.size(), 0);
  shading.car_materials = {{ShadingMaterial{}}};
  shading.car_triangle_material.assign(asset.mesh.triangles.size(), 0);
  RenderOptions options;
  options.shadows = false;
  const RenderResult render = Render(world, table, world_from_cam, shading, Lighting{}, options);
  const CarLabel& far = labels.cars[1];
  int by_near = 0, not_by_near = 0;
  for (int k = 0; k < kNumKeypoints; ++k) {
    const KeypointLabel& kp = far.keypoints[k];
    ASSERT_GT(kp.vis, 0) << kKeypointNames[k];
    // Skip keypoints within 1.5 px of the near car's silhouette (a sampling question).
    bool near_all = true, near_none = true;
    for (int dy = -2; dy <= 2; ++dy) {
      for (int dx = -2; dx <= 2; ++dx) {
        const int id = render.ids.at(static_cast<int>(std::lround(kp.uv.x())) + dx,
                                     static_cast<int>(std::lround(kp.uv.y())) + dy);
        near_all &= id == 1;
        near_none &= id != 1;
      }
    }
    if (near_all) {
      EXPECT_EQ(kp.vis, kOccluded) << kKeypointNames[k];
      EXPECT_EQ(kp.occluder, Occluder::kCar) << kKeypointNames[k];
      EXPECT_EQ(kp.occluder_id, 1) << kKeypointNames[k];
      ++by_near;
    } else if (near_none) {
      EXPECT_FALSE(kp.occluder == Occluder::kCar) << kKeypointNames[k];
      ++not_by_near;
    }
  }
  EXPECT_GE(by_near, 2);
  EXPECT_GE(not_by_near, 2);
  // The far car's left rear-wing tip is behind the near car, its right one is not.
  EXPECT_EQ(far.keypoints[static_cast<int>(Keypoint::kRearWingLeft)].occluder_id, 1);
  EXPECT_EQ(far.keypoints[static_cast<int>(Keypoint::kRearWingRight)].vis, kVisible);
  // Masks: the far car is partly hidden, the near one not at all.
  FrameLabels with_image = labels;
  labeler.AddImageMeasurements(world, table, world_from_cam, render.ids, with_image);
  EXPECT_TRUE(with_image.cars[1].occlusion_from_pixels);
  EXPECT_GT(with_image.cars[1].occlusion, 0.2);
  EXPECT_LT(with_image.cars[1].occlusion, 0.9);
  EXPECT_LT(with_image.cars[0].occlusion, 0.002);
  EXPECT_EQ(with_image.cars[0].kitti_occluded, 0);
}

TEST(LabelerTest, TruncationOfAHalfVisiblePlateMatchesTheAnalyticValue) {
  // A plate 4 m wide, 1 m high, 2 cm thick, face-on at 10 m through a pinhole camera at its
  // mid-height: its image is a 548.4 x 137.1 px rectangle (plus 1 px of side faces). Put its
  // centre at u = -0.5 + 100: 174.2 of 548.4 px are outside, truncation 0.3177.
  const CarAsset plate = BoxCar(0.02f, 4.0f, 1.0f);
  CameraIntrinsics in;  // pinhole
  const Camera camera(in);
  const double fx = in.fx;
  const double centre_u = -0.5 + 100.0;
  // u = fx * (-y) / 10 + cx  =>  y = (cx - u) * 10 / fx
  const double y = (in.cx - centre_u) * 10.0 / fx;
  World world(TriangleMesh{}, plate.mesh);
  world.SetCars(std::vector<Eigen::Isometry3d>{CarPose(10.0, y, 0.0)});
  const Labeler labeler(plate);
  const CarLabel label = labeler.Label(world, camera, WorldFromCam(0.5)).cars[0];
  const double half_px = fx * 2.0 / 10.0;
  const double analytic = (half_px - 100.0) / (2.0 * half_px);
  EXPECT_NEAR(label.truncation, analytic, 0.02);
  EXPECT_NEAR(label.box2d[0], -0.5, 1e-12);
  EXPECT_NEAR(label.box2d[2], centre_u + half_px, 1.5);

  // The EAV24 side-on, its centre on the left border: keypoints left of it are outside (0),
  // those right of it inside.
  World car_world(Ground(), Eav24().mesh);
  const double yc = (in.cx + 0.5) * 20.0 / fx;  // box centre projects to u = -0.5
  car_world.SetCars(std::vector<Eigen::Isometry3d>{CarPose(20.0, yc, 90.0 * kDeg)});
  const Labeler eav_labeler(Eav24());
  const CarLabel half = eav_labeler.Label(car_world, camera, WorldFromCam(0.66)).cars[0];
  int outside = 0;
  for (const KeypointLabel& kp : half.keypoints) {
    if (kp.uv.x() < -0.5) {
      EXPECT_EQ(kp.vis, kOutside);
      ++outside;
    } else {
      EXPECT_GT(kp.vis, 0);
    }
  }
  EXPECT_GE(outside, 3);
  EXPECT_GT(half.truncation, 0.35);
  EXPECT_LT(half.truncation, 0.65);
}

TEST(LabelerTest, CarAlongsideTheCameraHasTheBoxOfItsVisiblePart) {
  // A car 3.8 m to the left whose rear half is behind the camera plane: its silhouette reaches
  // far above and below the image, but only outside it. The amodal box must be the box of the
  // silhouette's part inside the image, as rendered.
  World world(Ground(), Eav24().mesh);
  world.SetCars(std::vector<Eigen::Isometry3d>{CarPose(2.9, 3.8, 0.08)});
  const Camera camera(DefaultIntrinsics());
  const RayTable table(camera);
  const Eigen::Isometry3d world_from_cam = WorldFromCam(0.66);
  const Labeler labeler(Eav24());
  FrameLabels labels = labeler.Label(world, camera, world_from_cam);
  ShadingTables shading;
  shading.static_materials = {ShadingMaterial{}};
  shading.static_triangle_material.assign(2, 0);
  shading.car_materials = {{ShadingMaterial{}}};
  shading.car_triangle_material.assign(Eav24().mesh.triangles.size(), 0);
  const RenderResult render = Render(world, table, world_from_cam, shading, Lighting{});
  labeler.AddImageMeasurements(world, table, world_from_cam, render.ids, labels);
  const CarLabel& car = labels.cars[0];
  ASSERT_TRUE(car.in_view);
  ASSERT_TRUE(car.box2d_visible.has_value());
  EXPECT_GT(car.truncation, 0.5);
  EXPECT_NEAR(car.box2d[0], -0.5, 1e-9);
  for (int k = 0; k < 4; ++k) EXPECT_NEAR(car.box2d[k], (*car.box2d_visible)[k], 1.0) << k;
  EXPECT_LT(car.box2d[3] - car.box2d[1], 700.0);  // not the whole image height
}

// The box from the hull's contour equals the box from every hull vertex and edge (and the
// truncation, for cars across the border), over random poses at 3-120 m, every heading, under
// strong distortion and through a pinhole.
TEST(LabelerTest, ContourSilhouetteGivesTheBoxOfTheWholeHull) {
  World world(Ground(), Eav24().mesh);
  LabelOptions full;
  full.contour_silhouette = false;
  const Labeler contour(Eav24()), every(Eav24(), full);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int in_view = 0, across = 0;
  for (const CameraIntrinsics& in :
       {DefaultIntrinsics(), Lens({-0.3, 0.09, 0.0, 0.0, 0.0}), Lens({0.0, 0.0, 0.0, 0.0, 0.0})}) {
    const Camera camera(in);
    for (int i = 0; i < 300; ++i) {
      const double range = 3.0 + 117.0 * unit(rng);
      world.SetCars(std::vector<Eigen::Isometry3d>{
          CarPose(range, (unit(rng) - 0.5) * 2.4 * range, 2.0 * M_PI * unit(rng))});
      const FrameLabels a = contour.Label(world, camera, WorldFromCam(0.66));
      const FrameLabels b = every.Label(world, camera, WorldFromCam(0.66));
      const CarLabel& ca = a.cars[0];
      const CarLabel& cb = b.cars[0];
      ASSERT_EQ(ca.in_view, cb.in_view) << i;
      if (!ca.in_view) continue;
      ++in_view;
      across += ca.truncation > 0.0;
      for (int k = 0; k < 4; ++k) ASSERT_NEAR(ca.box2d[k], cb.box2d[k], 0.01) << i << " " << k;
      ASSERT_NEAR(ca.truncation, cb.truncation, 1e-4) << i;
    }
  }
  EXPECT_GT(in_view, 500);
  EXPECT_GT(across, 50);
}

// Across the image border the box is the union of the parts' clipped silhouettes. Skipping the
// parts whose image bound adds nothing leaves it bit for bit the same, over random poses that
// cross the border at 2-60 m (beside the camera, half behind it, at the top and bottom edges),
// under five lenses, one of them folding inside the image's corners (parts beyond its valid
// radius have no bound).
TEST(LabelerTest, SkippingCoveredPartsLeavesTheBoxOfCarsAcrossTheBorderUnchanged) {
  World world(Ground(), Eav24().mesh);
  LabelOptions every_part;
  every_part.skip_covered_parts = false;
  const Labeler skipping(Eav24()), exhaustive(Eav24(), every_part);
  const std::vector<CameraIntrinsics> lenses = {
      DefaultIntrinsics(), Lens({-0.3, 0.09, 0.0, 0.0, 0.0}),       // strong barrel
      Lens({-0.12, 0.03, 0.0025, -0.0018, 0.0}),                    // tangential terms
      Lens({-0.35, 0.0, 0.0, 0.0, 0.0}),                            // valid out to r = 0.976
      Lens({0.25, -0.08, 0.001, 0.0015, 0.01, 0.6, -0.05, 0.02})};  // rational
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int across = 0;
  for (const CameraIntrinsics& in : lenses) {
    const Camera camera(in);
    for (int i = 0; i < 300; ++i) {
      const double ahead = -2.0 + 62.0 * unit(rng);
      // The image's half-width at this depth is 0.7 of it: lateral offsets around the border.
      const double side = (0.45 + 0.5 * unit(rng)) * std::max(std::abs(ahead), 2.0);
      const Eigen::Isometry3d pose =
          CarPose(ahead, unit(rng) < 0.5 ? side : -side, 2.0 * M_PI * unit(rng));
      world.SetCars(std::vector<Eigen::Isometry3d>{pose});
      const Eigen::Isometry3d world_from_cam = WorldFromCam(0.3 + 2.0 * unit(rng), 0.3 * unit(rng));
      const CarLabel a = skipping.Label(world, camera, world_from_cam).cars[0];
      const CarLabel b = exhaustive.Label(world, camera, world_from_cam).cars[0];
      ASSERT_EQ(a.in_view, b.in_view) << i;
      ASSERT_EQ(a.truncation, b.truncation) << i;
      if (!a.in_view || a.truncation == 0.0) continue;
      ++across;
      for (int k = 0; k < 4; ++k) ASSERT_EQ(a.box2d[k], b.box2d[k]) << i << " " << k;
    }
  }
  EXPECT_GT(across, 400);
}

// The box of the mesh's triangles inside the image, computed independently of the labeler:
// each triangle clipped at the near plane in 3D, its edges projected (sampled every 2 px or
// finer under distortion: a distorted line bends by far less than 0.01 px over 2 px), the polygon
// clipped to the image (Sutherland-Hodgman), the boxes of the clipped polygons united. Empty when
// no triangle reaches the image; `in_model` false when a sample leaves the lens model.
struct MeshBox {
  Eigen::AlignedBox2d box;
  bool in_model = true;
};
MeshBox MeshBoxInImage(const TriangleMesh& mesh, const Camera& camera,
                       const Eigen::Isometry3d& cam_from_car, double near) {
  using Polygon = std::vector<Eigen::Vector2d>;
  const double w = camera.width() - 0.5, h = camera.height() - 0.5;
  // Clips `poly` to the half-plane where `inside` holds; `cut` intersects an edge with its line.
  const auto clip = [](const Polygon& poly, auto inside, auto cut) {
    Polygon out;
    for (std::size_t i = 0; i < poly.size(); ++i) {
      const Eigen::Vector2d& a = poly[i];
      const Eigen::Vector2d& b = poly[(i + 1) % poly.size()];
      if (inside(a)) out.push_back(a);
      if (inside(a) != inside(b)) out.push_back(cut(a, b));
    }
    return out;
  };
  const auto at_x = [](double x) {
    return [x](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
      return Eigen::Vector2d(x, a.y() + (b.y() - a.y()) * (x - a.x()) / (b.x() - a.x()));
    };
  };
  const auto at_y = [](double y) {
    return [y](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
      return Eigen::Vector2d(a.x() + (b.x() - a.x()) * (y - a.y()) / (b.y() - a.y()), y);
    };
  };
  MeshBox result;
  std::vector<Eigen::Vector3d> cam(mesh.vertices.size());
  std::vector<Projection> image(mesh.vertices.size());
  for (std::size_t v = 0; v < cam.size(); ++v) {
    cam[v] = cam_from_car * mesh.vertices[v].cast<double>();
    image[v] = camera.Project(cam[v]);
  }
  const bool distorted =
      std::any_of(camera.intrinsics().dist.begin(), camera.intrinsics().dist.end(),
                  [](double d) { return d != 0.0; });
  const auto project = [&](const Eigen::Vector3d& p) {
    const Projection proj = camera.Project(p);
    result.in_model = result.in_model && proj.in_model;
    return proj.uv;
  };
  for (const Eigen::Vector3i& t : mesh.triangles) {
    // The triangle's corners in front of the near plane, and where its edges cross it.
    std::vector<Eigen::Vector3d> tri;
    std::vector<Eigen::Vector2d> uv;
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      if (cam[a].z() >= near) {
        tri.push_back(cam[a]);
        result.in_model = result.in_model && image[a].in_model;
        uv.push_back(image[a].uv);
      }
      if ((cam[a].z() >= near) != (cam[b].z() >= near)) {
        tri.push_back(cam[a] +
                      (cam[b] - cam[a]) * ((near - cam[a].z()) / (cam[b].z() - cam[a].z())));
        uv.push_back(project(tri.back()));
      }
    }
    if (tri.empty()) continue;
    Polygon poly;
    for (std::size_t k = 0; k < tri.size(); ++k) {
      const std::size_t next = (k + 1) % tri.size();
      const int n =
          distorted
              ? std::clamp(static_cast<int>(std::ceil((uv[k] - uv[next]).norm() / 2.0)), 1, 2000)
              : 1;
      poly.push_back(uv[k]);
      for (int s = 1; s < n; ++s)
        poly.push_back(project(tri[k] + (tri[next] - tri[k]) * (double(s) / n)));
    }
    poly = clip(
        poly, [](const Eigen::Vector2d& p) { return p.x() >= -0.5; }, at_x(-0.5));
    poly = clip(
        poly, [w](const Eigen::Vector2d& p) { return p.x() <= w; }, at_x(w));
    poly = clip(
        poly, [](const Eigen::Vector2d& p) { return p.y() >= -0.5; }, at_y(-0.5));
    poly = clip(
        poly, [h](const Eigen::Vector2d& p) { return p.y() <= h; }, at_y(h));
    for (const Eigen::Vector2d& p : poly) result.box.extend(p);
  }
  return result;
}

// Cars across the image border have the box of their triangles inside the image, within half a
// pixel: the parts are not convex (the halo's open arch, the cockpit rim, the wishbones), so a
// part's clipped convex hull would reach into empty space. Random poses crossing every border
// at 2-40 m, through the default lens, a strong barrel and a pinhole.
TEST(LabelerTest, BoxOfACarAcrossTheBorderIsThatOfItsTrianglesInsideTheImage) {
  World world(Ground(), Eav24().mesh);
  const Labeler labeler(Eav24());
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int across = 0;
  double worst = 0.0;
  for (const CameraIntrinsics& in :
       {DefaultIntrinsics(), Lens({-0.3, 0.09, 0.0, 0.0, 0.0}), Lens({0.0, 0.0, 0.0, 0.0, 0.0})}) {
    const Camera camera(in);
    // (Sampling the distorted edges costs far more than the pinhole's straight ones.)
    const bool pinhole = in.dist[0] == 0.0;
    for (int i = 0; i < (pinhole ? 60 : 12); ++i) {
      const double ahead = -1.0 + 41.0 * unit(rng);
      const double side = (0.45 + 0.4 * unit(rng)) * std::max(std::abs(ahead), 2.0);
      world.SetCars(std::vector<Eigen::Isometry3d>{
          CarPose(ahead, unit(rng) < 0.5 ? side : -side, 2.0 * M_PI * unit(rng))});
      const Eigen::Isometry3d world_from_cam = WorldFromCam(0.3 + 2.0 * unit(rng), 0.3 * unit(rng));
      const CarLabel car = labeler.Label(world, camera, world_from_cam).cars[0];
      const MeshBox reference =
          MeshBoxInImage(Eav24().mesh, camera, car.cam_from_car, LabelOptions{}.near_plane_m);
      if (!reference.in_model) continue;
      ASSERT_EQ(car.in_view, !reference.box.isEmpty()) << i;
      if (!car.in_view || car.truncation == 0.0) continue;
      ++across;
      const Eigen::Vector2d lo = reference.box.min(), hi = reference.box.max();
      const std::array<double, 4> expected = {lo.x(), lo.y(), hi.x(), hi.y()};
      for (int k = 0; k < 4; ++k) {
        worst = std::max(worst, std::abs(car.box2d[k] - expected[k]));
        EXPECT_NEAR(car.box2d[k], expected[k], 0.5) << "pose " << i << " side " << k;
      }
    }
  }
  EXPECT_GT(across, 40);
  RecordProperty("worst_px", std::to_string(worst));
}

TEST(LabelerTest, CarBehindTheCameraIsAllZeroAndFinite) {
  World world(Ground(), Eav24().mesh);
  world.SetCars(std::vector<Eigen::Isometry3d>{CarPose(-12.0, 1.0, 0.3)});
  const Labeler labeler(Eav24());
  const FrameLabels labels = labeler.Label(world, Camera(DefaultIntrinsics()), WorldFromCam(0.66));
  const CarLabel& car = labels.cars[0];
  EXPECT_FALSE(car.in_view);
  EXPECT_EQ(car.num_in_image, 0);
  for (const KeypointLabel& kp : car.keypoints) {
    EXPECT_EQ(kp.vis, kOutside);
    EXPECT_TRUE(std::isfinite(kp.uv.x()) && std::isfinite(kp.uv.y()));
  }
  const std::string json = FrameLabelsToJson(labels);
  EXPECT_EQ(json.find("nan"), std::string::npos);
}

TEST(LabelerTest, SurfaceToleranceSeparatesTheKeypointsOwnSurfaceFromAnOccluder) {
  // A box car side-on at 20 m; its front-left wheel keypoint sits on the face that looks at
  // the camera. A thin plate in front of that point hides it when it stands farther in front
  // than the tolerance (5 mm + 2e-4 * 20 m = 9 mm), not when it lies within it.
  const CarAsset asset = BoxCar(4.0f, 1.8f, 1.0f);
  const Labeler labeler(asset);
  const int k = static_cast<int>(Keypoint::kWheelFrontLeft);
  const Eigen::Isometry3d world_from_car = CarPose(20.0, 0.0, 90.0 * kDeg);
  const Eigen::Vector3d kp = world_from_car * asset.keypoints[k];  // on the face x = 20 - 0.9
  const Eigen::Vector3d eye(0.0, 0.0, 0.66);
  // A 1 mm plate across the camera ray, `gap` (measured along x) in front of the keypoint.
  auto label_with_plate = [&](double gap) {
    const Eigen::Vector3d dir = (kp - eye).normalized();
    const Eigen::Vector3f c = (kp - dir * (gap / dir.x())).cast<float>();
    TriangleMesh plate;
    AddBox(plate, {c.x() - 0.001f, c.y() - 0.05f, c.z() - 0.05f},
           {c.x(), c.y() + 0.05f, c.z() + 0.05f});
    World world(plate, asset.mesh);
    world.SetCars(std::vector<Eigen::Isometry3d>{world_from_car});
    return labeler.Label(world, Camera(DefaultIntrinsics()), WorldFromCam(0.66))
        .cars[0]
        .keypoints[k];
  };
  EXPECT_NEAR(labeler.SurfaceTolerance(20.0), 0.009, 1e-12);
  EXPECT_EQ(label_with_plate(0.030).vis, kOccluded);
  EXPECT_EQ(label_with_plate(0.030).occluder, Occluder::kTrack);
  EXPECT_EQ(label_with_plate(0.004).vis, kVisible);  // within the tolerance
  EXPECT_EQ(label_with_plate(5.0).vis, kOccluded);
}

LabelOptions FeatureModel() {
  LabelOptions options;
  options.visibility = VisibilityModel::kFeature;
  return options;
}

// The feature model on a box car side-on at 20 m: a 10 cm plate 30 mm in front of the front-left
// wheel keypoint hides the exact point but not its patch (the side face and the bottom within
// 0.45 m: the plate's shadow covers 3 % of it); a 1.2 m plate hides the whole patch.
TEST(LabelerTest, FeatureModelSeesAKeypointWhosePatchIsSeenAroundASmallOccluder) {
  const CarAsset asset = BoxCar(4.0f, 1.8f, 1.0f);
  const Labeler point(asset), feature(asset, FeatureModel());
  const int k = static_cast<int>(Keypoint::kWheelFrontLeft);
  const Eigen::Isometry3d world_from_car = CarPose(20.0, 0.0, 90.0 * kDeg);
  const Eigen::Vector3d kp = world_from_car * asset.keypoints[k];
  const Eigen::Vector3d eye(0.0, 0.0, 0.66);
  const auto label_with_plate = [&](const Labeler& labeler, float half_size) {
    const Eigen::Vector3d dir = (kp - eye).normalized();
    const Eigen::Vector3f c = (kp - dir * (0.03 / dir.x())).cast<float>();
    TriangleMesh plate;
    AddBox(plate, {c.x() - 0.001f, c.y() - half_size, c.z() - half_size},
           {c.x(), c.y() + half_size, c.z() + half_size});
    World world(plate, asset.mesh);
    world.SetCars(std::vector<Eigen::Isometry3d>{world_from_car});
    const FrameLabels labels =
        labeler.Label(world, Camera(DefaultIntrinsics()), WorldFromCam(0.66));
    EXPECT_EQ(labels.visibility, labeler.options().visibility);
    return labels.cars[0].keypoints[k];
  };
  EXPECT_EQ(label_with_plate(point, 0.05f).vis, kOccluded);
  EXPECT_EQ(label_with_plate(feature, 0.05f).vis, kVisible);
  EXPECT_EQ(label_with_plate(point, 0.6f).vis, kOccluded);
  const KeypointLabel hidden = label_with_plate(feature, 0.6f);
  EXPECT_EQ(hidden.vis, kOccluded);
  EXPECT_EQ(hidden.occluder, Occluder::kTrack);
}

// Straight behind (the most common view in racing) the point model sees 3 of the EAV24's
// keypoints at every range from 20 m: the rear wheels' hub faces are edge-on behind their own
// sidewalls. The feature model sees the rear tyres (4 or more), and still not the far front
// wheels of a car seen side-on, hidden behind its body.
TEST(LabelerTest, FeatureModelSeesTheRearWheelsFromStraightBehind) {
  World world(Ground(), Eav24().mesh);
  const Labeler point(Eav24()), feature(Eav24(), FeatureModel());
  const Camera camera(DefaultIntrinsics());
  for (double range : {20.0, 40.0, 80.0, 120.0}) {
    world.SetCars(std::vector<Eigen::Isometry3d>{CarPose(range, 0.0, 0.0)});
    const CarLabel p = point.Label(world, camera, WorldFromCam(0.66)).cars[0];
    const CarLabel f = feature.Label(world, camera, WorldFromCam(0.66)).cars[0];
    EXPECT_EQ(p.num_visible, 3) << range;
    EXPECT_GE(f.num_visible, 4) << range;
    for (Keypoint k : {Keypoint::kWheelRearLeft, Keypoint::kWheelRearRight}) {
      EXPECT_EQ(p.keypoints[static_cast<int>(k)].vis, kOccluded) << range;
      EXPECT_EQ(f.keypoints[static_cast<int>(k)].vis, kVisible) << range;
    }
  }
  // Side-on at 20 m, its left side to the camera: the right (far) wheels stay hidden.
  world.SetCars(std::vector<Eigen::Isometry3d>{CarPose(20.0, 0.0, 90.0 * kDeg)});
  const CarLabel side = feature.Label(world, camera, WorldFromCam(0.66)).cars[0];
  for (Keypoint k : {Keypoint::kWheelFrontRight, Keypoint::kWheelRearRight}) {
    EXPECT_EQ(side.keypoints[static_cast<int>(k)].vis, kOccluded) << kKeypointNames[int(k)];
  }
  for (Keypoint k : {Keypoint::kWheelFrontLeft, Keypoint::kWheelRearLeft}) {
    EXPECT_EQ(side.keypoints[static_cast<int>(k)].vis, kVisible) << kKeypointNames[int(k)];
  }
}

TEST(LabelsJsonTest, RoundTripsAtFullPrecision) {
  World world(Ground(), Eav24().mesh);
  world.SetCars(std::vector<Eigen::Isometry3d>{CarPose(17.3, 1.1, 0.7), CarPose(44.0, -3.0, 3.9)});
  const Labeler labeler(Eav24());
  FrameLabels labels = labeler.Label(world, Camera(DefaultIntrinsics()), WorldFromCam(0.66));
  labels.seed = 42;
  labels.frame = 7;
  labels.time_s = 0.35;
  labels.scene = "test";
  labels.cars[1].box2d_visible = std::array<double, 4>{1.5, 2.5, 30.25, 40.125};
  const FrameLabels back = FrameLabelsFromJson(FrameLabelsToJson(labels));
  ASSERT_EQ(back.cars.size(), 2u);
  EXPECT_EQ(back.seed, 42u);
  EXPECT_EQ(back.frame, 7);
  EXPECT_EQ(back.camera, labels.camera);
  for (std::size_t c = 0; c < 2; ++c) {
    EXPECT_TRUE(back.cars[c].cam_from_car.matrix() == labels.cars[c].cam_from_car.matrix());
    for (int k = 0; k < kNumKeypoints; ++k) {
      EXPECT_EQ(back.cars[c].keypoints[k].uv, labels.cars[c].keypoints[k].uv);  // bit-exact
      EXPECT_EQ(back.cars[c].keypoints[k].vis, labels.cars[c].keypoints[k].vis);
      EXPECT_EQ(back.cars[c].keypoints[k].occluder, labels.cars[c].keypoints[k].occluder);
    }
    EXPECT_EQ(back.cars[c].box2d, labels.cars[c].box2d);
    EXPECT_NEAR(back.cars[c].heading, labels.cars[c].heading, 1e-12);
  }
  EXPECT_EQ(back.cars[1].box2d_visible, labels.cars[1].box2d_visible);
  EXPECT_FALSE(back.cars[0].box2d_visible.has_value());
  EXPECT_THROW(FrameLabelsFromJson("{\"frame\": 1}"), std::invalid_argument);
}

}  // namespace
}  // namespace sparksim
