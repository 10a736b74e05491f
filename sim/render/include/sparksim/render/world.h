// The ray-tracing world: the static scene (track, barriers, props) built once, and one car
// mesh (one BVH) instanced per car; only the instance transforms change per frame.
//
// Time. Each car has a pose over the frame's time window (a PoseTrajectory), and every ray
// carries a time (seconds relative to the frame's timestamp): a ray meets each car where the
// car is at the ray's time. Cars at rest (one pose) are where they are at every time, and rays
// against them trace exactly as without time. Moving cars are traced with Embree's motion
// blur (their sampled poses as time steps, interpolated like PoseTrajectory::At: linear
// translation, slerp rotation) by packets, and at the exact PoseTrajectory::At pose by single
// rays; the two agree to float precision.
//
// Wheels. A world may be given the car's wheels (sparksim/asset/wheels.h). A moving car is then
// traced as its body plus one instance per wheel, each wheel turning about its axle as the car
// rolls (WorldFromWheel: its own, finer time steps over the same window), so that rims and
// spokes turn and blur with the car's speed. A car at rest is the whole mesh, as without wheels.
// Hits report the car and the triangle's index in the whole car mesh either way.
//
// Every Embree call of the project lives in world.cc, behind this interface: no Embree type
// appears in a header. Embree device errors become std::runtime_error.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "sparksim/asset/asset.h"
#include "sparksim/asset/wheels.h"
#include "sparksim/geometry/trajectory.h"

namespace sparksim {

struct WorldOptions {
  // Worker threads Embree may use to build BVHs (0: as many as the machine has). Traversal
  // runs on the caller's threads.
  int build_threads = 0;

  void Check() const;
};

struct RayHit {
  float t = 0.0f;               // ray parameter at the hit (distance for a unit direction)
  int car = -1;                 // index into the last SetCars() list; -1: the static scene
  std::uint32_t primitive = 0;  // triangle index in its mesh (static or car)
  Eigen::Vector3f normal = Eigen::Vector3f::Zero();  // unit geometric normal, world frame,
                                                     // on the side the triangle winds CCW
  float u = 0.0f;  // barycentric coordinates of the hit (vertex 1 and 2 weights)
  float v = 0.0f;
};

// Sixteen rays traced together (SIMD traversal). Inactive lanes have valid == 0.
struct RayPacket16 {
  alignas(64) float ox[16];
  alignas(64) float oy[16];
  alignas(64) float oz[16];
  alignas(64) float dx[16];
  alignas(64) float dy[16];
  alignas(64) float dz[16];
  alignas(64) float tnear[16];
  alignas(64) float tfar[16];
  alignas(64) int valid[16];        // -1 active, 0 inactive (Embree's convention)
  alignas(64) float time[16] = {};  // s, relative to the frame's timestamp
};

struct HitPacket16 {
  alignas(64) float t[16];  // +inf where nothing was hit
  alignas(64) int car[16];  // -1 static scene; -2 nothing hit
  alignas(64) std::uint32_t primitive[16];
  alignas(64) float nx[16];  // unit geometric normal, world frame
  alignas(64) float ny[16];
  alignas(64) float nz[16];
};

inline constexpr int kNoHit = -2;

// The version of Embree the world was built with ("3.13.5"), for records of a run.
const char* EmbreeVersion();

class World {
 public:
  // `wheels` (optional) index triangles of `car_mesh`; they turn on moving cars.
  World(const TriangleMesh& static_mesh, const TriangleMesh& car_mesh,
        const WorldOptions& options = {}, std::span<const Wheel> wheels = {});
  ~World();
  // A world with the meshes of `other` (the same device and BVHs, built once), and cars of its
  // own: one world per thread, each placing its own cars. The shared part lives as long as
  // any world using it.
  struct ShareGeometry {};
  World(const World& other, ShareGeometry);
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  // Places the cars for the next queries, at rest. The small top-level BVH over the instances
  // is rebuilt by the first packet query after it; single rays do without.
  void SetCars(std::span<const Eigen::Isometry3d> world_from_car);
  // Places the cars with their poses over time. The moving ones (more than one sample) must
  // share one set of sample times, equally spaced (the frame's window); std::invalid_argument
  // otherwise.
  void SetCars(std::span<const PoseTrajectory> world_from_car);
  int num_cars() const { return static_cast<int>(world_from_car_.size()); }
  // Car i's pose at the frame's timestamp (time 0).
  const Eigen::Isometry3d& world_from_car(int i) const { return world_from_car_[i]; }
  // Car i's pose at `time`.
  Eigen::Isometry3d WorldFromCar(int i, double time) const;
  // The wheels given to the constructor.
  int num_wheels() const;
  // Wheel w of car i at `time`: its hub frame, turned as the car has rolled since the frame's
  // timestamp (a car at rest: not turned); the wheel's vertices in it are vertex - hub.
  Eigen::Isometry3d WorldFromWheel(int i, int w, double time) const;

  // Closest hit along origin + t * dir for t in [tnear, tfar], at `time`.
  std::optional<RayHit> Intersect(const Eigen::Vector3f& origin, const Eigen::Vector3f& dir,
                                  float tnear, float tfar, float time = 0.0f) const;
  // Any hit along the segment (shadow and visibility rays), at `time`.
  bool Occluded(const Eigen::Vector3f& origin, const Eigen::Vector3f& dir, float tnear, float tfar,
                float time = 0.0f) const;
  void Intersect16(const RayPacket16& rays, HitPacket16& hits) const;
  // occluded[i] is true where lane i hits anything in [tnear, tfar] (inactive lanes: false).
  void Occluded16(const RayPacket16& rays, bool occluded[16]) const;

  // Whether the ray hits car `car` alone, as if nothing else were in the world (amodal
  // masks), at `time`.
  bool HitsCarAlone(int car, const Eigen::Vector3f& origin, const Eigen::Vector3f& dir, float tnear,
                    float tfar, float time = 0.0f) const;

  // Bytes held by the meshes' vertex and index buffers (BVH memory is Embree's own).
  std::size_t geometry_bytes() const;

 private:
  struct Geometry;
  struct Impl;
  void MakeTopScene();
  // SetCars of n cars, at rest at `poses` or moving along `motions` (one of them null).
  void PlaceCars(std::size_t n, const Eigen::Isometry3d* poses, const PoseTrajectory* motions);
  std::unique_ptr<Impl> impl_;
  std::vector<Eigen::Isometry3d> world_from_car_;
};

}  // namespace sparksim
