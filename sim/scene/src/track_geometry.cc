#include "sparksim/scene/track_geometry.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <numbers>
#include <stdexcept>
#include <string>
#include <tuple>

namespace sparksim {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kBelowGround = 0.02;    // m: walls, embankments and curtains end this far down
constexpr double kMinArea = 1e-8;        // m^2: smaller triangles are dropped
constexpr double kSampleMerge = 1e-3;    // m: samples closer than this along s are merged
constexpr double kTecproGap = 0.02;      // m between blocks, rows and the wall
constexpr double kTecproSink = 0.03;     // m into the run-off
constexpr double kRailHeight = 0.31;     // m, one Armco W-beam
constexpr double kRailPitch = 0.35;      // m between the tops of neighbouring rails
constexpr double kRailThickness = 0.04;  // m
constexpr double kCable = 0.025;         // m, debris fence cable cross-section
constexpr double kCablePitch = 0.35;     // m between fence cables
constexpr double kPostSize = 0.1;        // m, fence and Armco posts
constexpr double kPostSink = 0.02;       // m, posts reach this far into what they stand on

// sRGB hex of a linear colour, for material names.
std::string HexOf(const Eigen::Vector3f& linear) {
  char buffer[8];
  int c[3];
  for (int i = 0; i < 3; ++i) {
    const double v = std::clamp(static_cast<double>(linear[i]), 0.0, 1.0);
    const double srgb = v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055;
    c[i] = static_cast<int>(std::lround(255.0 * srgb));
  }
  std::snprintf(buffer, sizeof(buffer), "%02x%02x%02x", c[0], c[1], c[2]);
  return buffer;
}

// Roughness and specular of each material role.
struct RoleFinish {
  float roughness;
  float specular;
};
RoleFinish FinishOf(const std::string& role) {
  static const std::map<std::string, RoleFinish> kFinish = {
      {"asphalt", {0.85f, 0.35f}},
      {"edge_line", {0.6f, 0.5f}},
      {"kerb", {0.55f, 0.5f}},
      {"runoff_grass", {0.95f, 0.2f}},
      {"runoff_asphalt", {0.85f, 0.35f}},
      {"runoff_painted_asphalt", {0.7f, 0.45f}},
      {"runoff_gravel", {1.0f, 0.2f}},
      {"ground", {0.95f, 0.2f}},
      {"wall", {0.85f, 0.3f}},
      {"tecpro", {0.45f, 0.5f}},
      {"armco", {0.35f, 1.0f}},
      {"fence", {0.5f, 0.6f}},
      {"grandstand", {0.6f, 0.4f}},
      {"roof", {0.5f, 0.5f}},
      {"structure", {0.6f, 0.5f}},
      {"gantry", {0.5f, 0.5f}},
      {"pole", {0.4f, 0.8f}},
      {"lamp", {0.3f, 0.5f}}};
  const auto it = kFinish.find(role);
  return it == kFinish.end() ? RoleFinish{0.8f, 0.5f} : it->second;
}

std::string RunoffRole(RunoffSurface surface) {
  switch (surface) {
    case RunoffSurface::kGrass:
      return "runoff_grass";
    case RunoffSurface::kAsphalt:
      return "runoff_asphalt";
    case RunoffSurface::kPaintedAsphalt:
      return "runoff_painted_asphalt";
    case RunoffSurface::kGravel:
      return "runoff_gravel";
  }
  return "runoff";
}

class MeshBuilder {
 public:
  int Material(const std::string& role, const Eigen::Vector3f& color) {
    const std::string name = role + "_" + HexOf(color);
    const auto it = material_index_.find(name);
    if (it != material_index_.end()) return it->second;
    const RoleFinish finish = FinishOf(role);
    const int index = static_cast<int>(out_.materials.size());
    if (index > std::numeric_limits<std::uint16_t>::max()) {
      throw std::length_error("too many scene materials");
    }
    out_.materials.push_back({name, color, finish.roughness, finish.specular});
    material_index_[name] = index;
    return index;
  }

  int AddVertex(const Eigen::Vector3d& p) {
    vertices_.push_back(p);
    out_.mesh.vertices.push_back(p.cast<float>());
    return static_cast<int>(vertices_.size()) - 1;
  }
  const Eigen::Vector3d& Vertex(int i) const { return vertices_[i]; }

  // Adds the triangle unless it is degenerate.
  void AddTriangle(int a, int b, int c, int material) {
    const Eigen::Vector3d n = (vertices_[b] - vertices_[a]).cross(vertices_[c] - vertices_[a]);
    if (0.5 * n.norm() < kMinArea) return;
    out_.mesh.triangles.emplace_back(a, b, c);
    out_.triangle_material.push_back(static_cast<std::uint16_t>(material));
  }
  // Quad a b c d in cyclic order, counter-clockwise seen from outside.
  void AddQuad(int a, int b, int c, int d, int material) {
    AddTriangle(a, b, c, material);
    AddTriangle(a, c, d, material);
  }
  // A planar quad given in cyclic order either way; its normal is made to point along
  // `facing`. The corners are taken by value: callers pass Vertex(i), which AddVertex's growth
  // of the vertex list would leave dangling (found by fuzzing: a rail's end cap).
  void AddQuadFacing(const Eigen::Vector3d p0, const Eigen::Vector3d p1, const Eigen::Vector3d p2,
                     const Eigen::Vector3d p3, const Eigen::Vector3d& facing, int material) {
    const Eigen::Vector3d n = (p2 - p0).cross(p3 - p1);
    const int a = AddVertex(p0), b = AddVertex(p1), c = AddVertex(p2), d = AddVertex(p3);
    if (n.dot(facing) >= 0.0) {
      AddQuad(a, b, c, d, material);
    } else {
      AddQuad(a, d, c, b, material);
    }
  }
  // A box spanning [lo, hi] along the unit axes (ax, ay, az) from `origin`.
  void AddBox(const Eigen::Vector3d& origin, const Eigen::Vector3d& ax, const Eigen::Vector3d& ay,
              const Eigen::Vector3d& az, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
              int material) {
    auto corner = [&](int i) {
      return Eigen::Vector3d(origin + ((i & 1) ? hi.x() : lo.x()) * ax +
                             ((i & 2) ? hi.y() : lo.y()) * ay + ((i & 4) ? hi.z() : lo.z()) * az);
    };
    Eigen::Vector3d c[8];
    for (int i = 0; i < 8; ++i) c[i] = corner(i);
    AddQuadFacing(c[0], c[2], c[6], c[4], -ax, material);
    AddQuadFacing(c[1], c[3], c[7], c[5], ax, material);
    AddQuadFacing(c[0], c[1], c[5], c[4], -ay, material);
    AddQuadFacing(c[2], c[3], c[7], c[6], ay, material);
    AddQuadFacing(c[0], c[1], c[3], c[2], -az, material);
    AddQuadFacing(c[4], c[5], c[7], c[6], az, material);
  }
  // A vertical prism with `sides` sides of circumradius `radius` from z0 to z1.
  void AddPrism(const Eigen::Vector2d& centre, double radius, double z0, double z1, int sides,
                int material) {
    std::vector<int> bottom, top;
    for (int k = 0; k < sides; ++k) {
      const double a = 2.0 * kPi * k / sides;
      const Eigen::Vector2d p = centre + radius * Eigen::Vector2d(std::cos(a), std::sin(a));
      bottom.push_back(AddVertex({p.x(), p.y(), z0}));
      top.push_back(AddVertex({p.x(), p.y(), z1}));
    }
    for (int k = 0; k < sides; ++k) {
      const int next = (k + 1) % sides;
      AddQuad(bottom[k], bottom[next], top[next], top[k], material);  // counter-clockwise
    }
    for (int k = 1; k + 1 < sides; ++k) {
      AddTriangle(top[0], top[k], top[k + 1], material);
      AddTriangle(bottom[0], bottom[k + 1], bottom[k], material);
    }
  }

  StaticGeometry Take() { return std::move(out_); }
  const std::vector<Eigen::Vector3d>& vertices() const { return vertices_; }

 private:
  StaticGeometry out_;
  std::vector<Eigen::Vector3d> vertices_;  // double copies, for exact normals
  std::map<std::string, int> material_index_;
};

// ---------------------------------------------------------------------------------------------
// Cross-section profiles.

enum class PointKind {
  kFixed,       // (d, h) in the track frame
  kToGround,    // d in the track frame, h chosen to reach below the ground plane
  kEmbankment,  // outward from the previous point, horizontally, down below the ground plane
};

struct ProfilePoint {
  double u = 0.0;  // m beyond the track edge
  double h = 0.0;  // m above the surface (kFixed)
  PointKind kind = PointKind::kFixed;

  bool operator==(const ProfilePoint&) const = default;
};

// One side, from the track edge (u = 0, h = 0) outward. Edge k joins points k and k + 1.
struct SideProfile {
  std::vector<ProfilePoint> points;
  std::vector<int> material;      // per edge
  std::vector<int> material_alt;  // per edge: the alternate stripes (== material if plain)
  std::vector<double> stripe;     // per edge: stripe length, 0 when plain
};

struct Materials {
  int asphalt = 0;
  int edge_line = 0;
  int ground = 0;
};

SideProfile BuildSideProfile(const SideLayout& layout, const TrackGeometryOptions& options,
                             const Materials& materials, MeshBuilder& mesh) {
  SideProfile p;
  p.points.push_back({0.0, 0.0, PointKind::kFixed});
  auto add = [&](ProfilePoint point, int material, int alt = -1, double stripe = 0.0) {
    p.points.push_back(point);
    p.material.push_back(material);
    p.material_alt.push_back(alt < 0 ? material : alt);
    p.stripe.push_back(stripe);
  };
  const Kerb& kerb = layout.kerb;
  if (kerb.width > 0.0) {
    const int a = mesh.Material("kerb", kerb.color_a), b = mesh.Material("kerb", kerb.color_b);
    if (kerb.height > 0.0) {
      add({0.4 * kerb.width, kerb.height}, a, b, kerb.stripe_length);
      add({kerb.width, kerb.height}, a, b, kerb.stripe_length);
    }
    add({kerb.width, 0.0}, a, b, kerb.stripe_length);
  }
  double u = kerb.width;
  for (const RunoffBand& band : layout.runoff) {
    u += band.width;
    add({u, 0.0}, mesh.Material(RunoffRole(band.surface), band.color));
  }
  const Barrier& barrier = layout.barrier;
  switch (barrier.type) {
    case BarrierType::kWall:
    case BarrierType::kTecpro: {
      const int wall = mesh.Material("wall", barrier.color);
      add({u, barrier.height}, wall);
      add({u + barrier.thickness, barrier.height}, wall);
      add({u + barrier.thickness, 0.0, PointKind::kToGround}, wall);
      break;
    }
    case BarrierType::kArmco:
    case BarrierType::kFence:
      add({u + kBarrierVergeWidth, 0.0}, materials.ground);
      add({u + kBarrierVergeWidth, 0.0, PointKind::kEmbankment}, materials.ground);
      break;
    case BarrierType::kNone:
      add({u, 0.0, PointKind::kEmbankment}, materials.ground);
      break;
  }
  return p;
}

// Evaluates profile points in the world. Shared by the sweep and the curtains, so that the
// same point always gets bit-identical coordinates.
class ProfileEvaluator {
 public:
  ProfileEvaluator(const Track& track, double ground_z, const TrackGeometryOptions& options)
      : track_(track), ground_z_(ground_z), options_(options) {}

  // World points of a side profile at s; `side` is +1 (left) or -1 (right); embankments reach
  // at most `max_run` m outward.
  std::vector<Eigen::Vector3d> Side(const SideProfile& profile, int side, double s,
                                    double max_run) const {
    const Eigen::Isometry3d pose = track_.WorldFromTrack(s);
    const Eigen::Vector3d c = pose.translation();
    const Eigen::Vector3d y = pose.linear().col(1), z = pose.linear().col(2);
    const double bottom = ground_z_ - kBelowGround;
    std::vector<Eigen::Vector3d> out;
    for (const ProfilePoint& point : profile.points) {
      const double d = side * (track_.half_width() + point.u);
      const Eigen::Vector3d base = c + d * y;
      switch (point.kind) {
        case PointKind::kFixed:
          out.push_back(base + point.h * z);
          break;
        case PointKind::kToGround:
          out.push_back(base + ((bottom - base.z()) / z.z()) * z);
          break;
        case PointKind::kEmbankment: {
          const Eigen::Vector3d& top = out.back();
          Eigen::Vector2d outward = side * y.head<2>();
          outward.normalize();
          const double run = std::clamp((top.z() - bottom) * options_.embankment_run, 0.05,
                                        std::max(0.05, max_run));
          out.push_back({top.x() + run * outward.x(), top.y() + run * outward.y(), bottom});
          break;
        }
      }
    }
    return out;
  }

  // Road points from the right edge to the left edge at s (edge lines included).
  std::vector<Eigen::Vector3d> Road(double s, double line_width) const {
    const Eigen::Isometry3d pose = track_.WorldFromTrack(s);
    const Eigen::Vector3d c = pose.translation();
    const Eigen::Vector3d y = pose.linear().col(1);
    const double hw = track_.half_width();
    std::vector<double> ds = {-hw};
    if (line_width > 0.0) {
      ds.push_back(-(hw - line_width));
      ds.push_back(hw - line_width);
    }
    ds.push_back(hw);
    std::vector<Eigen::Vector3d> out;
    for (double d : ds) out.push_back(c + d * y);
    return out;
  }

 private:
  const Track& track_;
  double ground_z_;
  const TrackGeometryOptions& options_;
};

// Largest outward run of an embankment on `side` of segment `index`: on the inside of an arc
// it must stay well clear of the centre.
double MaxEmbankmentRun(const Scene& scene, int index, int side) {
  const TrackSegment& seg = scene.track.segments()[index];
  if (seg.type != SegmentType::kArc) return std::numeric_limits<double>::infinity();
  const bool inside = (seg.angle > 0.0) == (side > 0);
  if (!inside) return std::numeric_limits<double>::infinity();
  const SideLayout& layout = side > 0 ? scene.roadside[index].left : scene.roadside[index].right;
  return 0.5 * (seg.radius - scene.track.half_width() - layout.Extent());
}

// ---------------------------------------------------------------------------------------------
// Sampling along s.

// Samples of segment `index` on [StartS(index), StartS(index + 1)]: the ends, uniform steps
// short enough for the chord error, bank/grade transitions and (with `stripes`) kerb stripes.
std::vector<double> SegmentSamples(const Scene& scene, int index, bool stripes,
                                   const TrackGeometryOptions& options) {
  const Track& track = scene.track;
  const TrackSegment& seg = track.segments()[index];
  const int n_segments = static_cast<int>(track.segments().size());
  const double s0 = track.StartS(index), s1 = track.StartS(index + 1);
  const Roadside& roadside = scene.roadside[index];
  double step = options.max_step_m;
  if (seg.type == SegmentType::kArc) {
    const double extent = track.half_width() +
                          std::max(roadside.left.Extent(), roadside.right.Extent()) +
                          10.0;  // embankments
    const double outer = seg.radius + extent;
    const double dtheta = 2.0 * std::acos(1.0 - options.max_chord_error_m / outer);
    step = std::min(step, dtheta * seg.radius);
  }
  std::vector<double> samples;
  const int n = std::max(1, static_cast<int>(std::ceil((s1 - s0) / step - 1e-9)));
  for (int k = 0; k <= n; ++k) samples.push_back(s0 + (s1 - s0) * k / n);

  // Bank and grade transitions around the joins with the neighbours.
  auto transition = [&](int a, int b, double join) {
    const TrackSegment& sa = track.segments()[a];
    const TrackSegment& sb = track.segments()[b];
    if (sa.bank == sb.bank && sa.grade == sb.grade) return;
    const double w = std::min({0.5 * track.transition_m(), 0.5 * sa.length, 0.5 * sb.length});
    const double lo = std::max(s0, join - w), hi = std::min(s1, join + w);
    for (double s = lo; s < hi; s += options.transition_step_m) samples.push_back(s);
    if (hi > lo) samples.push_back(hi);
  };
  if (index > 0) transition(index - 1, index, s0);
  if (index + 1 < n_segments) transition(index, index + 1, s1);
  if (track.closed() && n_segments > 1) {
    if (index == 0) transition(n_segments - 1, 0, s0);
    if (index == n_segments - 1) transition(index, 0, s1);
  }

  if (stripes) {
    for (const SideLayout* side : {&roadside.left, &roadside.right}) {
      if (side->kerb.width <= 0.0) continue;
      const double l = side->kerb.stripe_length;
      for (double k = std::ceil(s0 / l); k * l < s1; k += 1.0) samples.push_back(k * l);
    }
  }

  std::sort(samples.begin(), samples.end());
  std::vector<double> out = {s0};
  for (double s : samples) {
    if (s <= s0 || s >= s1) continue;
    if (s - out.back() < kSampleMerge || s1 - s < kSampleMerge) continue;
    out.push_back(s);
  }
  out.push_back(s1);
  return out;
}

// ---------------------------------------------------------------------------------------------
// The swept surface.

class SurfaceBuilder {
 public:
  SurfaceBuilder(const Scene& scene, const TrackGeometryOptions& options, double ground_z,
                 const Materials& materials, MeshBuilder& mesh)
      : scene_(scene),
        options_(options),
        materials_(materials),
        mesh_(mesh),
        eval_(scene.track, ground_z, options),
        ground_z_(ground_z) {
    for (const Roadside& roadside : scene.roadside) {
      left_.push_back(BuildSideProfile(roadside.left, options, materials, mesh));
      right_.push_back(BuildSideProfile(roadside.right, options, materials, mesh));
    }
  }

  // Cross-section points at s of segment `index`, right to left.
  std::vector<Eigen::Vector3d> Points(int index, double s) const {
    const std::vector<Eigen::Vector3d> right =
        eval_.Side(right_[index], -1, s, MaxEmbankmentRun(scene_, index, -1));
    const std::vector<Eigen::Vector3d> left =
        eval_.Side(left_[index], 1, s, MaxEmbankmentRun(scene_, index, 1));
    const std::vector<Eigen::Vector3d> road = eval_.Road(s, scene_.edge_line_width);
    std::vector<Eigen::Vector3d> out(right.rbegin(), right.rend() - 1);  // without the edge
    out.insert(out.end(), road.begin(), road.end());
    out.insert(out.end(), left.begin() + 1, left.end());
    return out;
  }

  // Material of each cross-section edge for the interval whose middle is `mid_s`.
  std::vector<int> EdgeMaterials(int index, double mid_s) const {
    auto pick = [&](const SideProfile& p, int k) {
      if (p.stripe[k] <= 0.0) return p.material[k];
      const long stripe = static_cast<long>(std::floor(mid_s / p.stripe[k]));
      return stripe % 2 == 0 ? p.material[k] : p.material_alt[k];
    };
    std::vector<int> out;
    const SideProfile& right = right_[index];
    for (int k = static_cast<int>(right.material.size()) - 1; k >= 0; --k) {
      out.push_back(pick(right, k));
    }
    if (scene_.edge_line_width > 0.0) {
      out.push_back(materials_.edge_line);
      out.push_back(materials_.asphalt);
      out.push_back(materials_.edge_line);
    } else {
      out.push_back(materials_.asphalt);
    }
    const SideProfile& left = left_[index];
    for (std::size_t k = 0; k < left.material.size(); ++k) out.push_back(pick(left, k));
    return out;
  }

  void Sweep(int index) {
    const std::vector<double> samples = SegmentSamples(scene_, index, true, options_);
    std::vector<int> previous;
    for (std::size_t j = 0; j < samples.size(); ++j) {
      std::vector<int> row;
      for (const Eigen::Vector3d& p : Points(index, samples[j])) row.push_back(mesh_.AddVertex(p));
      if (j > 0) {
        const std::vector<int> materials =
            EdgeMaterials(index, 0.5 * (samples[j - 1] + samples[j]));
        for (std::size_t k = 0; k + 1 < row.size(); ++k) {
          // Profile edges run right to left (clockwise in the (d, h) plane), so this order is
          // counter-clockwise seen from outside.
          mesh_.AddQuad(previous[k], row[k], row[k + 1], previous[k + 1], materials[k]);
        }
      }
      previous = std::move(row);
    }
  }

  // Closes the surface down to the ground below the polyline `points`, facing `facing`.
  void Curtain(const std::vector<Eigen::Vector3d>& points, const Eigen::Vector3d& facing,
               int material) {
    const double bottom = ground_z_ - kBelowGround;
    for (std::size_t k = 0; k + 1 < points.size(); ++k) {
      const Eigen::Vector3d& a = points[k];
      const Eigen::Vector3d& b = points[k + 1];
      if (a.z() <= bottom + 1e-9 && b.z() <= bottom + 1e-9) continue;
      const Eigen::Vector3d ga(a.x(), a.y(), std::min(bottom, a.z()));
      const Eigen::Vector3d gb(b.x(), b.y(), std::min(bottom, b.z()));
      mesh_.AddQuadFacing(a, b, gb, ga, facing, material);
    }
  }

  // Curtains where the cross-section changes between segment `a` (ending at s) and `b`
  // (starting at s): under the part of each side's polyline that differs. Where both
  // curtains cover the same area they lie back to back below the surface, out of sight.
  void Join(int a, int b, double s) {
    const Eigen::Vector3d tangent = scene_.track.WorldFromTrack(s).linear().col(0);
    for (int side : {1, -1}) {
      const std::vector<Eigen::Vector3d> wa =
          eval_.Side(side > 0 ? left_[a] : right_[a], side, s, MaxEmbankmentRun(scene_, a, side));
      const std::vector<Eigen::Vector3d> wb =
          eval_.Side(side > 0 ? left_[b] : right_[b], side, s, MaxEmbankmentRun(scene_, b, side));
      // Shared leading points (the track edge at least) and shared trailing points (e.g. the
      // same wall behind a different kerb) need no curtain.
      std::size_t head = 1;
      while (head < wa.size() && head < wb.size() && wa[head] == wb[head]) ++head;
      if (head == wa.size() && head == wb.size()) continue;
      std::size_t tail = 0;
      while (tail + head < wa.size() && tail + head < wb.size() &&
             wa[wa.size() - 1 - tail] == wb[wb.size() - 1 - tail]) {
        ++tail;
      }
      const std::size_t end_a = wa.size() - (tail > 0 ? tail - 1 : 0);
      const std::size_t end_b = wb.size() - (tail > 0 ? tail - 1 : 0);
      Curtain({wa.begin() + (head - 1), wa.begin() + end_a}, tangent, materials_.ground);
      Curtain({wb.begin() + (head - 1), wb.begin() + end_b}, -tangent, materials_.ground);
    }
  }

  // Curtain across the whole cross-section at an open end.
  void End(int index, double s, double direction) {
    const Eigen::Vector3d tangent = scene_.track.WorldFromTrack(s).linear().col(0);
    Curtain(Points(index, s), direction * tangent, materials_.ground);
  }

 private:
  const Scene& scene_;
  const TrackGeometryOptions& options_;
  const Materials& materials_;
  MeshBuilder& mesh_;
  ProfileEvaluator eval_;
  double ground_z_;
  std::vector<SideProfile> left_, right_;
};

// Lowest point of the road, kerbs and run-off over the whole track.
double LowestSurfaceZ(const Scene& scene, const TrackGeometryOptions& options) {
  const Track& track = scene.track;
  double lowest = std::numeric_limits<double>::infinity();
  for (int i = 0; i < static_cast<int>(track.segments().size()); ++i) {
    const Roadside& r = scene.roadside[i];
    auto reach = [&](const SideLayout& side) {
      return side.BarrierOffset() +
             (side.barrier.type == BarrierType::kArmco || side.barrier.type == BarrierType::kFence
                  ? kBarrierVergeWidth
                  : 0.0);
    };
    const double d_left = track.half_width() + reach(r.left);
    const double d_right = -(track.half_width() + reach(r.right));
    for (double s : SegmentSamples(scene, i, false, options)) {
      lowest =
          std::min({lowest, track.WorldPoint(s, d_left).z(), track.WorldPoint(s, d_right).z()});
    }
  }
  return lowest;
}

// ---------------------------------------------------------------------------------------------
// Barriers: runs of equal barriers along a side.

struct BarrierRun {
  int side = 1;
  std::vector<int> segments;  // in order along s
  double s0 = 0.0;            // unwrapped start
  double s1 = 0.0;            // unwrapped end (may exceed length() on a closed track)
  bool ring = false;          // the whole loop of a closed track
  Barrier barrier;
  double offset = 0.0;  // track edge to the barrier face, m
};

std::vector<BarrierRun> BarrierRuns(const Scene& scene, int side) {
  const Track& track = scene.track;
  const int n = static_cast<int>(track.segments().size());
  auto layout = [&](int i) -> const SideLayout& {
    return side > 0 ? scene.roadside[i].left : scene.roadside[i].right;
  };
  auto same = [&](int i, int j) {
    return layout(i).barrier == layout(j).barrier &&
           layout(i).BarrierOffset() == layout(j).BarrierOffset();
  };
  std::vector<BarrierRun> runs;
  for (int i = 0; i < n; ++i) {
    if (!runs.empty() && same(runs.back().segments.back(), i)) {
      runs.back().segments.push_back(i);
      runs.back().s1 = track.StartS(i + 1);
      continue;
    }
    BarrierRun run;
    run.side = side;
    run.segments = {i};
    run.s0 = track.StartS(i);
    run.s1 = track.StartS(i + 1);
    run.barrier = layout(i).barrier;
    run.offset = layout(i).BarrierOffset();
    runs.push_back(run);
  }
  if (track.closed()) {
    if (runs.size() == 1) {
      runs[0].ring = true;
    } else if (same(n - 1, 0)) {
      // The last run continues into the first across s = 0.
      BarrierRun& last = runs.back();
      for (int i : runs.front().segments) last.segments.push_back(i);
      last.s1 = runs.front().s1 + track.length();
      runs.erase(runs.begin());
    }
  }
  std::erase_if(runs, [](const BarrierRun& r) {
    return r.barrier.type == BarrierType::kNone ||
           (r.barrier.type == BarrierType::kWall && r.barrier.fence_height <= 0.0);
  });
  return runs;
}

class BarrierBuilder {
 public:
  BarrierBuilder(const Scene& scene, const TrackGeometryOptions& options, MeshBuilder& mesh)
      : scene_(scene), options_(options), mesh_(mesh) {}

  void Build(const BarrierRun& run) {
    const Barrier& b = run.barrier;
    samples_ = RunSamples(run);
    switch (b.type) {
      case BarrierType::kWall:
      case BarrierType::kTecpro:
        if (b.type == BarrierType::kTecpro) Blocks(run);
        if (b.fence_height > 0.0) {
          Fence(run, run.offset + 0.5 * b.thickness, b.height, b.height + b.fence_height,
                mesh_.Material("fence", ParseColor("dark_grey")), 3.0);
        }
        break;
      case BarrierType::kArmco:
        Armco(run);
        break;
      case BarrierType::kFence:
        Fence(run, run.offset + 0.5 * kBarrierVergeWidth, 0.0, b.height,
              mesh_.Material("fence", b.color), b.post_spacing);
        break;
      case BarrierType::kNone:
        break;
    }
  }

 private:
  std::vector<double> RunSamples(const BarrierRun& run) const {
    std::vector<double> out;
    double shift = 0.0;
    int previous = -1;
    for (int i : run.segments) {
      if (previous >= 0 && i < previous) shift += scene_.track.length();
      previous = i;
      for (double s : SegmentSamples(scene_, i, false, options_)) {
        if (!out.empty() && s + shift <= out.back() + kSampleMerge) continue;
        out.push_back(s + shift);
      }
    }
    return out;
  }

  // Swept box from u0 to u1 beyond the track edge and h0 to h1 above the surface, along the
  // whole run, capped at its ends unless it is a ring.
  void Rail(const BarrierRun& run, double u0, double u1, double h0, double h1, int material) {
    const Track& track = scene_.track;
    const double hw = track.half_width();
    const double da = run.side * (hw + u0), db = run.side * (hw + u1);
    const double dlo = std::min(da, db), dhi = std::max(da, db);
    // Clockwise in the (d, h) plane.
    const std::array<Eigen::Vector2d, 4> corners = {
        Eigen::Vector2d(dlo, h0), {dlo, h1}, {dhi, h1}, {dhi, h0}};
    std::vector<std::array<int, 4>> rows;
    for (double s : samples_) {
      const Eigen::Isometry3d pose = track.WorldFromTrack(s);
      std::array<int, 4> row;
      for (int k = 0; k < 4; ++k) {
        row[k] = mesh_.AddVertex(pose.translation() + corners[k].x() * pose.linear().col(1) +
                                 corners[k].y() * pose.linear().col(2));
      }
      rows.push_back(row);
    }
    for (std::size_t j = 1; j < rows.size(); ++j) {
      for (int k = 0; k < 4; ++k) {
        const int next = (k + 1) % 4;
        mesh_.AddQuad(rows[j - 1][k], rows[j][k], rows[j][next], rows[j - 1][next], material);
      }
    }
    if (run.ring) return;
    for (const auto& [row, s, direction] : {std::tuple{rows.front(), samples_.front(), -1.0},
                                            std::tuple{rows.back(), samples_.back(), 1.0}}) {
      const Eigen::Vector3d facing = direction * track.WorldFromTrack(s).linear().col(0);
      mesh_.AddQuadFacing(mesh_.Vertex(row[0]), mesh_.Vertex(row[1]), mesh_.Vertex(row[2]),
                          mesh_.Vertex(row[3]), facing, material);
    }
  }

  // A box in the track frame at (s, d): [-half_length, half_length] along the tangent,
  // [d0, d1] across, [h0, h1] along the normal.
  void TrackBox(double s, double half_length, double d0, double d1, double h0, double h1,
                int material) {
    const double dc = 0.5 * (d0 + d1);
    const Eigen::Isometry3d pose = scene_.track.WorldFromTrack(s, dc);
    const Eigen::Matrix3d& r = pose.linear();
    mesh_.AddBox(pose.translation(), r.col(0), r.col(1), r.col(2),
                 {-half_length, -0.5 * std::abs(d1 - d0), h0},
                 {half_length, 0.5 * std::abs(d1 - d0), h1}, material);
  }

  // Positions along the run every `spacing`, centred, at least one.
  std::vector<double> Stations(const BarrierRun& run, double spacing) const {
    const double length = run.s1 - run.s0;
    const int count = run.ring ? std::max(1, static_cast<int>(std::round(length / spacing)))
                               : std::max(1, static_cast<int>(std::floor(length / spacing)) + 1);
    std::vector<double> out;
    if (run.ring) {
      for (int k = 0; k < count; ++k) out.push_back(run.s0 + length * k / count);
    } else {
      const double used = spacing * (count - 1);
      const double first = run.s0 + 0.5 * (length - used);
      for (int k = 0; k < count; ++k) out.push_back(std::min(run.s1, first + spacing * k));
    }
    return out;
  }

  double D(const BarrierRun& run, double u) const {
    return run.side * (scene_.track.half_width() + u);
  }

  void Blocks(const BarrierRun& run) {
    const Barrier& b = run.barrier;
    std::vector<int> materials;
    for (const Eigen::Vector3f& c : b.block_colors)
      materials.push_back(mesh_.Material("tecpro", c));
    const double pitch = kTecproBlockLength + kTecproGap;
    const double length = run.s1 - run.s0;
    const int count = static_cast<int>(std::floor((length + kTecproGap) / pitch));
    const double first = run.s0 + 0.5 * (length - (count * pitch - kTecproGap));
    for (int row = 0; row < b.rows; ++row) {
      const double back = run.offset - kTecproGap - row * (kTecproBlockDepth + kTecproGap);
      const double front = back - kTecproBlockDepth;
      for (int k = 0; k < count; ++k) {
        const double s = first + k * pitch + 0.5 * kTecproBlockLength;
        const int material = materials[(k + row) % materials.size()];
        TrackBox(s, 0.5 * kTecproBlockLength, D(run, front), D(run, back), -kTecproSink,
                 kTecproBlockHeight, material);
      }
    }
  }

  void Armco(const BarrierRun& run) {
    const Barrier& b = run.barrier;
    const int steel = mesh_.Material("armco", b.color);
    const double face = run.offset + 0.05;
    for (int i = 0; i < b.rails; ++i) {
      const double top = b.height - i * kRailPitch;
      Rail(run, face, face + kRailThickness, top - kRailHeight, top, steel);
    }
    const double post0 = face + kRailThickness + 0.01;
    for (double s : Stations(run, b.post_spacing)) {
      TrackBox(s, 0.5 * kPostSize, D(run, post0), D(run, post0 + 0.15), -kPostSink, b.height - 0.05,
               steel);
    }
  }

  // Debris fence centred at u (posts), cables in front of the posts from h0 to h1.
  void Fence(const BarrierRun& run, double u, double h0, double h1, int material,
             double post_spacing) {
    for (double s : Stations(run, post_spacing)) {
      TrackBox(s, 0.5 * kPostSize, D(run, u - 0.5 * kPostSize), D(run, u + 0.5 * kPostSize),
               h0 - kPostSink, h1, material);
    }
    const double cable_u1 = u - 0.5 * kPostSize - 0.01, cable_u0 = cable_u1 - kCable;
    for (double h = h0 + 0.25; h + kCable < h1 - 0.1; h += kCablePitch) {
      Rail(run, cable_u0, cable_u1, h, h + kCable, material);
    }
    // Top rail, in front of the post tops.
    Rail(run, cable_u1 - 0.06, cable_u1, h1 - 0.06, h1 - 0.01, material);
  }

  const Scene& scene_;
  const TrackGeometryOptions& options_;
  MeshBuilder& mesh_;
  std::vector<double> samples_;
};

// ---------------------------------------------------------------------------------------------
// Props.

// Horizontal tangent and left normal at s.
void HorizontalAxes(const Track& track, double s, Eigen::Vector3d& tangent, Eigen::Vector3d& left) {
  const double h = track.Heading(s);
  tangent = {std::cos(h), std::sin(h), 0.0};
  left = {-std::sin(h), std::cos(h), 0.0};
}

// A light pole of a row: its foot on the ground's plane (z = 0), the horizontal tangent, the
// horizontal direction towards the track, and the top's height.
struct PoleFrame {
  Eigen::Vector3d base, tangent, in;
  double top = 0.0;
};

// Every pole of a row, in order along s (then left before right).
template <typename Visit>
void ForEachPole(const Scene& scene, const LightPoles& p, Visit&& visit) {
  for (double s = p.from_s; s <= p.to_s + 1e-9; s += p.spacing) {
    // Once round a closed track is enough: s = length is s = 0 again.
    if (scene.track.closed() && s >= p.from_s + scene.track.length() - 1e-6) break;
    Eigen::Vector3d t, n;
    HorizontalAxes(scene.track, s, t, n);
    const Eigen::Vector3d c = scene.track.Centreline(s);
    for (int side : {1, -1}) {
      if ((side > 0 && !p.left) || (side < 0 && !p.right)) continue;
      PoleFrame f;
      f.base =
          Eigen::Vector3d(c.x(), c.y(), 0.0) + side * (scene.track.half_width() + p.distance) * n;
      f.tangent = t;
      f.in = -side * n;
      f.top = c.z() + p.height;
      visit(f);
    }
  }
}

// The lamp head on a pole's arm, in the pole's frame (tangent, in, up): along the tangent,
// towards the track from the pole, and its bottom and top below the pole's top.
constexpr double kLampHalfLength = 0.45, kLampNear = 1.6, kLampFar = 2.3;
constexpr double kLampBottom = 0.3, kLampTop = 0.1;
// Night: a head's floodlights stand this far under its bottom face, and are fanned this far
// apart about the vertical (rad).
constexpr double kFloodlightBelow = 0.02;
constexpr double kLampFan = 25.0 * std::numbers::pi / 180.0;

class PropBuilder {
 public:
  PropBuilder(const Scene& scene, const TrackGeometryOptions& options, double ground_z,
              MeshBuilder& mesh)
      : scene_(scene), options_(options), bottom_(ground_z - kBelowGround), mesh_(mesh) {}

  void Axes(double s, Eigen::Vector3d& tangent, Eigen::Vector3d& left) const {
    HorizontalAxes(scene_.track, s, tangent, left);
  }

  void Grandstand(const sparksim::Grandstand& g) {
    Eigen::Vector3d t, n;
    Axes(g.s, t, n);
    const Eigen::Vector3d c = scene_.track.Centreline(g.s);
    const Eigen::Vector3d out = g.side * n;  // away from the track
    const Eigen::Vector3d front =
        Eigen::Vector3d(c.x(), c.y(), bottom_) + (scene_.track.half_width() + g.distance) * out;
    const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
    const int seats = mesh_.Material("grandstand", g.color);
    const int structure = mesh_.Material("structure", ParseColor("light_grey"));
    const int roof = mesh_.Material("roof", ParseColor("white"));
    const double first = (c.z() - bottom_) + 1.2;  // first row above the track and its wall
    const double half = 0.5 * g.length;
    auto at = [&](double x, double a, double z) {
      return Eigen::Vector3d(front + x * t + a * out + z * up);
    };
    const double depth = g.rows * g.row_depth;
    auto row_top = [&](int k) { return first + k * g.row_rise; };  // top of row k
    // Stepped profile in (a, z): riser then tread per row, the back, the bottom.
    for (int k = 0; k < g.rows; ++k) {
      const double a0 = k * g.row_depth, a1 = (k + 1) * g.row_depth;
      const double z_below = k == 0 ? 0.0 : row_top(k - 1);
      // Riser (facing the track), tread (facing up).
      mesh_.AddQuadFacing(at(-half, a0, z_below), at(half, a0, z_below), at(half, a0, row_top(k)),
                          at(-half, a0, row_top(k)), -out, seats);
      mesh_.AddQuadFacing(at(-half, a0, row_top(k)), at(half, a0, row_top(k)),
                          at(half, a1, row_top(k)), at(-half, a1, row_top(k)), up, seats);
      // End caps, one column per row.
      for (double x : {-half, half}) {
        mesh_.AddQuadFacing(at(x, a0, 0.0), at(x, a1, 0.0), at(x, a1, row_top(k)),
                            at(x, a0, row_top(k)), x < 0 ? -t : t, structure);
      }
    }
    const double top = row_top(g.rows - 1);
    mesh_.AddQuadFacing(at(-half, depth, 0.0), at(half, depth, 0.0), at(half, depth, top),
                        at(-half, depth, top), out, structure);
    mesh_.AddQuadFacing(at(-half, 0.0, 0.0), at(half, 0.0, 0.0), at(half, depth, 0.0),
                        at(-half, depth, 0.0), -up, structure);
    if (!g.roof) return;
    const double roof_z = top + 3.0;
    const int posts = std::max(2, static_cast<int>(std::ceil(g.length / 12.0)) + 1);
    for (int k = 0; k < posts; ++k) {
      const double x = -half + 0.3 + (g.length - 0.6) * k / (posts - 1);
      mesh_.AddBox(front, t, out, up, {x - 0.15, depth - 0.45, top - 0.05},
                   {x + 0.15, depth - 0.15, roof_z + 0.05}, structure);
    }
    mesh_.AddBox(front, t, out, up, {-half - 0.5, 0.35 * depth - 1.0, roof_z},
                 {half + 0.5, depth + 0.5, roof_z + 0.25}, roof);
  }

  void Gantry(const sparksim::Gantry& g) {
    Eigen::Vector3d t, n;
    Axes(g.s, t, n);
    const Eigen::Vector3d c = scene_.track.Centreline(g.s);
    const int material = mesh_.Material("gantry", g.color);
    const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
    const double reach = scene_.track.half_width() + g.post_distance;
    const double beam0 = c.z() + g.height, beam1 = beam0 + 1.5;
    const Eigen::Vector3d base(c.x(), c.y(), 0.0);
    for (double side : {-1.0, 1.0}) {
      mesh_.AddBox(base, t, n, up, {-0.25, side * reach - 0.25, bottom_},
                   {0.25, side * reach + 0.25, beam1 - 0.1}, material);
    }
    mesh_.AddBox(base, t, n, up, {-0.5, -reach - 0.4, beam0}, {0.5, reach + 0.4, beam1}, material);
  }

  void LightPoles(const sparksim::LightPoles& p) {
    const int pole = mesh_.Material("pole", ParseColor("steel"));
    const int lamp = mesh_.Material("lamp", ParseColor("light_grey"));
    const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
    ForEachPole(scene_, p, [&](const PoleFrame& f) {
      mesh_.AddPrism(f.base.head<2>(), 0.14, bottom_, f.top, options_.pole_sides, pole);
      mesh_.AddBox(f.base, f.tangent, f.in, up, {-0.05, 0.0, f.top - 0.15},
                   {0.05, 2.0, f.top - 0.05}, pole);
      mesh_.AddBox(f.base, f.tangent, f.in, up, {-kLampHalfLength, kLampNear, f.top - kLampBottom},
                   {kLampHalfLength, kLampFar, f.top - kLampTop}, lamp);
    });
  }

 private:
  const Scene& scene_;
  const TrackGeometryOptions& options_;
  double bottom_;
  MeshBuilder& mesh_;
};

}  // namespace

void TrackGeometryOptions::Check() const {
  if (!(max_chord_error_m > 0.0)) throw std::invalid_argument("max_chord_error_m must be > 0");
  if (!(max_step_m > 0.0)) throw std::invalid_argument("max_step_m must be > 0");
  if (!(transition_step_m > 0.0)) throw std::invalid_argument("transition_step_m must be > 0");
  if (!(embankment_run > 0.0)) throw std::invalid_argument("embankment_run must be > 0");
  if (pole_sides < 3) throw std::invalid_argument("pole_sides must be at least 3");
}

std::vector<Floodlight> SceneFloodlights(const Scene& scene) {
  std::vector<Floodlight> lights;
  const Night& night = scene.night;
  if (!night.floodlights) return lights;
  const Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  for (const LightPoles& p : scene.props.light_poles) {
    ForEachPole(scene, p, [&](const PoleFrame& f) {
      for (int k = 0; k < night.lamps; ++k) {
        // Spread along the head, each fanned kLampFan from the next about the vertical.
        const double along =
            night.lamps == 1 ? 0.0 : kLampHalfLength * (2.0 * (k + 0.5) / night.lamps - 1.0);
        const double fan = (k - 0.5 * (night.lamps - 1)) * kLampFan;
        const Eigen::Vector3d horizontal = std::cos(fan) * f.in + std::sin(fan) * f.tangent;
        Floodlight light;
        light.position = f.base + along * f.tangent + 0.5 * (kLampNear + kLampFar) * f.in +
                         (f.top - kLampBottom - kFloodlightBelow) * up;
        light.axis = std::cos(night.aim) * horizontal - std::sin(night.aim) * up;
        lights.push_back(light);
      }
    });
  }
  return lights;
}

StaticGeometry BuildTrackGeometry(const Scene& scene, const TrackGeometryOptions& options) {
  options.Check();
  const Track& track = scene.track;
  const int n = static_cast<int>(track.segments().size());
  if (n == 0 || static_cast<int>(scene.roadside.size()) != n) {
    throw std::invalid_argument("scene needs one roadside per track segment");
  }
  MeshBuilder mesh;
  Materials materials;
  materials.asphalt = mesh.Material("asphalt", scene.asphalt_color);
  materials.edge_line = mesh.Material("edge_line", scene.edge_line_color);
  materials.ground = mesh.Material("ground", scene.ground.color);
  const double ground_z = LowestSurfaceZ(scene, options) - scene.ground.clearance;

  SurfaceBuilder surface(scene, options, ground_z, materials, mesh);
  for (int i = 0; i < n; ++i) {
    surface.Sweep(i);
    if (i > 0) surface.Join(i - 1, i, track.StartS(i));
  }
  if (track.closed()) {
    if (n > 1) surface.Join(n - 1, 0, 0.0);
  } else {
    surface.End(0, 0.0, -1.0);
    surface.End(n - 1, track.length(), 1.0);
  }

  BarrierBuilder barriers(scene, options, mesh);
  for (int side : {1, -1}) {
    for (const BarrierRun& run : BarrierRuns(scene, side)) barriers.Build(run);
  }

  if (options.props) {
    PropBuilder props(scene, options, ground_z, mesh);
    for (const Grandstand& g : scene.props.grandstands) props.Grandstand(g);
    for (const Gantry& g : scene.props.gantries) props.Gantry(g);
    for (const LightPoles& p : scene.props.light_poles) props.LightPoles(p);
  }

  // Ground plane under everything, 4 x 4 quads.
  Eigen::AlignedBox2d box;
  for (const Eigen::Vector3d& v : mesh.vertices()) box.extend(v.head<2>());
  const Eigen::Vector2d lo = box.min() - Eigen::Vector2d::Constant(scene.ground.margin);
  const Eigen::Vector2d hi = box.max() + Eigen::Vector2d::Constant(scene.ground.margin);
  constexpr int kTiles = 4;
  std::vector<int> grid;
  for (int j = 0; j <= kTiles; ++j) {
    for (int i = 0; i <= kTiles; ++i) {
      const Eigen::Vector2d p = lo + (hi - lo).cwiseProduct(Eigen::Vector2d(i, j) / kTiles);
      grid.push_back(mesh.AddVertex({p.x(), p.y(), ground_z}));
    }
  }
  for (int j = 0; j < kTiles; ++j) {
    for (int i = 0; i < kTiles; ++i) {
      const int a = grid[j * (kTiles + 1) + i];
      mesh.AddQuad(a, a + 1, a + kTiles + 2, a + kTiles + 1, materials.ground);
    }
  }

  StaticGeometry out = mesh.Take();
  out.ground_z = ground_z;
  return out;
}

}  // namespace sparksim
