// All Embree calls of the project. RAII handles own the device, scenes and geometries.
#include "sparksim/render/world.h"

#include <embree3/rtcore.h>
#include <embree3/rtcore_config.h>
#include <embree3/rtcore_quaternion.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <utility>

namespace sparksim {
namespace {

// Embree reports errors through a C callback, which must not throw: the message is kept
// and CheckDevice() rethrows it once the call has returned.
struct ErrorLog {
  std::mutex mutex;  // the worlds sharing a device may run on several threads
  std::string last;
};

void RecordDeviceError(void* user, RTCError /*code*/, const char* message) {
  ErrorLog& log = *static_cast<ErrorLog*>(user);
  const std::lock_guard<std::mutex> lock(log.mutex);
  log.last = message ? message : "unknown error";
}

struct DeviceDeleter {
  void operator()(RTCDevice d) const { rtcReleaseDevice(d); }
};
struct SceneDeleter {
  void operator()(RTCScene s) const { rtcReleaseScene(s); }
};
struct GeometryDeleter {
  void operator()(RTCGeometry g) const { rtcReleaseGeometry(g); }
};
using DeviceHandle = std::unique_ptr<RTCDeviceTy, DeviceDeleter>;
using SceneHandle = std::unique_ptr<RTCSceneTy, SceneDeleter>;
using GeometryHandle = std::unique_ptr<RTCGeometryTy, GeometryDeleter>;

void CheckDevice(RTCDevice device, const char* what, ErrorLog* log = nullptr) {
  const RTCError err = rtcGetDeviceError(device);
  if (err != RTC_ERROR_NONE) {
    std::string message;
    if (log) {
      const std::lock_guard<std::mutex> lock(log->mutex);
      message = log->last;
    }
    throw std::runtime_error(std::string("Embree error ") + std::to_string(static_cast<int>(err)) +
                             " while " + what + (message.empty() ? "" : ": " + message));
  }
}

// A triangle-mesh scene with one geometry, committed.
SceneHandle BuildMeshScene(RTCDevice device, const TriangleMesh& mesh) {
  SceneHandle scene(rtcNewScene(device));
  rtcSetSceneFlags(scene.get(), RTC_SCENE_FLAG_ROBUST);
  rtcSetSceneBuildQuality(scene.get(), RTC_BUILD_QUALITY_HIGH);
  if (!mesh.triangles.empty()) {
    GeometryHandle geom(rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE));
    auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom.get(), RTC_BUFFER_TYPE_VERTEX, 0,
                                                          RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                          mesh.vertices.size()));
    for (std::size_t i = 0; i < mesh.vertices.size(); ++i) {
      v[3 * i + 0] = mesh.vertices[i].x();
      v[3 * i + 1] = mesh.vertices[i].y();
      v[3 * i + 2] = mesh.vertices[i].z();
    }
    auto* idx = static_cast<unsigned*>(
        rtcSetNewGeometryBuffer(geom.get(), RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                3 * sizeof(unsigned), mesh.triangles.size()));
    for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
      for (int k = 0; k < 3; ++k) idx[3 * i + k] = static_cast<unsigned>(mesh.triangles[i][k]);
    }
    rtcSetGeometryBuildQuality(geom.get(), RTC_BUILD_QUALITY_HIGH);
    rtcCommitGeometry(geom.get());
    rtcAttachGeometryByID(scene.get(), geom.get(), 0);
  }
  rtcCommitScene(scene.get());
  CheckDevice(device, "building a mesh scene");
  return scene;
}

// The triangles `triangles` of `mesh` as a mesh of their own, moved by -origin.
TriangleMesh SubMesh(const TriangleMesh& mesh, std::span<const std::uint32_t> triangles,
                     const Eigen::Vector3d& origin) {
  TriangleMesh sub;
  std::vector<int> index(mesh.vertices.size(), -1);
  for (std::uint32_t t : triangles) {
    Eigen::Vector3i& out = sub.triangles.emplace_back();
    for (int k = 0; k < 3; ++k) {
      int& i = index[static_cast<std::size_t>(mesh.triangles[t][k])];
      if (i < 0) {
        i = static_cast<int>(sub.vertices.size());
        sub.vertices.push_back(
            (mesh.vertices[static_cast<std::size_t>(mesh.triangles[t][k])].cast<double>() - origin)
                .cast<float>());
      }
      out[k] = i;
    }
  }
  return sub;
}

std::size_t MeshBytes(const TriangleMesh& mesh) {
  return mesh.vertices.size() * 3 * sizeof(float) + mesh.triangles.size() * 3 * sizeof(unsigned);
}

void SetInstanceTransform(RTCGeometry inst, const Eigen::Isometry3d& world_from_object) {
  float xfm[12];  // 3x4 column-major
  const Eigen::Matrix<double, 3, 4> m = world_from_object.matrix().topRows<3>();
  for (int c = 0; c < 4; ++c) {
    for (int r = 0; r < 3; ++r) xfm[3 * c + r] = static_cast<float>(m(r, c));
  }
  rtcSetGeometryTransform(inst, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, xfm);
  rtcCommitGeometry(inst);
}

// An instance's poses over time as Embree motion-blur time steps (quaternion decompositions,
// so that Embree interpolates the rotation by slerp, as PoseTrajectory::At does).
void SetInstanceMotion(RTCGeometry inst, const PoseTrajectory& world_from_object) {
  const std::vector<Eigen::Isometry3d>& poses = world_from_object.poses();
  rtcSetGeometryTimeStepCount(inst, static_cast<unsigned>(poses.size()));
  for (std::size_t k = 0; k < poses.size(); ++k) {
    const Eigen::Quaterniond q(poses[k].linear());
    const Eigen::Vector3d& t = poses[k].translation();
    RTCQuaternionDecomposition qd;
    rtcInitQuaternionDecomposition(&qd);
    rtcQuaternionDecompositionSetQuaternion(&qd, static_cast<float>(q.w()),
                                            static_cast<float>(q.x()), static_cast<float>(q.y()),
                                            static_cast<float>(q.z()));
    rtcQuaternionDecompositionSetTranslation(&qd, static_cast<float>(t.x()),
                                             static_cast<float>(t.y()), static_cast<float>(t.z()));
    rtcSetGeometryTransformQuaternion(inst, static_cast<unsigned>(k), &qd);
  }
  rtcCommitGeometry(inst);
}

RTCRay MakeRay(const Eigen::Vector3f& origin, const Eigen::Vector3f& dir, float tnear, float tfar) {
  RTCRay ray;
  ray.org_x = origin.x();
  ray.org_y = origin.y();
  ray.org_z = origin.z();
  ray.dir_x = dir.x();
  ray.dir_y = dir.y();
  ray.dir_z = dir.z();
  ray.tnear = tnear;
  ray.tfar = tfar;
  ray.time = 0.0f;
  ray.mask = 0xFFFFFFFFu;
  ray.id = 0;
  ray.flags = 0;
  return ray;
}

// A ray (origin, direction) in the frame of an object at `world_from_object`.
std::pair<Eigen::Vector3f, Eigen::Vector3f> RayInFrame(const Eigen::Isometry3d& world_from_object,
                                                       const Eigen::Vector3f& origin,
                                                       const Eigen::Vector3f& dir) {
  const Eigen::Isometry3d from_world = world_from_object.inverse();
  return {(from_world * origin.cast<double>()).cast<float>(),
          (from_world.linear() * dir.cast<double>()).cast<float>()};
}

// A single ray in double precision, for bounding-sphere tests of its segment.
struct Segment {
  Segment(const Eigen::Vector3f& origin, const Eigen::Vector3f& dir, float tnear)
      : o(origin.cast<double>()), d(dir.cast<double>()), tnear(tnear) {
    const double dd = d.squaredNorm();
    inverse_dd = dd > 0.0 ? 1.0 / dd : 0.0;
  }
  // False when the segment [tnear, tfar] certainly misses the sphere (a margin for Embree's
  // conservative float traversal included).
  bool Near(const Eigen::Vector3d& centre, double radius, float tfar) const {
    if (inverse_dd == 0.0) return true;
    const double r = radius * (1.0 + 1e-6) + 1e-4;
    // The point of the segment nearest the centre.
    const Eigen::Vector3d to_centre = centre - o;
    const double t = std::clamp(to_centre.dot(d) * inverse_dd, static_cast<double>(tnear),
                                static_cast<double>(tfar));
    return (to_centre - t * d).squaredNorm() <= r * r;
  }

  Eigen::Vector3d o, d;
  double tnear;
  double inverse_dd;
};

// `window` maps a ray's time (s) to Embree's [0, 1] over the moving cars' sample times.
struct TimeMap {
  float start = 0.0f;
  float inverse_span = 0.0f;  // 0: nothing moves, every ray at Embree time 0
  float operator()(float t) const {
    return inverse_span == 0.0f ? 0.0f : std::clamp((t - start) * inverse_span, 0.0f, 1.0f);
  }
};

void FillRay16(const RayPacket16& rays, const TimeMap& time, RTCRay16& ray) {
  std::memcpy(ray.org_x, rays.ox, sizeof(rays.ox));
  std::memcpy(ray.org_y, rays.oy, sizeof(rays.oy));
  std::memcpy(ray.org_z, rays.oz, sizeof(rays.oz));
  std::memcpy(ray.dir_x, rays.dx, sizeof(rays.dx));
  std::memcpy(ray.dir_y, rays.dy, sizeof(rays.dy));
  std::memcpy(ray.dir_z, rays.dz, sizeof(rays.dz));
  std::memcpy(ray.tnear, rays.tnear, sizeof(rays.tnear));
  std::memcpy(ray.tfar, rays.tfar, sizeof(rays.tfar));
  for (int i = 0; i < 16; ++i) {
    ray.time[i] = time(rays.time[i]);
    ray.mask[i] = 0xFFFFFFFFu;
    ray.id[i] = static_cast<unsigned>(i);
    ray.flags[i] = 0;
  }
}

// True when `scene` has any hit along the ray.
bool AnyHit(RTCScene scene, const Eigen::Vector3f& origin, const Eigen::Vector3f& dir, float tnear,
            float tfar) {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRay ray = MakeRay(origin, dir, tnear, tfar);
  rtcOccluded1(scene, &context, &ray);
  return ray.tfar == -std::numeric_limits<float>::infinity();
}

}  // namespace

void WorldOptions::Check() const {
  if (build_threads < 0) throw std::invalid_argument("WorldOptions: build_threads must be >= 0");
}

// What worlds built from the same meshes share: the device and the two meshes' scenes (their
// BVHs), read-only once built (Embree traverses a scene from any thread).
struct World::Geometry {
  // Declared first: the device's error callback points at it. Written from any thread (under
  // its mutex) while the rest is read-only.
  mutable ErrorLog errors;
  DeviceHandle device;
  SceneHandle static_scene;
  SceneHandle car_scene;
  Eigen::Vector3d car_centre = Eigen::Vector3d::Zero();  // a sphere holding the car mesh
  double car_radius = 0.0;                               // (with its wheels turned any way)
  // With wheels: the car without them (moving cars), and each wheel in its hub frame. Each
  // maps its triangles back to the car mesh's.
  SceneHandle body_scene;
  std::vector<std::uint32_t> body_triangles;
  struct WheelScene {
    Wheel wheel;
    SceneHandle scene;
    double reach = 0.0;  // a sphere about the hub holding the wheel
  };
  std::vector<WheelScene> wheels;
  std::size_t bytes = 0;
};

struct World::Impl {
  std::shared_ptr<const Geometry> geometry;
  SceneHandle top;
  GeometryHandle static_instance;
  // A pool of car instances, kept between frames; the first `attached` are in `top` (geometry
  // ID i + 1 is car i).
  std::vector<GeometryHandle> car_instances;
  std::vector<unsigned> instance_steps;  // each pooled instance's motion-blur time steps
  std::vector<bool> instance_body;       // each pooled instance instances the body, not the car
  // Per pooled car, one instance per wheel (car i's wheel w at i * wheels + w).
  std::vector<GeometryHandle> wheel_instances;
  std::vector<bool> attached_ids;  // by geometry ID in `top`
  std::size_t attached = 0;
  std::vector<Eigen::Matrix3f> car_rotation;  // world_from_car rotations, for normals
  // Each car's frame for single rays: car_from_world, and its bounding sphere's centre in the
  // world frame (at time 0; moving cars are moved to the ray's time).
  std::vector<Eigen::Isometry3d> car_from_world;
  std::vector<Eigen::Vector3d> car_centre;
  // The moving cars' poses over time; motion_of[i] indexes car i's, -1 when it is at rest.
  // With wheels, moving car m's wheel w turns along wheel_motion[m * wheels + w].
  std::vector<PoseTrajectory> car_motion;
  std::vector<PoseTrajectory> wheel_motion;
  std::vector<int> motion_of;
  // Moving car m's bounding-sphere centre at its sample times; between two samples it is within
  // `margin` of the straight line between them (the rotation's arc against its chord), so
  // single rays test the sphere without the car's pose at their time.
  // With wheels, also the distance the car has rolled at its samples (DistanceRolled).
  struct CentrePath {
    double start = 0.0, inverse_step = 0.0;
    std::vector<Eigen::Vector3d> centres;
    double margin = 0.0;
    std::vector<double> rolled;

    // The sample interval of time t and the fraction through it.
    std::pair<std::size_t, double> Interval(double t) const {
      const double x =
          std::clamp((t - start) * inverse_step, 0.0, static_cast<double>(centres.size() - 1));
      const std::size_t i = std::min(static_cast<std::size_t>(x), centres.size() - 2);
      return {i, x - static_cast<double>(i)};
    }
    Eigen::Vector3d At(double t) const {
      const auto [i, f] = Interval(t);
      return centres[i] + f * (centres[i + 1] - centres[i]);
    }
    double RolledAt(double t) const {
      const auto [i, f] = Interval(t);
      return rolled[i] + f * (rolled[i + 1] - rolled[i]);
    }
  };
  std::vector<CentrePath> centre_path;
  TimeMap time_map;

  std::size_t num_wheels() const { return geometry->wheels.size(); }
  // Geometry IDs in `top`: 0 the static scene, then per car its body and its wheels.
  unsigned stride() const { return 1 + static_cast<unsigned>(num_wheels()); }
  unsigned BodyId(std::size_t car) const { return 1 + static_cast<unsigned>(car) * stride(); }

  // Car `car`'s pose at `time`, when it moves (nullptr when at rest).
  const PoseTrajectory* Motion(std::size_t car) const {
    const int m = motion_of[car];
    return m < 0 ? nullptr : &car_motion[static_cast<std::size_t>(m)];
  }
  // Wheel w of car `car` over time, when the car moves with its wheels (nullptr otherwise).
  const PoseTrajectory* WheelMotion(std::size_t car, std::size_t w) const {
    const int m = motion_of[car];
    if (m < 0 || num_wheels() == 0) return nullptr;
    return &wheel_motion[static_cast<std::size_t>(m) * num_wheels() + w];
  }
  // The top-level BVH is built on the first packet query after SetCars (single rays do without
  // it), under the mutex when several threads render at once.
  std::atomic<bool> top_committed{false};
  std::mutex commit_mutex;

  RTCScene Top() {
    if (!top_committed.load(std::memory_order_acquire)) {
      const std::lock_guard<std::mutex> lock(commit_mutex);
      if (!top_committed.load(std::memory_order_relaxed)) {
        rtcCommitScene(top.get());
        CheckDevice(device(), "placing the cars", errors());
        top_committed.store(true, std::memory_order_release);
      }
    }
    return top.get();
  }
  RTCDevice device() const { return geometry->device.get(); }
  ErrorLog* errors() const { return &geometry->errors; }

  // A ray (origin, direction) moved into car `car`'s frame at `time`, in which its scene is
  // traced.
  std::pair<Eigen::Vector3f, Eigen::Vector3f> RayInCar(std::size_t car,
                                                       const Eigen::Vector3f& origin,
                                                       const Eigen::Vector3f& dir,
                                                       float time) const {
    if (const PoseTrajectory* motion = Motion(car))
      return RayInFrame(motion->At(time), origin, dir);
    const Eigen::Isometry3d& from_world = car_from_world[car];
    return {(from_world * origin.cast<double>()).cast<float>(),
            (from_world.linear() * dir.cast<double>()).cast<float>()};
  }
  // Car `car`'s world_from_car rotation at `time`, for normals.
  Eigen::Matrix3f Rotation(std::size_t car, float time) const {
    const PoseTrajectory* motion = Motion(car);
    return motion ? motion->At(time).linear().cast<float>() : car_rotation[car];
  }

  // False when a single ray's segment certainly misses car `car` at `time` (its bounding
  // sphere then, or on its path when it moves).
  bool MayHitCar(std::size_t car, const Segment& ray, float tfar, float time) const {
    const int m = motion_of[car];
    if (m < 0) return ray.Near(car_centre[car], geometry->car_radius, tfar);
    const CentrePath& path = centre_path[static_cast<std::size_t>(m)];
    return ray.Near(path.At(time), geometry->car_radius + path.margin, tfar);
  }

  // The scenes of car `car` a single ray along [tnear, tfar] may meet at `time`: the whole car,
  // or for a moving car with wheels its body and the wheels the ray passes near. Calls
  // visit(scene, origin, dir, rotation, triangles) with the ray in the scene's frame, the
  // frame's world rotation (for normals) and the map of the scene's triangles to the car
  // mesh's (nullptr: the same); a visit returning true stops, and so returns true. `tfar` is
  // read as the visits go: a closest-hit search that shortens it skips the wheels beyond its
  // hit.
  //
  // A wheel's frame is the car's at the ray's time, moved to the hub and turned by the
  // distance rolled then over the radius (linear between the car's samples): Embree's
  // interpolation of the wheel's own time steps for packets differs from it by second-order
  // terms of the car's turn over a step (micrometres).
  template <class Visit>
  bool VisitCarScenes(std::size_t car, const Eigen::Vector3f& origin, const Eigen::Vector3f& dir,
                      const Segment& ray, const float& tfar, float time, Visit&& visit) const {
    const Geometry& g = *geometry;
    const PoseTrajectory* motion = Motion(car);
    if (!motion || g.wheels.empty()) {
      const auto [o, d] = RayInCar(car, origin, dir, time);
      return visit(g.car_scene.get(), o, d, Rotation(car, time), nullptr);
    }
    const Eigen::Isometry3d world_from_car = motion->At(time);
    const Eigen::Matrix3d car_from_world = world_from_car.linear().transpose();
    const Eigen::Vector3d o_car = car_from_world * (ray.o - world_from_car.translation());
    const Eigen::Vector3d d_car = car_from_world * ray.d;
    if (visit(g.body_scene.get(), o_car.cast<float>(), d_car.cast<float>(),
              world_from_car.linear().cast<float>(), &g.body_triangles)) {
      return true;
    }
    const double rolled = centre_path[static_cast<std::size_t>(motion_of[car])].RolledAt(time);
    for (const Geometry::WheelScene& wheel : g.wheels) {
      if (!ray.Near(world_from_car * wheel.wheel.hub, wheel.reach, tfar)) continue;
      const Eigen::Matrix3d car_from_wheel =
          Eigen::AngleAxisd(rolled / wheel.wheel.radius, Eigen::Vector3d::UnitY())
              .toRotationMatrix();
      const Eigen::Vector3d o = car_from_wheel.transpose() * (o_car - wheel.wheel.hub);
      const Eigen::Vector3d d = car_from_wheel.transpose() * d_car;
      if (visit(wheel.scene.get(), o.cast<float>(), d.cast<float>(),
                (world_from_car.linear() * car_from_wheel).cast<float>(), &wheel.wheel.triangles)) {
        return true;
      }
    }
    return false;
  }

  // Whether the ray meets car `car` at all, in the frames of its own scenes.
  bool HitsCar(std::size_t car, const Eigen::Vector3f& origin, const Eigen::Vector3f& dir,
               const Segment& ray, float tfar, float time) const {
    const float tnear = static_cast<float>(ray.tnear);
    return VisitCarScenes(
        car, origin, dir, ray, tfar, time,
        [&](RTCScene scene, const Eigen::Vector3f& o, const Eigen::Vector3f& d,
            const Eigen::Matrix3f& /*rotation*/, const std::vector<std::uint32_t>* /*triangles*/) {
          return AnyHit(scene, o, d, tnear, tfar);
        });
  }
};

// Geometry IDs in the top-level scene: 0 is the static scene's instance, then each car's body
// and its wheels (Impl::BodyId; without wheels 1 + i is car i).
constexpr unsigned kStaticInstanceId = 0;

World::World(const TriangleMesh& static_mesh, const TriangleMesh& car_mesh,
             const WorldOptions& options, std::span<const Wheel> wheels)
    : impl_(std::make_unique<Impl>()) {
  options.Check();
  auto geometry = std::make_shared<Geometry>();
  const std::string config =
      options.build_threads > 0 ? "threads=" + std::to_string(options.build_threads) : "";
  geometry->device.reset(rtcNewDevice(config.c_str()));
  if (!geometry->device) throw std::runtime_error("Embree: cannot create a device");
  RTCDevice device = geometry->device.get();
  rtcSetDeviceErrorFunction(device, RecordDeviceError, &geometry->errors);
  geometry->static_scene = BuildMeshScene(device, static_mesh);
  geometry->car_scene = BuildMeshScene(device, car_mesh);
  Eigen::AlignedBox3d car_bounds;
  for (const Eigen::Vector3f& v : car_mesh.vertices) car_bounds.extend(v.cast<double>());
  if (!car_bounds.isEmpty()) {
    geometry->car_centre = car_bounds.center();
    for (const Eigen::Vector3f& v : car_mesh.vertices) {
      geometry->car_radius =
          std::max(geometry->car_radius, (v.cast<double>() - geometry->car_centre).norm());
    }
  }
  geometry->bytes = MeshBytes(static_mesh) + MeshBytes(car_mesh);
  if (!wheels.empty()) {
    std::vector<bool> on_wheel(car_mesh.triangles.size(), false);
    for (const Wheel& wheel : wheels) {
      for (std::uint32_t t : wheel.triangles) {
        if (t >= car_mesh.triangles.size() || on_wheel[t]) {
          throw std::invalid_argument("World: wheel " + wheel.name +
                                      " has a triangle out of range or of another wheel");
        }
        on_wheel[t] = true;
      }
      const TriangleMesh mesh = SubMesh(car_mesh, wheel.triangles, wheel.hub);
      Geometry::WheelScene& scene = geometry->wheels.emplace_back();
      scene.wheel = wheel;
      scene.scene = BuildMeshScene(device, mesh);
      for (const Eigen::Vector3f& v : mesh.vertices) {
        scene.reach = std::max(scene.reach, v.cast<double>().norm());
      }
      // However the wheel is turned, it stays within the hub's sphere.
      geometry->car_radius =
          std::max(geometry->car_radius, (wheel.hub - geometry->car_centre).norm() + scene.reach);
      geometry->bytes += MeshBytes(mesh);
    }
    for (std::uint32_t t = 0; t < car_mesh.triangles.size(); ++t) {
      if (!on_wheel[t]) geometry->body_triangles.push_back(t);
    }
    const TriangleMesh body = SubMesh(car_mesh, geometry->body_triangles, Eigen::Vector3d::Zero());
    geometry->body_scene = BuildMeshScene(device, body);
    geometry->bytes += MeshBytes(body);
  }
  impl_->geometry = std::move(geometry);
  MakeTopScene();
}

World::World(const World& other, ShareGeometry) : impl_(std::make_unique<Impl>()) {
  impl_->geometry = other.impl_->geometry;
  MakeTopScene();
}

void World::MakeTopScene() {
  // The top-level scene lives as long as the world: a frame only moves, adds or removes car
  // instances, and the first packet query after it commits the scene again (a rebuild over
  // N + 1 instances).
  RTCDevice device = impl_->device();
  impl_->top.reset(rtcNewScene(device));
  rtcSetSceneFlags(impl_->top.get(), RTC_SCENE_FLAG_ROBUST);
  impl_->static_instance.reset(rtcNewGeometry(device, RTC_GEOMETRY_TYPE_INSTANCE));
  rtcSetGeometryInstancedScene(impl_->static_instance.get(), impl_->geometry->static_scene.get());
  SetInstanceTransform(impl_->static_instance.get(), Eigen::Isometry3d::Identity());
  rtcAttachGeometryByID(impl_->top.get(), impl_->static_instance.get(), kStaticInstanceId);
  PlaceCars(0, nullptr, nullptr);
}

World::~World() = default;

void World::SetCars(std::span<const Eigen::Isometry3d> world_from_car) {
  PlaceCars(world_from_car.size(), world_from_car.data(), nullptr);
}

void World::SetCars(std::span<const PoseTrajectory> world_from_car) {
  PlaceCars(world_from_car.size(), nullptr, world_from_car.data());
}

void World::PlaceCars(std::size_t n, const Eigen::Isometry3d* poses,
                      const PoseTrajectory* motions) {
  // The moving cars' common sample times: Embree's time steps.
  const PoseTrajectory* window = nullptr;
  for (std::size_t i = 0; motions && i < n; ++i) {
    const PoseTrajectory& motion = motions[i];
    if (!motion.moving()) continue;
    if (!motion.uniform()) {
      throw std::invalid_argument("World::SetCars: a moving car's poses are not equally spaced");
    }
    if (window && motion.times() != window->times()) {
      throw std::invalid_argument("World::SetCars: moving cars must share their sample times");
    }
    window = &motion;
  }
  impl_->time_map = {};
  if (window) {
    impl_->time_map.start = static_cast<float>(window->times().front());
    impl_->time_map.inverse_span =
        static_cast<float>(1.0 / (window->times().back() - window->times().front()));
  }
  RTCDevice device = impl_->device();
  RTCScene top = impl_->top.get();
  Impl& im = *impl_;
  const Geometry& geometry = *im.geometry;
  const std::size_t num_wheels = im.num_wheels();
  world_from_car_.resize(n);
  for (std::size_t i = 0; i < n; ++i) world_from_car_[i] = poses ? poses[i] : motions[i].At(0.0);
  std::vector<GeometryHandle>& pool = im.car_instances;
  for (std::size_t i = pool.size(); i < n; ++i) {
    pool.emplace_back(rtcNewGeometry(device, RTC_GEOMETRY_TYPE_INSTANCE));
    rtcSetGeometryInstancedScene(pool.back().get(), geometry.car_scene.get());
    im.instance_steps.push_back(1);
    im.instance_body.push_back(false);
    for (std::size_t w = 0; w < num_wheels; ++w) {
      im.wheel_instances.emplace_back(rtcNewGeometry(device, RTC_GEOMETRY_TYPE_INSTANCE));
      rtcSetGeometryInstancedScene(im.wheel_instances.back().get(), geometry.wheels[w].scene.get());
    }
  }
  const auto attach = [&](unsigned id, RTCGeometry instance, bool on) {
    if (im.attached_ids.size() <= id) im.attached_ids.resize(id + 1, false);
    if (on == im.attached_ids[id]) return;
    if (on) {
      rtcAttachGeometryByID(top, instance, id);
    } else {
      rtcDetachGeometry(top, id);
    }
    im.attached_ids[id] = on;
  };
  for (std::size_t i = n; i < im.attached; ++i) {
    attach(im.BodyId(i), pool[i].get(), false);
    for (std::size_t w = 0; w < num_wheels; ++w) {
      attach(im.BodyId(i) + 1 + static_cast<unsigned>(w),
             im.wheel_instances[i * num_wheels + w].get(), false);
    }
  }
  im.car_rotation.clear();
  im.car_from_world.clear();
  im.car_centre.clear();
  im.car_motion.clear();
  im.wheel_motion.clear();
  im.centre_path.clear();
  im.motion_of.assign(n, -1);
  for (std::size_t i = 0; i < n; ++i) {
    const bool moving = motions && motions[i].moving();
    // A moving car with wheels is its body and its turning wheels; otherwise the whole car.
    const bool body = moving && num_wheels > 0;
    if (im.instance_body[i] != body) {
      rtcSetGeometryInstancedScene(pool[i].get(),
                                   body ? geometry.body_scene.get() : geometry.car_scene.get());
      im.instance_body[i] = body;
    }
    if (moving) {
      im.motion_of[i] = static_cast<int>(im.car_motion.size());
      im.car_motion.push_back(motions[i]);
      Impl::CentrePath& path = im.centre_path.emplace_back();
      const std::vector<double>& times = motions[i].times();
      const std::vector<Eigen::Isometry3d>& samples = motions[i].poses();
      path.start = times.front();
      path.inverse_step = static_cast<double>(times.size() - 1) / (times.back() - times.front());
      double largest_turn = 0.0;
      for (std::size_t k = 0; k < samples.size(); ++k) {
        path.centres.push_back(samples[k] * geometry.car_centre);
        if (k > 0) {
          largest_turn = std::max(
              largest_turn,
              Eigen::AngleAxisd(samples[k - 1].linear().transpose() * samples[k].linear()).angle());
        }
      }
      // A point at distance r from the rotation's axis leaves the chord by r (1 - cos(a / 2)),
      // at most r a^2 / 8.
      path.margin = geometry.car_centre.norm() * largest_turn * largest_turn / 8.0 * 1.01 + 1e-6;
      if (body) path.rolled = DistanceRolled(motions[i]);
      SetInstanceMotion(pool[i].get(), motions[i]);
      im.instance_steps[i] = static_cast<unsigned>(motions[i].poses().size());
    } else {
      if (im.instance_steps[i] != 1) {
        rtcSetGeometryTimeStepCount(pool[i].get(), 1);
        im.instance_steps[i] = 1;
      }
      SetInstanceTransform(pool[i].get(), world_from_car_[i]);
    }
    attach(im.BodyId(i), pool[i].get(), true);
    for (std::size_t w = 0; w < num_wheels; ++w) {
      RTCGeometry instance = im.wheel_instances[i * num_wheels + w].get();
      if (body) {
        im.wheel_motion.push_back(sparksim::WorldFromWheel(motions[i], geometry.wheels[w].wheel));
        SetInstanceMotion(instance, im.wheel_motion.back());
      }
      attach(im.BodyId(i) + 1 + static_cast<unsigned>(w), instance, body);
    }
    im.car_rotation.push_back(world_from_car_[i].linear().cast<float>());
    im.car_from_world.push_back(world_from_car_[i].inverse());
    im.car_centre.push_back(world_from_car_[i] * geometry.car_centre);
  }
  im.attached = n;
  im.top_committed.store(false, std::memory_order_release);
  CheckDevice(device, "placing the cars", im.errors());
}

Eigen::Isometry3d World::WorldFromCar(int i, double time) const {
  const PoseTrajectory* motion = impl_->Motion(static_cast<std::size_t>(i));
  return motion ? motion->At(time) : world_from_car_.at(static_cast<std::size_t>(i));
}

int World::num_wheels() const { return static_cast<int>(impl_->num_wheels()); }

Eigen::Isometry3d World::WorldFromWheel(int i, int w, double time) const {
  const std::size_t wheel = static_cast<std::size_t>(w);
  if (const PoseTrajectory* motion = impl_->WheelMotion(static_cast<std::size_t>(i), wheel)) {
    return motion->At(time);
  }
  return WorldFromCar(i, time) * Eigen::Translation3d(impl_->geometry->wheels.at(wheel).wheel.hub);
}

namespace {

// rtcIntersect1 of `scene`; true on a hit (in `rh`).
bool IntersectScene(RTCScene scene, const Eigen::Vector3f& origin, const Eigen::Vector3f& dir,
                    float tnear, float tfar, RTCRayHit& rh) {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  rh.ray = MakeRay(origin, dir, tnear, tfar);
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(scene, &context, &rh);
  return rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
}

}  // namespace

std::optional<RayHit> World::Intersect(const Eigen::Vector3f& origin, const Eigen::Vector3f& dir,
                                       float tnear, float tfar, float time) const {
  std::optional<RayHit> best;
  const auto take = [&](const RTCRayHit& rh, int car, std::uint32_t primitive,
                        const Eigen::Vector3f& n) {
    RayHit& hit = best.emplace();
    hit.t = rh.ray.tfar;
    hit.car = car;
    hit.primitive = primitive;
    hit.u = rh.hit.u;
    hit.v = rh.hit.v;
    hit.normal = n.normalized();
    tfar = hit.t;
  };
  RTCRayHit rh;
  // Single rays are traced against the static scene and, in their own frames, against the cars
  // their segment passes near (a bounding-sphere test), without the top-level BVH. The cars
  // first: a hit on one shortens the ray through the static scene.
  const Segment ray(origin, dir, tnear);
  for (int car = 0; car < num_cars(); ++car) {
    const std::size_t c = static_cast<std::size_t>(car);
    if (!impl_->MayHitCar(c, ray, tfar, time)) continue;
    impl_->VisitCarScenes(
        c, origin, dir, ray, tfar, time,
        [&](RTCScene scene, const Eigen::Vector3f& o, const Eigen::Vector3f& d,
            const Eigen::Matrix3f& rotation, const std::vector<std::uint32_t>* triangles) {
          if (IntersectScene(scene, o, d, tnear, tfar, rh)) {
            // Embree reports the normal in the scene's frame.
            take(rh, car, triangles ? (*triangles)[rh.hit.primID] : rh.hit.primID,
                 rotation * Eigen::Vector3f(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z));
          }
          return false;
        });
  }
  if (IntersectScene(impl_->geometry->static_scene.get(), origin, dir, tnear, tfar, rh)) {
    take(rh, -1, rh.hit.primID, Eigen::Vector3f(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z));
  }
  return best;
}

bool World::Occluded(const Eigen::Vector3f& origin, const Eigen::Vector3f& dir, float tnear,
                     float tfar, float time) const {
  const Segment ray(origin, dir, tnear);
  for (std::size_t car = 0; car < static_cast<std::size_t>(num_cars()); ++car) {
    if (impl_->MayHitCar(car, ray, tfar, time) &&
        impl_->HitsCar(car, origin, dir, ray, tfar, time)) {
      return true;
    }
  }
  return AnyHit(impl_->geometry->static_scene.get(), origin, dir, tnear, tfar);
}

void World::Intersect16(const RayPacket16& rays, HitPacket16& hits) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  alignas(64) RTCRayHit16 rh;
  FillRay16(rays, impl_->time_map, rh.ray);
  for (int i = 0; i < 16; ++i) {
    rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;
  }
  rtcIntersect16(rays.valid, impl_->Top(), &context, &rh);
  for (int i = 0; i < 16; ++i) {
    if (!rays.valid[i] || rh.hit.geomID[i] == RTC_INVALID_GEOMETRY_ID) {
      hits.t[i] = std::numeric_limits<float>::infinity();
      hits.car[i] = kNoHit;
      hits.primitive[i] = 0;
      hits.nx[i] = hits.ny[i] = hits.nz[i] = 0.0f;
      continue;
    }
    const unsigned id = rh.hit.instID[0][i];
    int car = -1;
    std::uint32_t primitive = rh.hit.primID[i];
    Eigen::Vector3f n(rh.hit.Ng_x[i], rh.hit.Ng_y[i], rh.hit.Ng_z[i]);
    if (id != kStaticInstanceId) {
      // Embree reports the normal in the instance's frame: the car's, or a wheel's.
      const std::size_t c = (id - 1) / impl_->stride();
      const std::size_t slot = (id - 1) % impl_->stride();
      const Geometry& g = *impl_->geometry;
      car = static_cast<int>(c);
      if (slot == 0) {
        if (impl_->instance_body[c]) primitive = g.body_triangles[primitive];
        n = impl_->Rotation(c, rays.time[i]) * n;
      } else {
        primitive = g.wheels[slot - 1].wheel.triangles[primitive];
        n = impl_->WheelMotion(c, slot - 1)->At(rays.time[i]).linear().cast<float>() * n;
      }
    }
    n.normalize();
    hits.t[i] = rh.ray.tfar[i];
    hits.car[i] = car;
    hits.primitive[i] = primitive;
    hits.nx[i] = n.x();
    hits.ny[i] = n.y();
    hits.nz[i] = n.z();
  }
}

void World::Occluded16(const RayPacket16& rays, bool occluded[16]) const {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  alignas(64) RTCRay16 ray;
  FillRay16(rays, impl_->time_map, ray);
  rtcOccluded16(rays.valid, impl_->Top(), &context, &ray);
  for (int i = 0; i < 16; ++i) {
    occluded[i] = rays.valid[i] && ray.tfar[i] == -std::numeric_limits<float>::infinity();
  }
}

bool World::HitsCarAlone(int car, const Eigen::Vector3f& origin, const Eigen::Vector3f& dir,
                         float tnear, float tfar, float time) const {
  return impl_->HitsCar(static_cast<std::size_t>(car), origin, dir, Segment(origin, dir, tnear),
                        tfar, time);
}

std::size_t World::geometry_bytes() const { return impl_->geometry->bytes; }

const char* EmbreeVersion() { return RTC_VERSION_STRING; }

}  // namespace sparksim
