// The Embree world: closest hits, instancing, normals and occlusion on hand-built scenes, single
// rays against packets.
#include "sparksim/render/world.h"

#include <array>
#include <cmath>
#include <limits>
#include <memory>
#include <random>
#include <stdexcept>
#include <utility>

#include <gtest/gtest.h>
#include <tbb/parallel_for.h>

#include "test_meshes.h"

namespace sparksim {
namespace {

using testing::AddBox;
using testing::AddGroundSquare;

TEST(WorldTest, HitsTheGroundAtTheClosedFormDistance) {
  TriangleMesh ground;
  AddGroundSquare(ground, 1000.0f);
  World world(ground, TriangleMesh{});
  const Eigen::Vector3f dir = Eigen::Vector3f(1.0f, 0.2f, -0.1f);
  const std::optional<RayHit> hit = world.Intersect({0, 0, 2}, dir, 0.0f, 1e9f);
  ASSERT_TRUE(hit.has_value());
  EXPECT_NEAR(hit->t, 20.0f, 1e-4f);  // z: 2 - 0.1 t = 0
  EXPECT_EQ(hit->car, -1);
  EXPECT_NEAR(hit->normal.z(), 1.0f, 1e-6f);  // wound counter-clockwise from above
  EXPECT_FALSE(world.Intersect({0, 0, 2}, dir, 0.0f, 19.9f).has_value());
  EXPECT_TRUE(world.Occluded({0, 0, 2}, dir, 0.0f, 20.1f));
  EXPECT_FALSE(world.Occluded({0, 0, 2}, dir, 0.0f, 19.9f));
}

TEST(WorldTest, CarsAreInstancesOfOneMesh) {
  TriangleMesh car;
  AddBox(car, {-1, -0.5f, 0}, {1, 0.5f, 1});
  World world(TriangleMesh{}, car);
  // Car 0 at x = 10, car 1 at x = 20 turned by 90 degrees (its length now along y).
  Eigen::Isometry3d a = Eigen::Isometry3d::Identity();
  a.translation() = Eigen::Vector3d(10, 0, 0);
  Eigen::Isometry3d b = Eigen::Isometry3d::Identity();
  b.translation() = Eigen::Vector3d(20, 0, 0);
  b.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const std::vector<Eigen::Isometry3d> cars = {a, b};
  world.SetCars(cars);
  EXPECT_EQ(world.num_cars(), 2);
  const std::optional<RayHit> first = world.Intersect({0, 0, 0.5f}, {1, 0, 0}, 0.0f, 1e9f);
  ASSERT_TRUE(first.has_value());
  EXPECT_EQ(first->car, 0);
  EXPECT_NEAR(first->t, 9.0f, 1e-5f);
  EXPECT_NEAR(first->normal.x(), -1.0f, 1e-6f);
  // Past car 0 (start behind it): car 1 is 1 m long along x after the rotation.
  const std::optional<RayHit> second = world.Intersect({15, 0, 0.5f}, {1, 0, 0}, 0.0f, 1e9f);
  ASSERT_TRUE(second.has_value());
  EXPECT_EQ(second->car, 1);
  EXPECT_NEAR(second->t, 4.5f, 1e-5f);
  // From the side, car 1 shows its rotated end face: normal in the world frame is -y.
  const std::optional<RayHit> side = world.Intersect({20, -10, 0.5f}, {0, 1, 0}, 0.0f, 1e9f);
  ASSERT_TRUE(side.has_value());
  EXPECT_EQ(side->car, 1);
  EXPECT_NEAR(side->t, 9.0f, 1e-5f);
  EXPECT_NEAR(side->normal.y(), -1.0f, 1e-5f);
  // Moving the cars changes only the instances.
  world.SetCars(std::vector<Eigen::Isometry3d>{b});
  const std::optional<RayHit> moved = world.Intersect({0, 0, 0.5f}, {1, 0, 0}, 0.0f, 1e9f);
  ASSERT_TRUE(moved.has_value());
  EXPECT_EQ(moved->car, 0);
  EXPECT_NEAR(moved->t, 19.5f, 1e-5f);
}

// Car counts that go up and down reuse the pooled instances: the cars hit are those of the
// last SetCars, numbered in its order, and no removed car lingers.
TEST(WorldTest, CarsComeAndGoBetweenFrames) {
  TriangleMesh car;
  AddBox(car, {-1, -0.5f, 0}, {1, 0.5f, 1});
  World world(TriangleMesh{}, car);
  const auto at = [](double x) {
    Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
    p.translation() = Eigen::Vector3d(x, 0, 0);
    return p;
  };
  const auto first_hit = [&](float from_x) {
    const std::optional<RayHit> hit = world.Intersect({from_x, 0, 0.5f}, {1, 0, 0}, 0.0f, 1e9f);
    return hit ? std::optional<std::pair<int, float>>({hit->car, hit->t}) : std::nullopt;
  };
  world.SetCars(std::vector<Eigen::Isometry3d>{at(10), at(20), at(30)});
  EXPECT_EQ(first_hit(25)->first, 2);
  world.SetCars(std::vector<Eigen::Isometry3d>{at(40)});
  EXPECT_EQ(world.num_cars(), 1);
  EXPECT_EQ(first_hit(0)->first, 0);
  EXPECT_NEAR(first_hit(0)->second, 39.0f, 1e-5f);  // cars 1 and 2 are gone
  world.SetCars(std::vector<Eigen::Isometry3d>{});
  EXPECT_FALSE(first_hit(0).has_value());
  world.SetCars(std::vector<Eigen::Isometry3d>{at(50), at(5)});
  EXPECT_EQ(first_hit(0)->first, 1);
  EXPECT_NEAR(first_hit(0)->second, 4.0f, 1e-5f);
  EXPECT_EQ(first_hit(10)->first, 0);
}

// Worlds sharing one set of meshes (one per thread) place their cars independently.
TEST(WorldTest, SharedGeometryWorldsHaveTheirOwnCars) {
  TriangleMesh ground, car;
  AddGroundSquare(ground, 1000.0f);
  AddBox(car, {-1, -0.5f, 0}, {1, 0.5f, 1});
  auto base = std::make_unique<World>(ground, car);
  World a(*base, World::ShareGeometry{});
  World b(*base, World::ShareGeometry{});
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.translation() = Eigen::Vector3d(10, 0, 0);
  a.SetCars(std::vector<Eigen::Isometry3d>{p});
  base.reset();  // the shared meshes live on with the worlds that use them
  EXPECT_EQ(a.geometry_bytes(), b.geometry_bytes());
  const std::optional<RayHit> in_a = a.Intersect({0, 0, 0.5f}, {1, 0, 0}, 0.0f, 1e9f);
  ASSERT_TRUE(in_a.has_value());
  EXPECT_EQ(in_a->car, 0);
  EXPECT_NEAR(in_a->t, 9.0f, 1e-5f);
  EXPECT_FALSE(b.Intersect({0, 0, 0.5f}, {1, 0, 0}, 0.0f, 1e9f).has_value());
  const std::optional<RayHit> ground_in_b = b.Intersect({0, 0, 2}, {1, 0, -0.1f}, 0.0f, 1e9f);
  ASSERT_TRUE(ground_in_b.has_value());
  EXPECT_EQ(ground_in_b->car, -1);
  EXPECT_NEAR(ground_in_b->t, 20.0f, 1e-4f);
}

// A world of a 500 m ground square and cars the size of the EAV24's box, 2 cm above the ground
// (a bottom face on the ground would tie with it).
std::unique_ptr<World> BoxCarsOnGround() {
  TriangleMesh ground;
  AddGroundSquare(ground, 500.0f);
  TriangleMesh car;
  AddBox(car, {-2.6f, -0.95f, 0.02f}, {2.6f, 0.95f, 0.96f});
  return std::make_unique<World>(ground, car);
}

TEST(WorldTest, PacketsAgreeWithSingleRays) {
  const std::unique_ptr<World> owned = BoxCarsOnGround();
  World& world = *owned;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Eigen::Vector3d(30, 1, 0);
  world.SetCars(std::vector<Eigen::Isometry3d>{pose});
  RayPacket16 rays;
  for (int i = 0; i < 16; ++i) {
    rays.ox[i] = 0;
    rays.oy[i] = 0;
    rays.oz[i] = 0.66f;
    rays.dx[i] = 1;
    rays.dy[i] = -0.1f + 0.02f * i;
    rays.dz[i] = -0.02f + 0.002f * i;
    rays.tnear[i] = 0;
    rays.tfar[i] = 1e9f;
    rays.valid[i] = i == 5 ? 0 : -1;
  }
  HitPacket16 hits;
  world.Intersect16(rays, hits);
  bool occluded[16];
  world.Occluded16(rays, occluded);
  int car_hits = 0;
  for (int i = 0; i < 16; ++i) {
    const std::optional<RayHit> single = world.Intersect(
        {rays.ox[i], rays.oy[i], rays.oz[i]}, {rays.dx[i], rays.dy[i], rays.dz[i]}, 0, 1e9f);
    if (i == 5) {
      EXPECT_EQ(hits.car[i], kNoHit);
      EXPECT_FALSE(occluded[i]);
      continue;
    }
    ASSERT_EQ(single.has_value(), hits.car[i] != kNoHit) << i;
    EXPECT_EQ(occluded[i], single.has_value()) << i;
    if (!single) continue;
    EXPECT_EQ(single->car, hits.car[i]);
    EXPECT_FLOAT_EQ(single->t, hits.t[i]);
    EXPECT_EQ(single->primitive, hits.primitive[i]);
    car_hits += single->car == 0;
  }
  EXPECT_GE(car_hits, 3);
}

// Single rays trace each object in its own frame (no top-level BVH); packets go through the
// top-level BVH, built on the first packet after SetCars, also when many threads trace at once.
// Both see the same scene: over random rays through four turned cars on the ground (apart:
// overlapping cars would tie), the same object, triangle and distance; and after the cars move,
// the packets see the new places.
TEST(WorldTest, SingleRaysAndPacketsSeeTheSameCarsFromEveryThread) {
  const std::unique_ptr<World> owned = BoxCarsOnGround();
  World& world = *owned;
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const auto place = [&](bool in_line) {
    std::vector<Eigen::Isometry3d> cars;
    for (int i = 0; i < 4; ++i) {
      Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
      // 10 m apart along x, so that no two cars overlap.
      p.translation() = Eigen::Vector3d(10.0 * (i + 1) - 2.0 + 4.0 * unit(rng),
                                        in_line ? 0.0 : -8.0 + 16.0 * unit(rng), 0.0);
      p.linear() =
          Eigen::AngleAxisd(2.0 * M_PI * unit(rng), Eigen::Vector3d::UnitZ()).toRotationMatrix();
      cars.push_back(p);
    }
    world.SetCars(cars);
  };
  constexpr int kPackets = 256;
  std::vector<RayPacket16> packets(kPackets);
  // Three kinds of rays: forward from behind the first car (the cars in the order of their
  // indices), backward from beyond the last (in the reverse order: the nearest car must win
  // over the one listed first), and from among the cars, with and without a far end (origins
  // inside a car's bounding sphere; tnear above zero).
  for (int k = 0; k < kPackets; ++k) {
    RayPacket16& rays = packets[k];
    const int kind = k % 3;
    for (int i = 0; i < 16; ++i) {
      const double x0 = kind == 0 ? -2.0 : kind == 1 ? 52.0 : 8.0 + 36.0 * unit(rng);
      const double y_spread = kind == 2 ? 10.0 : 2.0;
      rays.ox[i] = static_cast<float>(x0 + 4.0 * (unit(rng) - 0.5));
      rays.oy[i] = static_cast<float>(y_spread * (2.0 * unit(rng) - 1.0));
      rays.oz[i] = static_cast<float>(0.3 + 1.5 * unit(rng));
      const double forward = kind == 0 ? 1.0 : kind == 1 ? -1.0 : 2.0 * unit(rng) - 1.0;
      const Eigen::Vector3f d =
          Eigen::Vector3f(static_cast<float>(forward), static_cast<float>(unit(rng) - 0.5),
                          static_cast<float>(-0.1 * unit(rng)))
              .normalized();
      rays.dx[i] = d.x();
      rays.dy[i] = d.y();
      rays.dz[i] = d.z();
      rays.tnear[i] = kind == 2 ? static_cast<float>(0.5 * unit(rng)) : 0.0f;
      rays.tfar[i] = kind == 2 && i % 2 ? std::numeric_limits<float>::infinity()
                                        : static_cast<float>(10.0 + 60.0 * unit(rng));
      rays.valid[i] = -1;
    }
  }
  for (int round = 0; round < 3; ++round) {
    place(round == 0);  // first in a line along x: rays pass through several cars
    std::vector<HitPacket16> hits(kPackets);
    std::vector<std::array<bool, 16>> occluded(kPackets);
    tbb::parallel_for(0, kPackets, [&](int k) {
      world.Intersect16(packets[k], hits[k]);
      world.Occluded16(packets[k], occluded[k].data());
    });
    int car_hits = 0, ground_hits = 0, last_car_from_behind = 0;
    for (int k = 0; k < kPackets; ++k) {
      const RayPacket16& rays = packets[k];
      for (int i = 0; i < 16; ++i) {
        const Eigen::Vector3f o(rays.ox[i], rays.oy[i], rays.oz[i]);
        const Eigen::Vector3f d(rays.dx[i], rays.dy[i], rays.dz[i]);
        const std::optional<RayHit> single = world.Intersect(o, d, rays.tnear[i], rays.tfar[i]);
        ASSERT_EQ(single.has_value(), hits[k].car[i] != kNoHit) << round << " " << k << " " << i;
        ASSERT_EQ(world.Occluded(o, d, rays.tnear[i], rays.tfar[i]), occluded[k][i]);
        ASSERT_EQ(occluded[k][i], single.has_value());
        if (!single) continue;
        ASSERT_EQ(single->car, hits[k].car[i]) << round << " " << k << " " << i;
        ASSERT_EQ(single->primitive, hits[k].primitive[i]);
        // The ray in the car's frame: float rounding of coordinates of tens of metres.
        ASSERT_NEAR(single->t, hits[k].t[i], 1e-5f * single->t + 2e-5f);
        ASSERT_NEAR(
            single->normal.dot(Eigen::Vector3f(hits[k].nx[i], hits[k].ny[i], hits[k].nz[i])), 1.0f,
            1e-5f);
        (single->car >= 0 ? car_hits : ground_hits)++;
        last_car_from_behind += k % 3 == 1 && single->car == 3;
      }
    }
    EXPECT_GT(car_hits, 200) << round;
    EXPECT_GT(ground_hits, 200) << round;
    if (round == 0) {
      EXPECT_GT(last_car_from_behind, 100);
    }
  }
}

// 16 rays from (0, 0, 0.5) along +x, lane i at times[i].
RayPacket16 RaysAlongX(const std::array<float, 16>& times) {
  RayPacket16 p;
  for (int i = 0; i < 16; ++i) {
    p.ox[i] = 0.0f, p.oy[i] = 0.0f, p.oz[i] = 0.5f;
    p.dx[i] = 1.0f, p.dy[i] = 0.0f, p.dz[i] = 0.0f;
    p.tnear[i] = 0.0f;
    p.tfar[i] = 1e9f;
    p.valid[i] = -1;
    p.time[i] = times[i];
  }
  return p;
}

// A car moving along x at 20 m/s and turning at 2 rad/s over a 20 ms window, sampled as the
// frame pipeline samples it.
PoseTrajectory MovingCar(double x0) {
  std::vector<double> times;
  std::vector<Eigen::Isometry3d> poses;
  for (int i = 0; i < 9; ++i) {
    const double t = -0.01 + 0.02 * i / 8.0;
    Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
    p.linear() = Eigen::AngleAxisd(2.0 * t, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    p.translation() = Eigen::Vector3d(x0 + 20.0 * t, 0, 0);
    times.push_back(t);
    poses.push_back(p);
  }
  return PoseTrajectory(times, poses);
}

// Rays carry a time: a ray meets a moving car where the car is at the ray's time, by single
// rays (the exact pose) and by packets (Embree's motion blur) alike; a car at rest is where it
// is at every time.
TEST(WorldTest, RaysMeetMovingCarsWhereTheyAreAtTheRaysTime) {
  TriangleMesh car;
  AddBox(car, {-1, -0.5f, 0}, {1, 0.5f, 1});
  World world(TriangleMesh{}, car);
  const std::vector<PoseTrajectory> cars = {MovingCar(10.0), PoseTrajectory(MovingCar(30.0).At(0))};
  world.SetCars(cars);
  EXPECT_TRUE(world.WorldFromCar(0, 0.01).isApprox(cars[0].At(0.01), 1e-15));
  EXPECT_EQ(world.world_from_car(0).matrix(), cars[0].At(0.0).matrix());
  for (double t : {-0.01, -0.004, 0.0, 0.0025, 0.01}) {
    const float time = static_cast<float>(t);
    // Along y = 0 through the centre of the box turned by 2t about its vertical axis: the rear
    // face x_car = -1 meets the ray at x0 + 20 t - 1 / cos(2t).
    const double rear = 10.0 + 20.0 * t - 1.0 / std::cos(2.0 * t);
    const std::optional<RayHit> hit = world.Intersect({0, 0, 0.5f}, {1, 0, 0}, 0.0f, 1e9f, time);
    ASSERT_TRUE(hit.has_value()) << t;
    EXPECT_EQ(hit->car, 0);
    EXPECT_NEAR(hit->t, rear, 2e-5) << t;
    // The same ray as a packet lane, beside lanes at other times.
    std::array<float, 16> times;
    for (int i = 0; i < 16; ++i) times[i] = static_cast<float>(-0.01 + 0.02 * i / 15.0);
    times[5] = time;
    const RayPacket16 p = RaysAlongX(times);
    HitPacket16 hits;
    world.Intersect16(p, hits);
    EXPECT_EQ(hits.car[5], 0);
    EXPECT_NEAR(hits.t[5], rear, 1e-4) << t;
    bool occluded[16];
    world.Occluded16(p, occluded);
    EXPECT_TRUE(occluded[5]);
    // The car at rest beyond it: the same at every time.
    const std::optional<RayHit> far = world.Intersect({25, 0, 0.5f}, {1, 0, 0}, 0.0f, 1e9f, time);
    ASSERT_TRUE(far.has_value());
    EXPECT_EQ(far->car, 1);
    EXPECT_NEAR(far->t, 4.0, 2e-5);
  }
  // The car spans x in [8.8, 10.8] at the start of the window and [9.2, 11.2] at its end: a
  // ray down through x = 11 misses it at the start and meets its roof at the end.
  const Eigen::Vector3f above(11.0f, 0.0f, 5.0f), down(0.0f, 0.0f, -1.0f);
  EXPECT_FALSE(world.Intersect(above, down, 0.0f, 1e9f, -0.01f));
  const std::optional<RayHit> roof = world.Intersect(above, down, 0.0f, 1e9f, 0.01f);
  ASSERT_TRUE(roof.has_value());
  EXPECT_NEAR(roof->t, 4.0f, 1e-5f);
  EXPECT_FALSE(world.Occluded(above, down, 0.0f, 1e9f, -0.01f));
  EXPECT_TRUE(world.Occluded(above, down, 0.0f, 1e9f, 0.01f));
  EXPECT_TRUE(world.HitsCarAlone(0, above, down, 0.0f, 1e9f, 0.01f));
  EXPECT_FALSE(world.HitsCarAlone(0, above, down, 0.0f, 1e9f, -0.01f));
}

TEST(WorldTest, MovingCarsMustShareEquallySpacedSamples) {
  TriangleMesh car;
  AddBox(car, {-1, -0.5f, 0}, {1, 0.5f, 1});
  World world(TriangleMesh{}, car);
  const PoseTrajectory uneven({0.0, 0.001, 0.02},
                              {Eigen::Isometry3d::Identity(), Eigen::Isometry3d::Identity(),
                               Eigen::Isometry3d::Identity()});
  EXPECT_THROW(world.SetCars(std::vector<PoseTrajectory>{uneven}), std::invalid_argument);
  const PoseTrajectory other({0.0, 0.02},
                             {Eigen::Isometry3d::Identity(), Eigen::Isometry3d::Identity()});
  EXPECT_THROW(world.SetCars(std::vector<PoseTrajectory>{MovingCar(0), other}),
               std::invalid_argument);
  // Back to rest after moving: packets at any time see the pose at rest.
  world.SetCars(std::vector<PoseTrajectory>{MovingCar(10)});
  Eigen::Isometry3d rest = Eigen::Isometry3d::Identity();
  rest.translation() = Eigen::Vector3d(10, 0, 0);
  world.SetCars(std::vector<Eigen::Isometry3d>{rest});
  std::array<float, 16> times;
  for (int i = 0; i < 16; ++i) times[i] = 0.001f * i;
  const RayPacket16 p = RaysAlongX(times);
  HitPacket16 hits;
  world.Intersect16(p, hits);
  for (int i = 0; i < 16; ++i) EXPECT_NEAR(hits.t[i], 9.0f, 1e-5f) << i;
}

// A car's wheel turns as the car rolls: a single spoke beside a box body, the car driving along
// x at 10 m/s with a 0.3 m wheel (33.3 rad/s). Rays meet the spoke where the turn of the ray's
// time puts it, by single rays and packets alike, with the wheel's normals and the car mesh's
// triangle numbers; at rest the wheel does not turn.
TEST(WorldTest, WheelsTurnAsTheCarRolls) {
  TriangleMesh car;
  const Eigen::Vector3d hub(0.5, 0.95, 0.3);
  AddBox(car, {0.48f, 0.9f, 0.3f}, {0.52f, 1.0f, 0.6f});  // the spoke, up: triangles 0-11
  AddBox(car, {-1, -0.5f, 0}, {1, 0.5f, 1});              // the body: triangles 12-23
  Wheel wheel;
  wheel.name = "w";
  for (std::uint32_t t = 0; t < 12; ++t) wheel.triangles.push_back(t);
  wheel.hub = hub;
  wheel.radius = 0.3;
  World world(TriangleMesh{}, car, {}, std::vector<Wheel>{wheel});
  EXPECT_EQ(world.num_wheels(), 1);
  const double v = 10.0;
  std::vector<double> times;
  std::vector<Eigen::Isometry3d> poses;
  for (int k = 0; k < 9; ++k) {
    times.push_back(-0.01 + 0.04 * k / 8.0);
    poses.push_back(Eigen::Isometry3d(Eigen::Translation3d(v * times.back(), 0.0, 0.0)));
  }
  world.SetCars(std::vector<PoseTrajectory>{PoseTrajectory(times, poses)});
  // Point s along the spoke and `across` its width (+x when upright) at turn theta, in the world
  // at time t.
  const auto on_spoke = [&](double t, double theta, double s, double across) -> Eigen::Vector3d {
    const Eigen::Vector3d radial(std::sin(theta), 0.0, std::cos(theta));
    const Eigen::Vector3d side(std::cos(theta), 0.0, -std::sin(theta));
    return Eigen::Vector3d(v * t, 0.0, 0.0) + hub + s * radial + across * side;
  };
  RayPacket16 packet{};  // the lanes not added stay inactive (valid 0)
  int lanes = 0;
  const auto add_lane = [&](const Eigen::Vector3f& o, const Eigen::Vector3f& d, float time) {
    if (lanes == 16) throw std::logic_error("the test has more rays than a packet");
    packet.ox[lanes] = o.x(), packet.oy[lanes] = o.y(), packet.oz[lanes] = o.z();
    packet.dx[lanes] = d.x(), packet.dy[lanes] = d.y(), packet.dz[lanes] = d.z();
    packet.tnear[lanes] = 0.0f, packet.tfar[lanes] = 1e9f, packet.valid[lanes] = -1;
    packet.time[lanes] = time;
    return lanes++;
  };
  struct Expect {
    int lane;
    bool spoke;
    float t;
    Eigen::Vector3f normal;
  };
  std::vector<Expect> expects;
  for (double t : {-0.01, 0.0, 0.009, 0.015, 0.0291}) {  // 3 lanes each
    SCOPED_TRACE(t);
    const double theta = v * t / wheel.radius;
    EXPECT_TRUE(world.WorldFromWheel(0, 0, t).isApprox(
        Eigen::Translation3d(v * t, 0.0, 0.0) * Eigen::Translation3d(hub) *
            Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitY()),
        1e-9));
    const float time = static_cast<float>(t);
    // From the side (-y) at the spoke's middle: its outer face at y = 1, 4 m away.
    const Eigen::Vector3f down_y(0.0f, -1.0f, 0.0f);
    const Eigen::Vector3d aim = on_spoke(t, theta, 0.15, 0.0);
    const Eigen::Vector3f side_origin(aim.x(), 5.0f, aim.z());
    const std::optional<RayHit> hit = world.Intersect(side_origin, down_y, 0.0f, 1e9f, time);
    ASSERT_TRUE(hit.has_value());
    EXPECT_EQ(hit->car, 0);
    EXPECT_LT(hit->primitive, 12u);
    EXPECT_NEAR(hit->t, 4.0f, 1e-5f);
    EXPECT_TRUE(world.HitsCarAlone(0, side_origin, down_y, 0.0f, 1e9f, time));
    expects.push_back({add_lane(side_origin, down_y, time), true, 4.0f, {0, 1, 0}});
    // Where the spoke stood a quarter turn ago: past it onto the body's side (y = 0.5).
    const Eigen::Vector3d before = on_spoke(t, theta - 0.5, 0.15, 0.0);
    const Eigen::Vector3f past(before.x(), 5.0f, before.z());
    const std::optional<RayHit> body = world.Intersect(past, down_y, 0.0f, 1e9f, time);
    ASSERT_TRUE(body.has_value());
    EXPECT_GE(body->primitive, 12u);
    EXPECT_NEAR(body->t, 4.5f, 1e-5f);
    expects.push_back({add_lane(past, down_y, time), false, 4.5f, {0, 1, 0}});
    // Along -x onto the spoke's leading face: its normal turned with the wheel.
    const Eigen::Vector3d face = on_spoke(t, theta, 0.2, 0.02);
    const Eigen::Vector3f along(-1.0f, 0.0f, 0.0f);
    const Eigen::Vector3f front(face.x() + 3.0f, face.y(), face.z());
    const std::optional<RayHit> lead = world.Intersect(front, along, 0.0f, 1e9f, time);
    ASSERT_TRUE(lead.has_value());
    EXPECT_LT(lead->primitive, 12u);
    const Eigen::Vector3f normal(std::cos(theta), 0.0f, -std::sin(theta));
    EXPECT_LT((lead->normal - normal).norm(), 1e-5f);
    EXPECT_NEAR(lead->t, 3.0f, 2e-5f);
    expects.push_back({add_lane(front, along, time), true, 3.0f, normal});
  }
  for (int i = lanes; i < 16; ++i) packet.valid[i] = 0;
  HitPacket16 hits;
  world.Intersect16(packet, hits);
  bool occluded[16];
  world.Occluded16(packet, occluded);
  for (const Expect& e : expects) {
    SCOPED_TRACE(e.lane);
    EXPECT_EQ(hits.car[e.lane], 0);
    EXPECT_EQ(hits.primitive[e.lane] < 12u, e.spoke);
    EXPECT_NEAR(hits.t[e.lane], e.t, 1e-4f);
    EXPECT_LT(
        (Eigen::Vector3f(hits.nx[e.lane], hits.ny[e.lane], hits.nz[e.lane]) - e.normal).norm(),
        1e-4f);
    EXPECT_TRUE(occluded[e.lane]);
  }
  // At rest the spoke stands up at every time, the triangles numbered as in the mesh.
  world.SetCars(std::vector<Eigen::Isometry3d>{Eigen::Isometry3d::Identity()});
  for (float time : {-0.01f, 0.015f}) {
    const Eigen::Vector3d up = on_spoke(0.0, 0.0, 0.15, 0.0);
    const std::optional<RayHit> hit =
        world.Intersect(Eigen::Vector3f(up.x(), 5.0f, up.z()), {0, -1, 0}, 0.0f, 1e9f, time);
    ASSERT_TRUE(hit.has_value());
    EXPECT_LT(hit->primitive, 12u);
    EXPECT_TRUE(world.WorldFromWheel(0, 0, time)
                    .isApprox(Eigen::Isometry3d(Eigen::Translation3d(hub)), 1e-15));
  }
}

}  // namespace
}  // namespace sparksim
