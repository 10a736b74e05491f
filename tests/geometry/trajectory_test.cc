// Poses over time: interpolation between samples with known answers, the held ends, a pose at
// rest returned bit for bit, and the sample spacing test the ray tracer relies on.
#include "sparksim/geometry/trajectory.h"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include <gtest/gtest.h>

namespace sparksim {
namespace {

Eigen::Isometry3d Pose(double x, double y, double yaw) {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  p.translation() = Eigen::Vector3d(x, y, 0.5);
  return p;
}

double Yaw(const Eigen::Isometry3d& p) { return std::atan2(p.linear()(1, 0), p.linear()(0, 0)); }

TEST(PoseTrajectoryTest, AtRestIsThePoseBitForBit) {
  const Eigen::Isometry3d pose = Pose(3.1, -2.7, 0.3);
  const PoseTrajectory still(pose);
  EXPECT_FALSE(still.moving());
  EXPECT_TRUE(still.uniform());
  for (double t : {-1.0, 0.0, 0.013, 5.0}) {
    EXPECT_EQ(still.At(t).matrix(), pose.matrix()) << t;
  }
}

TEST(PoseTrajectoryTest, InterpolatesTranslationLinearlyAndRotationBySlerp) {
  // 0.4 rad of yaw over 20 ms while moving 1 m along x and 0.2 m along y.
  const PoseTrajectory motion({0.0, 0.01, 0.02},
                              {Pose(0, 0, 0.0), Pose(0.5, 0.1, 0.2), Pose(1.0, 0.2, 0.4)});
  EXPECT_TRUE(motion.moving());
  const Eigen::Isometry3d quarter = motion.At(0.005);
  EXPECT_NEAR(quarter.translation().x(), 0.25, 1e-12);
  EXPECT_NEAR(quarter.translation().y(), 0.05, 1e-12);
  EXPECT_NEAR(quarter.translation().z(), 0.5, 1e-12);
  EXPECT_NEAR(Yaw(quarter), 0.1, 1e-12);  // slerp about one axis: the angle is linear
  EXPECT_NEAR(Yaw(motion.At(0.015)), 0.3, 1e-12);
  // At a sample: the sample.
  EXPECT_TRUE(motion.At(0.01).isApprox(Pose(0.5, 0.1, 0.2), 1e-12));
  // Outside the samples the ends are held.
  EXPECT_EQ(motion.At(-0.5).matrix(), Pose(0, 0, 0.0).matrix());
  EXPECT_EQ(motion.At(0.7).matrix(), Pose(1.0, 0.2, 0.4).matrix());
  // Rotations stay rotations.
  const Eigen::Matrix3d r = motion.At(0.0123).linear();
  EXPECT_NEAR((r * r.transpose() - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-12);
}

TEST(PoseTrajectoryTest, SlerpTakesTheShorterArc) {
  // From +170 deg to -170 deg is 20 degrees through 180, not 340 through 0.
  const double a = 170.0 * std::numbers::pi / 180.0;
  const PoseTrajectory motion({0.0, 1.0}, {Pose(0, 0, a), Pose(0, 0, -a)});
  EXPECT_NEAR(std::abs(Yaw(motion.At(0.5))), std::numbers::pi, 1e-9);
}

TEST(PoseTrajectoryTest, SpacingAndComposition) {
  EXPECT_TRUE(
      PoseTrajectory({0.0, 0.01, 0.02}, {Pose(0, 0, 0), Pose(1, 0, 0), Pose(2, 0, 0)}).uniform());
  EXPECT_FALSE(
      PoseTrajectory({0.0, 0.005, 0.02}, {Pose(0, 0, 0), Pose(1, 0, 0), Pose(2, 0, 0)}).uniform());
  // world_from_cam = world_from_ego * ego_from_cam at every sample.
  const PoseTrajectory ego({0.0, 1.0}, {Pose(0, 0, 0), Pose(10, 0, std::numbers::pi / 2)});
  const Eigen::Isometry3d ego_from_cam = Pose(2, 0, 0);
  const PoseTrajectory cam = ego * ego_from_cam;
  EXPECT_TRUE(cam.At(1.0).translation().isApprox(Eigen::Vector3d(10, 2, 1.0), 1e-12));
  EXPECT_TRUE(cam.At(0.0).translation().isApprox(Eigen::Vector3d(2, 0, 1.0), 1e-12));
}

TEST(PoseTrajectoryTest, RefusesBadSamples) {
  EXPECT_THROW(PoseTrajectory({}, {}), std::invalid_argument);
  EXPECT_THROW(PoseTrajectory({0.0, 0.0}, {Pose(0, 0, 0), Pose(1, 0, 0)}), std::invalid_argument);
  EXPECT_THROW(PoseTrajectory({0.0}, {Pose(0, 0, 0), Pose(1, 0, 0)}), std::invalid_argument);
  EXPECT_THROW(PoseTrajectory({0.0, NAN}, {Pose(0, 0, 0), Pose(1, 0, 0)}), std::invalid_argument);
}

// At's cached slerp constants give Eigen's Quaternion::slerp to rounding, on both arcs and for
// equal rotations, and a trajectory moved by operator* recomputes them.
TEST(PoseTrajectoryTest, AtIsEigensSlerp) {
  const Eigen::Isometry3d a = Pose(0.0, 0.0, 0.3);
  Eigen::Isometry3d b = Pose(1.0, 2.0, 0.3);
  b.linear() = (Eigen::AngleAxisd(2.9, Eigen::Vector3d(0.3, -0.5, 0.8).normalized()) *
                Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()))
                   .toRotationMatrix();
  const Eigen::Isometry3d c = b;  // equal rotations: the linear branch
  const PoseTrajectory trajectory({0.0, 0.01, 0.02}, {a, b, c});
  const Eigen::Isometry3d mount = Pose(0.5, -0.2, 1.1);
  const PoseTrajectory moved = trajectory * mount;
  for (const double t : {0.0013, 0.005, 0.0097, 0.0151}) {
    const std::size_t i = t < 0.01 ? 0 : 1;
    const double f = (t - 0.01 * i) / 0.01;
    const Eigen::Isometry3d& p = i == 0 ? a : b;
    const Eigen::Isometry3d& q = i == 0 ? b : c;
    for (const auto& [traj, right] :
         {std::pair{&trajectory, Eigen::Isometry3d::Identity()}, std::pair{&moved, mount}}) {
      const Eigen::Isometry3d pr = p * right, qr = q * right;
      const Eigen::Matrix3d expected = Eigen::Quaterniond(pr.linear())
                                           .slerp(f, Eigen::Quaterniond(qr.linear()))
                                           .normalized()
                                           .toRotationMatrix();
      EXPECT_TRUE(traj->At(t).linear().isApprox(expected, 1e-14)) << t;
      if (i == 0) {
        EXPECT_GT((traj->At(t).linear() - pr.linear()).norm(), 1e-3);  // it turns
      }
    }
  }
}

}  // namespace
}  // namespace sparksim
