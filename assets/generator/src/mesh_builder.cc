#include "mesh_builder.h"

#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>
#include <stdexcept>
#include <utility>

namespace sparksim {
namespace {

double Cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

double SignedArea(const std::vector<Eigen::Vector2d>& polygon) {
  double twice_area = 0.0;
  for (size_t i = 0; i < polygon.size(); ++i) {
    twice_area += Cross2(polygon[i], polygon[(i + 1) % polygon.size()]);
  }
  return 0.5 * twice_area;
}

// Newell's normal of a closed polygon: the polygon runs counter-clockwise around it.
Eigen::Vector3d NewellNormal(const Ring& ring) {
  Eigen::Vector3d n = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < ring.size(); ++i) {
    const Eigen::Vector3d& a = ring[i];
    const Eigen::Vector3d& b = ring[(i + 1) % ring.size()];
    n.x() += (a.y() - b.y()) * (a.z() + b.z());
    n.y() += (a.z() - b.z()) * (a.x() + b.x());
    n.z() += (a.x() - b.x()) * (a.y() + b.y());
  }
  return n;
}

// Cap triangles of `ring` (indices into the ring) with the ring's winding.
std::vector<Eigen::Vector3i> TriangulateRing(const Ring& ring) {
  const Eigen::Vector3d n = NewellNormal(ring);
  if (!(n.norm() > 0.0)) throw std::logic_error("MeshBuilder: degenerate loft ring");
  Eigen::Vector3d e1, e2;
  RadialBasis(n.normalized(), e1, e2);
  std::vector<Eigen::Vector2d> polygon;
  polygon.reserve(ring.size());
  for (const Eigen::Vector3d& p : ring) polygon.emplace_back(p.dot(e1), p.dot(e2));
  return TriangulatePolygon(polygon);
}

}  // namespace

void RadialBasis(const Eigen::Vector3d& axis, Eigen::Vector3d& e1, Eigen::Vector3d& e2) {
  const Eigen::Vector3d down(0.0, 0.0, -1.0);
  Eigen::Vector3d reference = down - axis * axis.dot(down);
  if (reference.norm() < 1e-6) {
    const Eigen::Vector3d x(1.0, 0.0, 0.0);
    reference = x - axis * axis.dot(x);
  }
  e1 = reference.normalized();
  e2 = axis.cross(e1);
}

std::vector<Eigen::Vector3i> TriangulatePolygon(const std::vector<Eigen::Vector2d>& polygon) {
  const int n = static_cast<int>(polygon.size());
  if (n < 3) throw std::logic_error("TriangulatePolygon: fewer than 3 points");
  const double area = SignedArea(polygon);
  if (!(std::abs(area) > 0.0)) throw std::logic_error("TriangulatePolygon: zero area");
  const double sign = area > 0.0 ? 1.0 : -1.0;
  // Tolerance for convexity and containment, relative to the polygon's size.
  const double eps = 1e-14 * std::abs(area);

  std::vector<int> remaining(n);
  std::iota(remaining.begin(), remaining.end(), 0);
  std::vector<Eigen::Vector3i> triangles;
  triangles.reserve(n - 2);
  while (remaining.size() > 3) {
    const int m = static_cast<int>(remaining.size());
    int best = -1;
    double best_quality = -1.0;
    for (int k = 0; k < m; ++k) {
      const int i0 = remaining[(k + m - 1) % m];
      const int i1 = remaining[k];
      const int i2 = remaining[(k + 1) % m];
      const Eigen::Vector2d& a = polygon[i0];
      const Eigen::Vector2d& b = polygon[i1];
      const Eigen::Vector2d& c = polygon[i2];
      const double twice_area = sign * Cross2(b - a, c - b);
      if (twice_area <= eps) continue;  // reflex or collinear corner
      bool contains_other = false;
      for (int j = 0; j < m && !contains_other; ++j) {
        const int ij = remaining[j];
        if (ij == i0 || ij == i1 || ij == i2) continue;
        const Eigen::Vector2d& p = polygon[ij];
        contains_other = sign * Cross2(b - a, p - a) >= -eps &&
                         sign * Cross2(c - b, p - b) >= -eps && sign * Cross2(a - c, p - c) >= -eps;
      }
      if (contains_other) continue;
      // 1 for an equilateral triangle, towards 0 for slivers.
      const double quality =
          2.0 * std::sqrt(3.0) * twice_area /
          ((b - a).squaredNorm() + (c - b).squaredNorm() + (a - c).squaredNorm());
      if (quality > best_quality) {
        best_quality = quality;
        best = k;
      }
    }
    if (best < 0) throw std::logic_error("TriangulatePolygon: polygon is not simple");
    triangles.emplace_back(remaining[(best + m - 1) % m], remaining[best],
                           remaining[(best + 1) % m]);
    remaining.erase(remaining.begin() + best);
  }
  triangles.emplace_back(remaining[0], remaining[1], remaining[2]);
  return triangles;
}

void MeshBuilder::BeginPart(const std::string& name, int material) {
  CloseCurrentPart();
  for (const PartRange& range : parts_) {
    if (range.part.name == name) throw std::logic_error("MeshBuilder: duplicate part " + name);
  }
  PartRange range;
  range.part.name = name;
  range.part.material = material;
  range.part.first_triangle = static_cast<std::uint32_t>(triangles_.size());
  range.begin = CurrentMark();
  parts_.push_back(range);
  part_open_ = true;
}

void MeshBuilder::AddLoft(const std::vector<Ring>& rings, bool closed_loop) {
  if (!part_open_) throw std::logic_error("MeshBuilder: no open part");
  const int num_rings = static_cast<int>(rings.size());
  if (num_rings < (closed_loop ? 3 : 2)) throw std::logic_error("AddLoft: too few rings");
  const int n = static_cast<int>(rings[0].size());
  if (n < 3) throw std::logic_error("AddLoft: ring with fewer than 3 points");
  for (const Ring& ring : rings) {
    if (static_cast<int>(ring.size()) != n) throw std::logic_error("AddLoft: unequal rings");
  }

  const Mark begin = CurrentMark();
  const int base = static_cast<int>(vertices_.size());
  for (const Ring& ring : rings) {
    for (const Eigen::Vector3d& p : ring) AddVertex(p);
  }
  auto index = [&](int r, int i) { return base + r * n + i % n; };

  const int num_bands = closed_loop ? num_rings : num_rings - 1;
  for (int r = 0; r < num_bands; ++r) {
    const int r1 = (r + 1) % num_rings;
    for (int i = 0; i < n; ++i) {
      const int a = index(r, i);
      const int b = index(r, i + 1);
      const int c = index(r1, i + 1);
      const int d = index(r1, i);
      // Split the quad a-b-c-d along its shorter diagonal.
      if ((vertices_[a] - vertices_[c]).squaredNorm() <=
          (vertices_[b] - vertices_[d]).squaredNorm()) {
        AddTriangle(a, b, c);
        AddTriangle(a, c, d);
      } else {
        AddTriangle(a, b, d);
        AddTriangle(b, c, d);
      }
    }
  }
  if (!closed_loop) {
    // The bands use the first ring's edges forwards and the last ring's backwards, so the
    // first cap runs against the ring order and the last with it.
    for (const Eigen::Vector3i& t : TriangulateRing(rings.front())) {
      AddTriangle(index(0, t[0]), index(0, t[2]), index(0, t[1]));
    }
    const int last = num_rings - 1;
    for (const Eigen::Vector3i& t : TriangulateRing(rings.back())) {
      AddTriangle(index(last, t[0]), index(last, t[1]), index(last, t[2]));
    }
  }
  OrientPrimitive(begin);
}

void MeshBuilder::AddBox(const Eigen::Vector3d& center, const Eigen::Matrix3d& axes,
                         const Eigen::Vector3d& half_extents) {
  const Eigen::Vector3d ex = axes.col(0) * half_extents.x();
  const Eigen::Vector3d ey = axes.col(1) * half_extents.y();
  const Eigen::Vector3d ez = axes.col(2) * half_extents.z();
  std::vector<Ring> rings;
  for (double sz : {-1.0, 1.0}) {
    const Eigen::Vector3d c = center + sz * ez;
    rings.push_back({c - ex - ey, c + ex - ey, c + ex + ey, c - ex + ey});
  }
  AddLoft(rings);
}

void MeshBuilder::AddAlignedBox(const Eigen::Vector3d& min, const Eigen::Vector3d& max) {
  AddBox(0.5 * (min + max), Eigen::Matrix3d::Identity(), 0.5 * (max - min));
}

void MeshBuilder::AddRevolved(const Eigen::Vector3d& center, const Eigen::Vector3d& axis,
                              const std::vector<Eigen::Vector2d>& profile, int segments) {
  if (segments < 3) throw std::logic_error("AddRevolved: fewer than 3 segments");
  for (const Eigen::Vector2d& p : profile) {
    if (!(p.x() > 0.0)) throw std::logic_error("AddRevolved: profile touches the axis");
  }
  const Eigen::Vector3d a = axis.normalized();
  Eigen::Vector3d e1, e2;
  RadialBasis(a, e1, e2);
  std::vector<Ring> rings(segments);
  for (int k = 0; k < segments; ++k) {
    const double phi = 2.0 * std::numbers::pi * k / segments;
    const Eigen::Vector3d radial = std::cos(phi) * e1 + std::sin(phi) * e2;
    for (const Eigen::Vector2d& p : profile) {
      rings[k].push_back(center + p.y() * a + p.x() * radial);
    }
  }
  AddLoft(rings, /*closed_loop=*/true);
}

void MeshBuilder::AddCylinder(const Eigen::Vector3d& center, const Eigen::Vector3d& axis,
                              double radius, double half_length, int segments) {
  if (segments < 3) throw std::logic_error("AddCylinder: fewer than 3 segments");
  const Eigen::Vector3d a = axis.normalized();
  Eigen::Vector3d e1, e2;
  RadialBasis(a, e1, e2);
  std::vector<Ring> rings(2);
  for (int k = 0; k < segments; ++k) {
    const double phi = 2.0 * std::numbers::pi * k / segments;
    const Eigen::Vector3d radial = radius * (std::cos(phi) * e1 + std::sin(phi) * e2);
    rings[0].push_back(center - half_length * a + radial);
    rings[1].push_back(center + half_length * a + radial);
  }
  AddLoft(rings);
}

void MeshBuilder::AddAnnulus(const Eigen::Vector3d& center, const Eigen::Vector3d& axis,
                             double inner_radius, double outer_radius, double half_length,
                             int segments) {
  AddRevolved(center, axis,
              {{inner_radius, -half_length},
               {outer_radius, -half_length},
               {outer_radius, half_length},
               {inner_radius, half_length}},
              segments);
}

void MeshBuilder::AddTube(const std::vector<Eigen::Vector3d>& path, double radius,
                          const TubeOptions& options) {
  const int n = static_cast<int>(path.size());
  if (n < 2 || options.sides < 3) throw std::logic_error("AddTube: bad path or sides");
  if (options.closed_loop && n < 3) throw std::logic_error("AddTube: loop needs 3 points");
  // Unit direction of segment i (from point i to point i + 1, wrapping for loops).
  const int num_segments = options.closed_loop ? n : n - 1;
  std::vector<Eigen::Vector3d> segment(num_segments);
  for (int i = 0; i < num_segments; ++i) {
    const Eigen::Vector3d d = path[(i + 1) % n] - path[i];
    if (!(d.norm() > 0.0)) throw std::logic_error("AddTube: zero-length segment");
    segment[i] = d.normalized();
  }
  std::vector<Eigen::Vector3d> tangent(n);
  for (int i = 0; i < n; ++i) {
    const bool has_prev = options.closed_loop || i > 0;
    const bool has_next = options.closed_loop || i < n - 1;
    Eigen::Vector3d t = Eigen::Vector3d::Zero();
    if (has_prev) t += segment[(i + num_segments - 1) % num_segments];
    if (has_next) t += segment[i % num_segments];
    tangent[i] = t.normalized();
  }

  std::vector<Eigen::Vector3d> normal(n);
  if (options.up.squaredNorm() > 0.0) {
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector3d side = tangent[i].cross(options.up);
      if (side.norm() < 1e-9) throw std::logic_error("AddTube: path parallel to up");
      normal[i] = side.normalized();
    }
  } else {
    // Rotation-minimising frames by double reflection (Wang, Juettler, Zheng, Liu 2008).
    // Start from the coordinate axis least aligned with the first tangent.
    const Eigen::Vector3d& t0 = tangent[0];
    int least = 0;
    for (int k = 1; k < 3; ++k) {
      if (std::abs(t0[k]) < std::abs(t0[least])) least = k;
    }
    const Eigen::Vector3d axis = Eigen::Vector3d::Unit(least);
    normal[0] = (axis - t0 * t0.dot(axis)).normalized();
    for (int i = 0; i + 1 < n; ++i) {
      const Eigen::Vector3d v1 = path[i + 1] - path[i];
      const double c1 = v1.squaredNorm();
      const Eigen::Vector3d r_l = normal[i] - (2.0 / c1) * v1.dot(normal[i]) * v1;
      const Eigen::Vector3d t_l = tangent[i] - (2.0 / c1) * v1.dot(tangent[i]) * v1;
      const Eigen::Vector3d v2 = tangent[i + 1] - t_l;
      const double c2 = v2.squaredNorm();
      const Eigen::Vector3d r =
          c2 > 1e-20 ? Eigen::Vector3d(r_l - (2.0 / c2) * v2.dot(r_l) * v2) : r_l;
      normal[i + 1] = (r - tangent[i + 1] * tangent[i + 1].dot(r)).normalized();
    }
  }

  std::vector<Ring> rings(n);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d binormal = normal[i].cross(tangent[i]);
    for (int k = 0; k < options.sides; ++k) {
      const double theta = 2.0 * std::numbers::pi * k / options.sides;
      rings[i].push_back(path[i] +
                         radius * (std::cos(theta) * normal[i] + std::sin(theta) * binormal));
    }
  }
  AddLoft(rings, options.closed_loop);
}

void MeshBuilder::AddExtrudedProfile(const std::vector<Eigen::Vector2d>& profile,
                                     const Eigen::Vector3d& origin, const Eigen::Vector3d& u,
                                     const Eigen::Vector3d& v, const Eigen::Vector3d& w, double w0,
                                     double w1) {
  if (!(w1 > w0)) throw std::logic_error("AddExtrudedProfile: empty extrusion");
  std::vector<Ring> rings(2);
  for (const Eigen::Vector2d& p : profile) {
    const Eigen::Vector3d q = origin + p.x() * u + p.y() * v;
    rings[0].push_back(q + w0 * w);
    rings[1].push_back(q + w1 * w);
  }
  AddLoft(rings);
}

MeshBuilder::Mark MeshBuilder::CurrentMark() const {
  return {static_cast<int>(vertices_.size()), static_cast<int>(triangles_.size())};
}

void MeshBuilder::AddMirrorY(const Mark& since) {
  if (!part_open_) throw std::logic_error("MeshBuilder: no open part");
  if (since.triangle < parts_.back().begin.triangle) {
    throw std::logic_error("AddMirrorY: mark before the current part");
  }
  CopyMirrored(since, CurrentMark());
}

void MeshBuilder::MirrorPartY(const std::string& source, const std::string& name) {
  CloseCurrentPart();
  for (size_t i = 0; i < parts_.size(); ++i) {
    if (parts_[i].part.name != source) continue;
    const PartRange range = parts_[i];
    BeginPart(name, range.part.material);
    CopyMirrored(range.begin, range.end);
    return;
  }
  throw std::logic_error("MirrorPartY: no part " + source);
}

BuiltMesh MeshBuilder::Finish() {
  CloseCurrentPart();
  BuiltMesh built;
  built.mesh.vertices.reserve(vertices_.size());
  for (const Eigen::Vector3d& p : vertices_) built.mesh.vertices.push_back(p.cast<float>());
  built.mesh.triangles = std::move(triangles_);
  for (const PartRange& range : parts_) built.parts.push_back(range.part);
  *this = MeshBuilder();
  return built;
}

int MeshBuilder::AddVertex(const Eigen::Vector3d& p) {
  if (!p.allFinite()) throw std::logic_error("MeshBuilder: non-finite vertex");
  vertices_.push_back(p);
  return static_cast<int>(vertices_.size()) - 1;
}

void MeshBuilder::AddTriangle(int a, int b, int c) { triangles_.emplace_back(a, b, c); }

void MeshBuilder::OrientPrimitive(const Mark& begin) {
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (size_t i = begin.vertex; i < vertices_.size(); ++i) centroid += vertices_[i];
  centroid /= static_cast<double>(vertices_.size() - begin.vertex);
  double six_volume = 0.0;
  for (size_t i = begin.triangle; i < triangles_.size(); ++i) {
    const Eigen::Vector3i& t = triangles_[i];
    six_volume += (vertices_[t[0]] - centroid)
                      .dot((vertices_[t[1]] - centroid).cross(vertices_[t[2]] - centroid));
  }
  if (!(std::abs(six_volume) > 0.0)) throw std::logic_error("MeshBuilder: flat primitive");
  if (six_volume < 0.0) {
    for (size_t i = begin.triangle; i < triangles_.size(); ++i) {
      std::swap(triangles_[i][1], triangles_[i][2]);
    }
  }
}

void MeshBuilder::CloseCurrentPart() {
  if (!part_open_) return;
  PartRange& range = parts_.back();
  range.end = CurrentMark();
  range.part.num_triangles = static_cast<std::uint32_t>(range.end.triangle - range.begin.triangle);
  if (range.part.num_triangles == 0) {
    throw std::logic_error("MeshBuilder: empty part " + range.part.name);
  }
  part_open_ = false;
}

void MeshBuilder::CopyMirrored(const Mark& begin, const Mark& end) {
  const int offset = static_cast<int>(vertices_.size()) - begin.vertex;
  for (int i = begin.vertex; i < end.vertex; ++i) {
    const Eigen::Vector3d p = vertices_[i];
    AddVertex(Eigen::Vector3d(p.x(), -p.y(), p.z()));
  }
  for (int i = begin.triangle; i < end.triangle; ++i) {
    const Eigen::Vector3i t = triangles_[i];
    // A reflection turns the winding around; swapping two corners restores it.
    AddTriangle(t[0] + offset, t[2] + offset, t[1] + offset);
  }
}

}  // namespace sparksim
