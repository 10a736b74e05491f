// The car's wheels: found by part names, and turned as the car rolls.
#include "sparksim/asset/wheels.h"

#include <cmath>
#include <numbers>
#include <string>

#include <gtest/gtest.h>

#include "sparksim/geometry/keypoints.h"
#include "test_meshes.h"

namespace sparksim {
namespace {

const CarAsset& Eav24() {
  static const CarAsset car =
      LoadCarAsset(std::string(SPARKSIM_SOURCE_DIR) + "/assets/eav24/eav24.glb");
  return car;
}

// The EAV24's four wheels: tyre, rim, spokes and hub nut each; the hub on the axle of the wheel's
// keypoint (the hub's outer face), the radius the tyre's (0.31 m, 620 mm tyres all round).
TEST(WheelsTest, FindsTheEav24sFourWheels) {
  const CarAsset& car = Eav24();
  const std::vector<Wheel> wheels = FindWheels(car);
  ASSERT_EQ(wheels.size(), 4u);
  const char* names[] = {"front_left", "front_right", "rear_left", "rear_right"};
  for (std::size_t w = 0; w < 4; ++w) {
    SCOPED_TRACE(names[w]);
    EXPECT_EQ(wheels[w].name, names[w]);
    const Eigen::Vector3d& keypoint =
        car.keypoints[static_cast<std::size_t>(*KeypointIndex(std::string("wheel_") + names[w]))];
    EXPECT_NEAR(wheels[w].hub.x(), keypoint.x(), 1e-3);
    EXPECT_NEAR(wheels[w].hub.z(), keypoint.z(), 1e-3);
    EXPECT_NEAR(wheels[w].radius, keypoint.z(), 1e-3);  // the hub stands at its radius
    // The keypoint is on the outer face, the hub on the mid-plane: inboard of it.
    EXPECT_LT(std::abs(wheels[w].hub.y()), std::abs(keypoint.y()));
    // Every triangle of the wheel's parts and of no other.
    std::size_t expected = 0;
    for (const MeshPart& part : car.parts) {
      const std::string suffix = std::string("_") + names[w];
      if (part.name.size() > suffix.size() &&
          part.name.compare(part.name.size() - suffix.size(), suffix.size(), suffix) == 0 &&
          part.name.rfind("suspension_", 0) != 0) {
        expected += part.num_triangles;
      }
    }
    EXPECT_EQ(wheels[w].triangles.size(), expected);
  }
  EXPECT_NEAR(wheels[0].radius, 0.31, 1e-3);
  EXPECT_NEAR(wheels[3].radius, 0.31, 1e-3);
}

TEST(WheelsTest, PartsThatAreNotRoundOrOffTheGroundAreNoWheels) {
  CarAsset car;
  testing::AddBox(car.mesh, {-0.3f, 0.5f, 0.0f}, {0.3f, 0.7f, 0.6f});    // round enough (square)
  testing::AddBox(car.mesh, {-0.3f, -0.7f, 0.0f}, {0.3f, -0.5f, 1.2f});  // too tall
  testing::AddBox(car.mesh, {1.0f, -0.7f, 0.2f}, {1.6f, -0.5f, 0.8f});   // floating
  car.parts = {{"tyre_a", 0, 0, 12}, {"rim_b", 0, 12, 12}, {"wheel_c", 0, 24, 12}};
  const std::vector<Wheel> wheels = FindWheels(car);
  ASSERT_EQ(wheels.size(), 1u);
  EXPECT_EQ(wheels[0].name, "a");
  EXPECT_TRUE(wheels[0].hub.isApprox(Eigen::Vector3d(0.0, 0.6, 0.3), 1e-6));
  EXPECT_NEAR(wheels[0].radius, 0.3, 1e-6);
}

// A car driving forward at v along x, from -10 ms to 30 ms: the wheel has turned by v t / r about
// +y at time t (the top forward), its hub rides on the car, and the samples are fine enough.
TEST(WheelsTest, WheelTurnsByTheDistanceRolledOverItsRadius) {
  Wheel wheel;
  wheel.hub = Eigen::Vector3d(1.7, 0.8, 0.31);
  wheel.radius = 0.31;
  const double v = 70.0, yaw = 0.3;
  std::vector<double> times;
  std::vector<Eigen::Isometry3d> poses;
  for (int k = 0; k < 9; ++k) {
    const double t = -0.01 + 0.04 * k / 8.0;
    Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
    pose.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    pose.translation() = Eigen::Vector3d(5.0, 2.0, 0.0) + v * t * pose.linear().col(0);
    times.push_back(t);
    poses.push_back(pose);
  }
  const PoseTrajectory car(times, poses);
  const PoseTrajectory wheel_motion = WorldFromWheel(car, wheel, 0.5);
  // 70 m/s over 5 ms steps is 1.13 rad a step: split in three.
  EXPECT_EQ(wheel_motion.times().size(), 25u);
  EXPECT_TRUE(wheel_motion.uniform());
  EXPECT_DOUBLE_EQ(wheel_motion.times().front(), -0.01);
  EXPECT_DOUBLE_EQ(wheel_motion.times().back(), 0.03);
  for (double t : {-0.01, -0.0031, 0.0, 0.004, 0.0177, 0.03}) {
    SCOPED_TRACE(t);
    const Eigen::Isometry3d world_from_wheel = wheel_motion.At(t);
    const Eigen::Isometry3d car_from_wheel = car.At(t).inverse() * world_from_wheel;
    EXPECT_LT((car_from_wheel.translation() - wheel.hub).norm(), 1e-9);
    const double turn = v * t / wheel.radius;
    EXPECT_TRUE(car_from_wheel.linear().isApprox(
        Eigen::AngleAxisd(turn, Eigen::Vector3d::UnitY()).toRotationMatrix(), 1e-9));
    // The wheel's point at the bottom at time t stands still on the ground at that instant: its
    // velocity, by a central difference, is the car's minus the wheel's turn.
    const double h = 1e-6;
    const Eigen::Vector3d contact = Eigen::AngleAxisd(-turn, Eigen::Vector3d::UnitY()) *
                                    Eigen::Vector3d(0.0, 0.0, -wheel.radius);
    EXPECT_NEAR((world_from_wheel * contact).z(), 0.0, 1e-9);
    const Eigen::Vector3d velocity =
        (wheel_motion.At(t + h) * contact - wheel_motion.At(t - h) * contact) / (2.0 * h);
    if (t > -0.01 && t < 0.03) EXPECT_LT(velocity.norm(), 1e-3 * v);
  }
  // At rest: one pose, the hub not turned.
  const PoseTrajectory still = WorldFromWheel(PoseTrajectory(poses[2]), wheel);
  EXPECT_FALSE(still.moving());
  EXPECT_TRUE(still.At(0.0).isApprox(poses[2] * Eigen::Translation3d(wheel.hub), 1e-15));
}

}  // namespace
}  // namespace sparksim
