#include "sparksim/eav24_generator.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numbers>
#include <set>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

// The generator's private primitive builder, tested on known answers.
#include "../../assets/generator/src/mesh_builder.h"

namespace sparksim {
namespace {

const CarAsset& DefaultCar() {
  static const CarAsset car = BuildEav24();
  return car;
}

const MeshPart* FindPart(const CarAsset& car, const std::string& name) {
  for (const MeshPart& part : car.parts) {
    if (part.name == name) return &part;
  }
  return nullptr;
}

Eigen::Vector3d Vertex(const CarAsset& car, int index) {
  return car.mesh.vertices[index].cast<double>();
}

// Indices of the vertices used by `part`'s triangles.
std::vector<int> PartVertices(const CarAsset& car, const MeshPart& part) {
  std::set<int> used;
  for (std::uint32_t t = part.first_triangle; t < part.first_triangle + part.num_triangles; ++t) {
    for (int k = 0; k < 3; ++k) used.insert(car.mesh.triangles[t][k]);
  }
  return {used.begin(), used.end()};
}

Eigen::AlignedBox3d PartBounds(const CarAsset& car, const MeshPart& part) {
  Eigen::AlignedBox3d box;
  for (int v : PartVertices(car, part)) box.extend(Vertex(car, v));
  return box;
}

// Number of directed edges of triangles [first, first + count) that are not matched by exactly
// one use of the same edge in the opposite direction (0 for a closed, consistently oriented
// surface).
int CountEdgeDefects(const TriangleMesh& mesh, std::uint32_t first, std::uint32_t count) {
  std::map<std::pair<int, int>, int> directed;
  for (std::uint32_t t = first; t < first + count; ++t) {
    const Eigen::Vector3i& tri = mesh.triangles[t];
    for (int k = 0; k < 3; ++k) ++directed[{tri[k], tri[(k + 1) % 3]}];
  }
  int defects = 0;
  for (const auto& [edge, uses] : directed) {
    const auto reverse = directed.find({edge.second, edge.first});
    if (uses != 1 || reverse == directed.end() || reverse->second != 1) ++defects;
  }
  return defects;
}

// Signed volume enclosed by triangles [first, first + count); positive when they face outwards.
double SignedVolume(const TriangleMesh& mesh, std::uint32_t first, std::uint32_t count) {
  double six_volume = 0.0;
  for (std::uint32_t t = first; t < first + count; ++t) {
    const Eigen::Vector3i& tri = mesh.triangles[t];
    const Eigen::Vector3d a = mesh.vertices[tri[0]].cast<double>();
    const Eigen::Vector3d b = mesh.vertices[tri[1]].cast<double>();
    const Eigen::Vector3d c = mesh.vertices[tri[2]].cast<double>();
    six_volume += a.dot(b.cross(c));
  }
  return six_volume / 6.0;
}

Eigen::AlignedBox3d CarBounds(const CarAsset& car) {
  Eigen::AlignedBox3d box;
  for (const Eigen::Vector3f& v : car.mesh.vertices) box.extend(v.cast<double>());
  return box;
}

// Closest point to p on triangle abc (Ericson, Real-Time Collision Detection, 5.1.5).
Eigen::Vector3d ClosestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                       const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  }
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

double DistanceToPart(const CarAsset& car, const MeshPart& part, const Eigen::Vector3d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (std::uint32_t t = part.first_triangle; t < part.first_triangle + part.num_triangles; ++t) {
    const Eigen::Vector3i& tri = car.mesh.triangles[t];
    const Eigen::Vector3d q =
        ClosestPointOnTriangle(p, Vertex(car, tri[0]), Vertex(car, tri[1]), Vertex(car, tri[2]));
    best = std::min(best, (q - p).norm());
  }
  return best;
}

std::string MirrorName(const std::string& name) {
  auto replace_suffix = [&](const std::string& from, const std::string& to) {
    return name.substr(0, name.size() - from.size()) + to;
  };
  if (name.ends_with("_left")) return replace_suffix("_left", "_right");
  if (name.ends_with("_right")) return replace_suffix("_right", "_left");
  return name;
}

TEST(Eav24GeneratorTest, BoundingBoxMatchesTheDimensionTable) {
  const CarAsset& car = DefaultCar();
  const Eav24Dimensions d;
  const Eigen::AlignedBox3d box = CarBounds(car);
  EXPECT_NEAR(box.sizes().x(), d.length, 0.01);
  EXPECT_NEAR(box.sizes().y(), d.width, 0.01);
  EXPECT_NEAR(box.sizes().z(), d.height, 0.01);
  EXPECT_NEAR(box.center().x(), 0.0, 1e-3);
  EXPECT_NEAR(box.center().y(), 0.0, 1e-3);
  EXPECT_EQ(box.min().z(), 0.0);  // the tyres stand on the ground plane
  // The width is set by the rear tyres' outer faces.
  EXPECT_NEAR(box.max().y(), 0.5 * (d.rear_track + d.rear_tyre_width), 1e-6);
  EXPECT_NEAR(car.dims.length, box.sizes().x(), 1e-9);
  EXPECT_NEAR(car.dims.width, box.sizes().y(), 1e-9);
  EXPECT_NEAR(car.dims.height, box.sizes().z(), 1e-9);
  EXPECT_EQ(car.name, "eav24");
}

TEST(Eav24GeneratorTest, WheelCentresMatchWheelbaseAndTrack) {
  const CarAsset& car = DefaultCar();
  const Eav24Dimensions d;
  const double x_front_axle = 0.5 * d.length - d.front_overhang;
  const double x_rear_axle = x_front_axle - d.wheelbase;
  struct Wheel {
    const char* part;
    double x, y, radius, width;
  };
  const Wheel wheels[] = {
      {"tyre_front_left", x_front_axle, 0.5 * d.front_track, 0.5 * d.front_tyre_diameter,
       d.front_tyre_width},
      {"tyre_front_right", x_front_axle, -0.5 * d.front_track, 0.5 * d.front_tyre_diameter,
       d.front_tyre_width},
      {"tyre_rear_left", x_rear_axle, 0.5 * d.rear_track, 0.5 * d.rear_tyre_diameter,
       d.rear_tyre_width},
      {"tyre_rear_right", x_rear_axle, -0.5 * d.rear_track, 0.5 * d.rear_tyre_diameter,
       d.rear_tyre_width},
  };
  for (const Wheel& w : wheels) {
    SCOPED_TRACE(w.part);
    const MeshPart* part = FindPart(car, w.part);
    ASSERT_NE(part, nullptr);
    const Eigen::AlignedBox3d box = PartBounds(car, *part);
    EXPECT_NEAR(box.center().x(), w.x, 0.01);
    EXPECT_NEAR(box.center().y(), w.y, 0.01);
    EXPECT_NEAR(box.center().z(), w.radius, 0.01);
    EXPECT_NEAR(box.sizes().y(), w.width, 1e-5);
    EXPECT_EQ(box.min().z(), 0.0);  // the tyres touch the ground
    // Radial extent around the axle: outer radius exactly, inner radius about 0.20 m.
    double r_min = 1e9, r_max = 0.0;
    for (int v : PartVertices(car, *part)) {
      const Eigen::Vector3d p = Vertex(car, v);
      const double r = std::hypot(p.x() - w.x, p.z() - w.radius);
      r_min = std::min(r_min, r);
      r_max = std::max(r_max, r);
    }
    EXPECT_NEAR(r_max, w.radius, 1e-5);
    EXPECT_NEAR(r_min, 0.20, 0.01);
  }
  // Wheelbase and track between the tyre centres.
  const Eigen::Vector3d fl = PartBounds(car, *FindPart(car, "tyre_front_left")).center();
  const Eigen::Vector3d fr = PartBounds(car, *FindPart(car, "tyre_front_right")).center();
  const Eigen::Vector3d rl = PartBounds(car, *FindPart(car, "tyre_rear_left")).center();
  const Eigen::Vector3d rr = PartBounds(car, *FindPart(car, "tyre_rear_right")).center();
  EXPECT_NEAR(fl.x() - rl.x(), d.wheelbase, 0.01);
  EXPECT_NEAR(fl.y() - fr.y(), d.front_track, 0.01);
  EXPECT_NEAR(rl.y() - rr.y(), d.rear_track, 0.01);
}

TEST(Eav24GeneratorTest, TyresHaveTheRequestedSegmentsAndRimsAreRecessed) {
  Eav24Options options;
  options.wheel_segments = 24;
  const CarAsset car = BuildEav24(options);
  const Eav24Dimensions& d = options.dims;
  const double x_axle = 0.5 * d.length - d.front_overhang;
  const double radius = 0.5 * d.front_tyre_diameter;
  const double y_outer = 0.5 * (d.front_track + d.front_tyre_width);

  std::set<long> angles;
  for (int v : PartVertices(car, *FindPart(car, "tyre_front_left"))) {
    const Eigen::Vector3d p = Vertex(car, v);
    angles.insert(std::lround(std::atan2(p.x() - x_axle, p.z() - radius) * 1e4));
  }
  EXPECT_EQ(angles.size(), 24u);

  // The hub nut's face is flush with the tyre's outer face; the disc's edge is recessed.
  double y_max = -1e9, y_disc_edge = -1e9;
  for (const char* part : {"rim_front_left", "spokes_front_left", "hub_front_left"}) {
    for (int v : PartVertices(car, *FindPart(car, part))) {
      const Eigen::Vector3d p = Vertex(car, v);
      y_max = std::max(y_max, p.y());
      if (std::hypot(p.x() - x_axle, p.z() - radius) > 0.195)
        y_disc_edge = std::max(y_disc_edge, p.y());
    }
  }
  EXPECT_NEAR(y_max, y_outer, 1e-6);
  EXPECT_NEAR(y_outer - y_disc_edge, 0.015, 0.007);  // a spoke end may stand a little proud
}

TEST(Eav24GeneratorTest, PartsCoverTheTrianglesInOrder) {
  const CarAsset& car = DefaultCar();
  std::uint32_t next = 0;
  std::set<std::string> names;
  for (const MeshPart& part : car.parts) {
    SCOPED_TRACE(part.name);
    EXPECT_EQ(part.first_triangle, next);
    EXPECT_GT(part.num_triangles, 0u);
    next += part.num_triangles;
    EXPECT_TRUE(names.insert(part.name).second) << "duplicate part name";
    EXPECT_FALSE(part.name.empty());
    for (char c : part.name)
      EXPECT_TRUE((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_');
    EXPECT_GE(part.material, 0);
    EXPECT_LT(part.material, static_cast<int>(car.materials.size()));
  }
  EXPECT_EQ(next, car.mesh.triangles.size());
}

TEST(Eav24GeneratorTest, HasTheOpenWheelPartsAndMaterials) {
  Eav24Options options;
  options.livery_primary = Eigen::Vector3f(0.1f, 0.2f, 0.6f);
  options.livery_secondary = Eigen::Vector3f(0.9f, 0.8f, 0.1f);
  const CarAsset car = BuildEav24(options);
  const std::map<std::string, std::string> expected = {
      {"nose", "livery_primary"},
      {"monocoque", "livery_primary"},
      {"cockpit", "cockpit"},
      {"halo", "halo"},
      {"engine_cover", "livery_primary"},
      {"engine_fin", "livery_secondary"},
      {"roll_hoop", "livery_primary"},
      {"top_camera_housing", "camera_housing"},
      {"sidepod_left", "livery_primary"},
      {"sidepod_right", "livery_primary"},
      {"floor", "carbon"},
      {"rear_crash_structure", "carbon"},
      {"rain_light", "rain_light"},
      {"front_wing_main_plane", "carbon"},
      {"front_wing_flap_left", "livery_secondary"},
      {"front_wing_endplate_left", "livery_primary"},
      {"front_wing_endplate_right", "livery_primary"},
      {"rear_wing_main_plane", "carbon"},
      {"rear_wing_flap", "livery_secondary"},
      {"rear_wing_endplate_left", "livery_primary"},
      {"rear_wing_endplate_right", "livery_primary"},
      {"rear_wing_pylon", "carbon"},
      {"suspension_front_left", "carbon"},
      {"suspension_rear_right", "carbon"},
      {"tyre_front_left", "tyre"},
      {"tyre_front_right", "tyre"},
      {"tyre_rear_left", "tyre"},
      {"tyre_rear_right", "tyre"},
      {"rim_front_left", "rim"},
      {"rim_front_right", "rim"},
      {"rim_rear_left", "rim"},
      {"rim_rear_right", "rim"},
      {"spokes_front_left", "spoke"},
      {"spokes_rear_right", "spoke"},
      {"hub_front_left", "rim"},
      {"hub_rear_right", "rim"},
  };
  for (const auto& [name, material] : expected) {
    const MeshPart* part = FindPart(car, name);
    ASSERT_NE(part, nullptr) << name;
    EXPECT_EQ(car.materials[part->material].name, material) << name;
  }
  auto material = [&](const std::string& name) -> const Material& {
    for (const Material& m : car.materials) {
      if (m.name == name) return m;
    }
    ADD_FAILURE() << "no material " << name;
    return car.materials.front();
  };
  EXPECT_EQ(material("livery_primary").base_color, options.livery_primary);
  EXPECT_EQ(material("livery_secondary").base_color, options.livery_secondary);
  EXPECT_TRUE(material("carbon").base_color.isApprox(Eigen::Vector3f::Constant(0.03f)));
  EXPECT_FLOAT_EQ(material("carbon").metallic, 0.0f);
  EXPECT_FLOAT_EQ(material("carbon").roughness, 0.35f);
  EXPECT_TRUE(material("tyre").base_color.isApprox(Eigen::Vector3f::Constant(0.02f)));
  EXPECT_FLOAT_EQ(material("tyre").roughness, 0.9f);
  EXPECT_GT(material("rim").metallic, 0.5f);
  EXPECT_GT(material("halo").metallic, 0.5f);
  EXPECT_LT(material("cockpit").base_color.maxCoeff(), 0.05f);
}

TEST(Eav24GeneratorTest, EveryPartIsWatertightAndFacesOutwards) {
  const CarAsset& car = DefaultCar();
  for (const MeshPart& part : car.parts) {
    SCOPED_TRACE(part.name);
    // Each undirected edge: exactly one use in each direction, so exactly two triangles.
    EXPECT_EQ(CountEdgeDefects(car.mesh, part.first_triangle, part.num_triangles), 0);
    EXPECT_GT(SignedVolume(car.mesh, part.first_triangle, part.num_triangles), 0.0);
  }
}

TEST(Eav24GeneratorTest, TrianglesAreNotDegenerateAndVerticesFinite) {
  const CarAsset& car = DefaultCar();
  for (const Eigen::Vector3f& v : car.mesh.vertices) ASSERT_TRUE(v.allFinite());
  const int num_vertices = static_cast<int>(car.mesh.vertices.size());
  for (const Eigen::Vector3i& tri : car.mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      ASSERT_GE(tri[k], 0);
      ASSERT_LT(tri[k], num_vertices);
    }
    const Eigen::Vector3d a = Vertex(car, tri[0]), b = Vertex(car, tri[1]), c = Vertex(car, tri[2]);
    ASSERT_GT(0.5 * (b - a).cross(c - a).norm(), 1e-10) << tri.transpose();
  }
}

TEST(Eav24GeneratorTest, TriangleCountIsModest) {
  const size_t n = DefaultCar().mesh.triangles.size();
  EXPECT_GE(n, 5000u);
  EXPECT_LE(n, 40000u);
}

TEST(Eav24GeneratorTest, KeypointsSitWhereTheDesignSays) {
  const CarAsset& car = DefaultCar();
  const Eav24Dimensions d;
  const double x_front_axle = 0.5 * d.length - d.front_overhang;
  const double x_rear_axle = x_front_axle - d.wheelbase;
  const auto& kp = car.keypoints;
  EXPECT_TRUE(kp[0].isApprox(Eigen::Vector3d(
      x_front_axle, 0.5 * (d.front_track + d.front_tyre_width), 0.5 * d.front_tyre_diameter)));
  EXPECT_TRUE(kp[2].isApprox(Eigen::Vector3d(x_rear_axle, 0.5 * (d.rear_track + d.rear_tyre_width),
                                             0.5 * d.rear_tyre_diameter)));
  EXPECT_NEAR(kp[4].y(), 0.0, 1e-12);
  EXPECT_NEAR(kp[4].z(), d.height, 1e-12);
  EXPECT_LT(kp[4].x(), 0.0);  // on the roll hoop, behind the cockpit
  EXPECT_NEAR(kp[5].x(), 0.5 * d.length, 1e-9);
  EXPECT_NEAR(kp[5].y(), 0.5 * d.front_wing_span, 1e-9);
  EXPECT_NEAR(kp[7].x(), -0.5 * d.length, 1e-9);
  EXPECT_NEAR(kp[7].y(), 0.5 * d.rear_wing_span, 1e-9);
  EXPECT_NEAR(kp[7].z(), d.rear_wing_top, 1e-9);
  for (const Eigen::Vector3d& p : kp) EXPECT_TRUE(CarBounds(car).exteriorDistance(p) < 1e-6);
}

TEST(Eav24GeneratorTest, KeypointsLieOnTheirParts) {
  const CarAsset& car = DefaultCar();
  const auto& parts = Eav24KeypointParts();
  for (int i = 0; i < kNumKeypoints; ++i) {
    SCOPED_TRACE(std::string(kKeypointNames[i]));
    const MeshPart* part = FindPart(car, parts[i]);
    ASSERT_NE(part, nullptr) << parts[i];
    EXPECT_LT(DistanceToPart(car, *part, car.keypoints[i]), 0.005);
  }
  EXPECT_EQ(parts[0], "hub_front_left");
  EXPECT_EQ(parts[4], "top_camera_housing");
  EXPECT_EQ(parts[5], "front_wing_endplate_left");
  EXPECT_EQ(parts[8], "rear_wing_endplate_right");
}

TEST(Eav24GeneratorTest, KeypointsAreMirrorImages) {
  const CarAsset& car = DefaultCar();
  for (int i = 0; i < kNumKeypoints; ++i) {
    SCOPED_TRACE(std::string(kKeypointNames[i]));
    const Eigen::Vector3d& p = car.keypoints[i];
    const Eigen::Vector3d& q = car.keypoints[kKeypointFlipIndex[i]];
    EXPECT_NEAR(p.x(), q.x(), 1e-9);
    EXPECT_NEAR(p.y(), -q.y(), 1e-9);
    EXPECT_NEAR(p.z(), q.z(), 1e-9);
    if (kKeypointFlipIndex[i] != i) {
      EXPECT_EQ(MirrorName(Eav24KeypointParts()[i]), Eav24KeypointParts()[kKeypointFlipIndex[i]]);
    }
  }
}

TEST(Eav24GeneratorTest, CarIsLeftRightSymmetric) {
  const CarAsset& car = DefaultCar();
  // Paired parts mirror each other; centre parts mirror themselves.
  for (const MeshPart& part : car.parts) {
    SCOPED_TRACE(part.name);
    const MeshPart* mirror = FindPart(car, MirrorName(part.name));
    ASSERT_NE(mirror, nullptr);
    EXPECT_EQ(mirror->num_triangles, part.num_triangles);
    EXPECT_EQ(mirror->material, part.material);
    const Eigen::AlignedBox3d a = PartBounds(car, part);
    const Eigen::AlignedBox3d b = PartBounds(car, *mirror);
    EXPECT_NEAR(a.min().x(), b.min().x(), 1e-6);
    EXPECT_NEAR(a.max().x(), b.max().x(), 1e-6);
    EXPECT_NEAR(a.min().y(), -b.max().y(), 1e-6);
    EXPECT_NEAR(a.max().y(), -b.min().y(), 1e-6);
    EXPECT_NEAR(a.min().z(), b.min().z(), 1e-6);
    EXPECT_NEAR(a.max().z(), b.max().z(), 1e-6);
  }
  // Every vertex has a mirror image among the vertices (hashed on a 1 mm grid).
  constexpr double kCell = 1e-3, kTolerance = 1e-5;
  auto cell = [&](const Eigen::Vector3d& p) {
    return Eigen::Vector3i(static_cast<int>(std::floor(p.x() / kCell)),
                           static_cast<int>(std::floor(p.y() / kCell)),
                           static_cast<int>(std::floor(p.z() / kCell)));
  };
  auto key = [](const Eigen::Vector3i& c) {
    return (static_cast<long long>(c.x()) * 73856093) ^ (static_cast<long long>(c.y()) * 19349663) ^
           (static_cast<long long>(c.z()) * 83492791);
  };
  std::unordered_multimap<long long, int> grid;
  for (int i = 0; i < static_cast<int>(car.mesh.vertices.size()); ++i) {
    grid.emplace(key(cell(Vertex(car, i))), i);
  }
  int unmatched = 0;
  for (int i = 0; i < static_cast<int>(car.mesh.vertices.size()); ++i) {
    Eigen::Vector3d m = Vertex(car, i);
    m.y() = -m.y();
    const Eigen::Vector3i c = cell(m);
    bool found = false;
    for (int dx = -1; dx <= 1 && !found; ++dx) {
      for (int dy = -1; dy <= 1 && !found; ++dy) {
        for (int dz = -1; dz <= 1 && !found; ++dz) {
          const auto range = grid.equal_range(key(c + Eigen::Vector3i(dx, dy, dz)));
          for (auto it = range.first; it != range.second && !found; ++it) {
            found = (Vertex(car, it->second) - m).norm() < kTolerance;
          }
        }
      }
    }
    if (!found) ++unmatched;
  }
  EXPECT_EQ(unmatched, 0);
}

TEST(Eav24GeneratorTest, IsDeterministic) {
  EXPECT_TRUE(BuildEav24() == BuildEav24());
  EXPECT_TRUE(BuildEav24() == DefaultCar());
}

TEST(Eav24GeneratorTest, FloorIsRakedBetweenTheRideHeights) {
  const CarAsset& car = DefaultCar();
  const Eav24Dimensions d;
  const double x_front_axle = 0.5 * d.length - d.front_overhang;
  const double x_rear_axle = x_front_axle - d.wheelbase;
  const MeshPart* floor = FindPart(car, "floor");
  ASSERT_NE(floor, nullptr);
  double z_front = 1e9, z_rear = 1e9;
  for (int v : PartVertices(car, *floor)) {
    const Eigen::Vector3d p = Vertex(car, v);
    if (std::abs(p.x() - x_front_axle) < 1e-5) z_front = std::min(z_front, p.z());
    if (std::abs(p.x() - x_rear_axle) < 1e-5) z_rear = std::min(z_rear, p.z());
  }
  EXPECT_NEAR(z_front, d.ride_height_front, 1e-6);
  EXPECT_NEAR(z_rear, d.ride_height_rear, 1e-6);
  const Eigen::AlignedBox3d box = PartBounds(car, *floor);
  EXPECT_NEAR(box.max().x(), x_front_axle, 1e-5);
  EXPECT_NEAR(box.min().x(), x_rear_axle, 1e-5);
}

TEST(Eav24GeneratorTest, WingsMatchTheirSpansAndHeights) {
  const CarAsset& car = DefaultCar();
  const Eav24Dimensions d;
  const Eigen::AlignedBox3d front = PartBounds(car, *FindPart(car, "front_wing_endplate_left"));
  EXPECT_NEAR(front.max().y(), 0.5 * d.front_wing_span, 1e-6);
  EXPECT_NEAR(front.max().x(), 0.5 * d.length, 1e-6);
  EXPECT_LT(front.max().z(), 0.35);  // a low front wing
  const Eigen::AlignedBox3d rear = PartBounds(car, *FindPart(car, "rear_wing_endplate_left"));
  EXPECT_NEAR(rear.max().y(), 0.5 * d.rear_wing_span, 1e-6);
  EXPECT_NEAR(rear.max().z(), d.rear_wing_top, 1e-6);
  EXPECT_NEAR(rear.min().x(), -0.5 * d.length, 1e-6);
  const Eigen::AlignedBox3d main_plane = PartBounds(car, *FindPart(car, "front_wing_main_plane"));
  EXPECT_NEAR(main_plane.sizes().y(), d.front_wing_span, 0.02);
}

TEST(Eav24GeneratorTest, AnotherWheelbaseStretchesTheCar) {
  Eav24Options options;
  options.dims.wheelbase = 3.0;
  options.dims.length = 5.118;  // same overhangs
  const CarAsset car = BuildEav24(options);
  const Eigen::AlignedBox3d box = CarBounds(car);
  EXPECT_NEAR(box.sizes().x(), 5.118, 0.01);
  EXPECT_NEAR(car.keypoints[0].x() - car.keypoints[2].x(), 3.0, 1e-9);
  EXPECT_NEAR(box.center().x(), 0.0, 1e-3);
}

TEST(Eav24GeneratorTest, ChecksRejectNonsense) {
  EXPECT_NO_THROW(Eav24Dimensions().Check());
  EXPECT_NO_THROW(Eav24Options().Check());
  auto dims_throw = [](auto edit) {
    Eav24Dimensions d;
    edit(d);
    EXPECT_THROW(d.Check(), std::invalid_argument);
  };
  dims_throw([](Eav24Dimensions& d) { d.length = -5.0; });
  dims_throw([](Eav24Dimensions& d) { d.wheelbase = 0.0; });
  dims_throw([](Eav24Dimensions& d) { d.front_tyre_width = std::nan(""); });
  dims_throw([](Eav24Dimensions& d) { d.front_track = 0.2; });  // narrower than the tyre
  dims_throw([](Eav24Dimensions& d) { d.front_wing_span = 2.5; });
  dims_throw([](Eav24Dimensions& d) { d.rear_wing_span = 2.0; });
  dims_throw([](Eav24Dimensions& d) { d.rear_wing_top = 1.2; });
  dims_throw([](Eav24Dimensions& d) { d.width = 2.2; });  // no longer over the rear tyres
  dims_throw([](Eav24Dimensions& d) { d.front_overhang = 4.0; });

  Eav24Options options;
  options.wheel_segments = 8;
  EXPECT_THROW(options.Check(), std::invalid_argument);
  EXPECT_THROW(BuildEav24(options), std::invalid_argument);
  options = Eav24Options();
  options.livery_primary = Eigen::Vector3f(2.0f, 0.0f, 0.0f);
  EXPECT_THROW(BuildEav24(options), std::invalid_argument);
}

TEST(Eav24GeneratorTest, PassesTheLoadersChecks) {
  CarAsset car = DefaultCar();
  EXPECT_NO_THROW(FinalizeCarAsset(car, "eav24"));
  EXPECT_EQ(car.dims, DefaultCar().dims);
  EXPECT_TRUE(car == DefaultCar());
}

// MeshBuilder primitives against closed-form volumes.

TEST(MeshBuilderTest, BoxCylinderAndAnnulusHaveTheirVolumes) {
  constexpr int kSegments = 20;
  const double polygon_factor = 0.5 * kSegments * std::sin(2.0 * std::numbers::pi / kSegments);
  MeshBuilder builder;
  builder.BeginPart("box", 0);
  builder.AddAlignedBox(Eigen::Vector3d(-1.0, 0.0, 0.5), Eigen::Vector3d(1.0, 0.5, 1.0));
  builder.BeginPart("cylinder", 0);
  builder.AddCylinder(Eigen::Vector3d(0.0, 0.0, 1.0), Eigen::Vector3d(1.0, 2.0, 0.5), 0.3, 0.4,
                      kSegments);
  builder.BeginPart("annulus", 0);
  builder.AddAnnulus(Eigen::Vector3d(2.0, 1.0, 0.31), Eigen::Vector3d::UnitY(), 0.2, 0.31, 0.1,
                     kSegments);
  builder.MirrorPartY("annulus", "annulus_mirrored");
  const BuiltMesh built = builder.Finish();
  ASSERT_EQ(built.parts.size(), 4u);
  const double expected[] = {2.0 * 0.5 * 0.5, polygon_factor * 0.09 * 0.8,
                             polygon_factor * (0.31 * 0.31 - 0.2 * 0.2) * 0.2,
                             polygon_factor * (0.31 * 0.31 - 0.2 * 0.2) * 0.2};
  for (size_t i = 0; i < built.parts.size(); ++i) {
    const MeshPart& part = built.parts[i];
    SCOPED_TRACE(part.name);
    EXPECT_EQ(CountEdgeDefects(built.mesh, part.first_triangle, part.num_triangles), 0);
    EXPECT_NEAR(SignedVolume(built.mesh, part.first_triangle, part.num_triangles), expected[i],
                1e-6);
  }
  EXPECT_EQ(built.parts[0].num_triangles, 12u);
  EXPECT_EQ(built.parts[2].num_triangles, 8u * kSegments);
  // Angle 0 of a horizontal axis points straight down: the annulus touches z = 0.
  float z_min = 1.0f;
  for (std::uint32_t t = built.parts[2].first_triangle;
       t < built.parts[2].first_triangle + built.parts[2].num_triangles; ++t) {
    for (int k = 0; k < 3; ++k) {
      z_min = std::min(z_min, built.mesh.vertices[built.mesh.triangles[t][k]].z());
    }
  }
  EXPECT_EQ(z_min, 0.0f);
}

TEST(MeshBuilderTest, TriangulatesNonConvexPolygons) {
  // An L-shape (area 3), clockwise.
  const std::vector<Eigen::Vector2d> polygon = {{0, 0}, {0, 2}, {1, 2}, {1, 1}, {2, 1}, {2, 0}};
  const std::vector<Eigen::Vector3i> triangles = TriangulatePolygon(polygon);
  ASSERT_EQ(triangles.size(), polygon.size() - 2);
  double area = 0.0;
  for (const Eigen::Vector3i& t : triangles) {
    const Eigen::Vector2d ab = polygon[t[1]] - polygon[t[0]];
    const Eigen::Vector2d ac = polygon[t[2]] - polygon[t[0]];
    const double signed_area = 0.5 * (ab.x() * ac.y() - ab.y() * ac.x());
    EXPECT_LT(signed_area, 0.0);  // the polygon's (clockwise) winding
    area += signed_area;
  }
  EXPECT_NEAR(area, -3.0, 1e-12);
  EXPECT_THROW(TriangulatePolygon({{0, 0}, {1, 1}}), std::logic_error);
}

TEST(MeshBuilderTest, TubesAndLoftsAreClosed) {
  MeshBuilder builder;
  builder.BeginPart("loop", 0);
  TubeOptions loop;
  loop.sides = 6;
  loop.closed_loop = true;
  loop.up = Eigen::Vector3d::UnitZ();
  builder.AddTube({{1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, -1, 0}}, 0.1, loop);
  builder.BeginPart("bent_tube", 0);
  const MeshBuilder::Mark mark = builder.CurrentMark();
  builder.AddTube({{0, 0.5, 0}, {0, 0.5, 1}, {1, 0.2, 1.2}}, 0.05, TubeOptions());
  builder.AddMirrorY(mark);
  builder.BeginPart("airfoil_like", 0);
  builder.AddExtrudedProfile({{0, 0}, {1, 0.05}, {0.5, 0.02}, {1, -0.02}}, Eigen::Vector3d::Zero(),
                             Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitZ(),
                             Eigen::Vector3d::UnitY(), -1.0, 1.0);
  EXPECT_THROW(builder.BeginPart("loop", 0), std::logic_error);
  const BuiltMesh built = builder.Finish();
  for (const MeshPart& part : built.parts) {
    SCOPED_TRACE(part.name);
    EXPECT_EQ(CountEdgeDefects(built.mesh, part.first_triangle, part.num_triangles), 0);
    EXPECT_GT(SignedVolume(built.mesh, part.first_triangle, part.num_triangles), 0.0);
  }
}

}  // namespace
}  // namespace sparksim
