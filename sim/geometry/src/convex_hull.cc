#include "sparksim/geometry/convex_hull.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <set>

namespace sparksim {
namespace {

struct Face {
  std::array<int, 3> v;
  Eigen::Vector3d normal;  // unit, outward
  double offset;           // normal . x = offset on the plane
  bool alive = true;
};

Face MakeFace(const std::vector<Eigen::Vector3d>& p, int a, int b, int c) {
  Face f;
  f.v = {a, b, c};
  f.normal = (p[b] - p[a]).cross(p[c] - p[a]);
  const double n = f.normal.norm();
  f.normal = n > 0.0 ? Eigen::Vector3d(f.normal / n) : Eigen::Vector3d::Zero();
  f.offset = f.normal.dot(p[a]);
  return f;
}

ConvexHull AllPoints(std::size_t n) {
  ConvexHull hull;
  hull.vertices.resize(n);
  for (std::size_t i = 0; i < n; ++i) hull.vertices[i] = static_cast<int>(i);
  hull.exact = false;
  return hull;
}

// The initial tetrahedron: extreme points along x, then the farthest from that line, then from
// that plane; nullopt when the points are (within `tolerance`) on a plane.
std::optional<std::array<int, 4>> InitialTetrahedron(const std::vector<Eigen::Vector3d>& p,
                                                     double tolerance) {
  const int n = static_cast<int>(p.size());
  int i0 = 0, i1 = 0;
  for (int i = 1; i < n; ++i) {
    if (p[i].x() < p[i0].x()) i0 = i;
    if (p[i].x() > p[i1].x()) i1 = i;
  }
  if ((p[i1] - p[i0]).norm() <= tolerance) return std::nullopt;
  const Eigen::Vector3d axis = (p[i1] - p[i0]).normalized();
  int i2 = -1;
  double best = tolerance;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d d = p[i] - p[i0];
    const double dist = (d - d.dot(axis) * axis).norm();
    if (dist > best) best = dist, i2 = i;
  }
  if (i2 < 0) return std::nullopt;
  const Eigen::Vector3d plane_normal = (p[i1] - p[i0]).cross(p[i2] - p[i0]).normalized();
  int i3 = -1;
  best = tolerance;
  for (int i = 0; i < n; ++i) {
    const double dist = std::abs(plane_normal.dot(p[i] - p[i0]));
    if (dist > best) best = dist, i3 = i;
  }
  if (i3 < 0) return std::nullopt;
  return std::array<int, 4>{i0, i1, i2, i3};
}

// The incremental hull: faces with outward normals and, for each directed edge, the live face
// that contains it in that direction.
class IncrementalHull {
 public:
  IncrementalHull(const std::vector<Eigen::Vector3d>& p, const std::array<int, 4>& tet,
                  double tolerance)
      : p_(p), tolerance_(tolerance) {
    const auto [i0, i1, i2, i3] = tet;
    centroid_ = (p[i0] + p[i1] + p[i2] + p[i3]) / 4.0;
    AddOutwardFace(i0, i1, i2);
    AddOutwardFace(i0, i1, i3);
    AddOutwardFace(i0, i2, i3);
    AddOutwardFace(i1, i2, i3);
  }

  const Eigen::Vector3d& centroid() const { return centroid_; }
  std::size_t num_faces() const { return faces_.size(); }

  // Adds point `idx` when it lies outside. The face it sees best, then every face connected
  // to it that it also sees: the visible region is kept connected, so its boundary (the
  // horizon) is one loop, which the new faces join to the point.
  void AddPoint(int idx) {
    int seed = -1;
    double best_dist = tolerance_;
    for (int f = 0; f < static_cast<int>(faces_.size()); ++f) {
      if (!faces_[f].alive) continue;
      const double dist = faces_[f].normal.dot(p_[idx]) - faces_[f].offset;
      if (dist > best_dist) best_dist = dist, seed = f;
    }
    if (seed < 0) return;
    is_visible_.assign(faces_.size(), 0);
    visible_.clear();
    stack_.assign(1, seed);
    is_visible_[seed] = 1;
    while (!stack_.empty()) {
      const int f = stack_.back();
      stack_.pop_back();
      visible_.push_back(f);
      const auto& v = faces_[f].v;
      for (int k = 0; k < 3; ++k) {
        const auto it = edge_face_.find({v[(k + 1) % 3], v[k]});  // the neighbour across
        if (it == edge_face_.end()) continue;
        const int g = it->second;
        if (is_visible_[g] || faces_[g].normal.dot(p_[idx]) - faces_[g].offset <= tolerance_) {
          continue;
        }
        is_visible_[g] = 1;
        stack_.push_back(g);
      }
    }
    std::vector<std::pair<int, int>> horizon;
    for (int f : visible_) {
      const auto& v = faces_[f].v;
      for (int k = 0; k < 3; ++k) {
        const auto it = edge_face_.find({v[(k + 1) % 3], v[k]});
        if (it == edge_face_.end() || !is_visible_[it->second]) {
          horizon.push_back({v[k], v[(k + 1) % 3]});
        }
      }
    }
    for (int f : visible_) {
      faces_[f].alive = false;
      const auto& v = faces_[f].v;
      for (int k = 0; k < 3; ++k) edge_face_.erase({v[k], v[(k + 1) % 3]});
    }
    for (const auto& e : horizon) {
      faces_.push_back(MakeFace(p_, e.first, e.second, idx));  // keeps the outward orientation
      Link(static_cast<int>(faces_.size()) - 1);
    }
  }

  // The hull of the live faces, once every point lies inside or on every face (a looser
  // tolerance for accumulated error); nullopt otherwise.
  std::optional<ConvexHull> Result() const {
    std::vector<const Face*> live;
    for (const Face& f : faces_) {
      if (f.alive) live.push_back(&f);
    }
    for (const Face* f : live) {
      if (f->normal.isZero()) return std::nullopt;
      for (const Eigen::Vector3d& q : p_) {
        if (f->normal.dot(q) - f->offset > 100.0 * tolerance_) return std::nullopt;
      }
    }
    ConvexHull hull;
    std::set<int> vertex_set;
    std::set<std::pair<int, int>> edge_set;
    for (const Face* f : live) {
      hull.faces.push_back(f->v);
      for (int k = 0; k < 3; ++k) {
        vertex_set.insert(f->v[k]);
        const int a = f->v[k];
        const int b = f->v[(k + 1) % 3];
        edge_set.insert({std::min(a, b), std::max(a, b)});
      }
    }
    hull.vertices.assign(vertex_set.begin(), vertex_set.end());
    for (const auto& e : edge_set) hull.edges.push_back({e.first, e.second});
    hull.exact = true;
    return hull;
  }

 private:
  void Link(int f) {
    const auto& v = faces_[f].v;
    for (int k = 0; k < 3; ++k) edge_face_[{v[k], v[(k + 1) % 3]}] = f;
  }
  void AddOutwardFace(int a, int b, int c) {
    Face f = MakeFace(p_, a, b, c);
    if (f.normal.dot(centroid_) > f.offset) f = MakeFace(p_, a, c, b);  // inward: flip
    faces_.push_back(f);
    Link(static_cast<int>(faces_.size()) - 1);
  }

  const std::vector<Eigen::Vector3d>& p_;
  double tolerance_;
  Eigen::Vector3d centroid_;
  std::vector<Face> faces_;
  std::map<std::pair<int, int>, int> edge_face_;
  std::vector<int> visible_, stack_;  // AddPoint's, reused
  std::vector<char> is_visible_;
};

}  // namespace

ConvexHull ComputeConvexHull(const std::vector<Eigen::Vector3d>& p, double tolerance) {
  const int n = static_cast<int>(p.size());
  if (n < 4) return AllPoints(p.size());
  const std::optional<std::array<int, 4>> tet = InitialTetrahedron(p, tolerance);
  if (!tet) return AllPoints(p.size());
  IncrementalHull hull(p, *tet, tolerance);
  // Insert points in a fixed order: farthest from the centroid first keeps the hull small
  // early on (fewer faces to test for the interior points that follow).
  std::vector<int> order(n);
  for (int i = 0; i < n; ++i) order[i] = i;
  const Eigen::Vector3d& centroid = hull.centroid();
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return (p[a] - centroid).squaredNorm() > (p[b] - centroid).squaredNorm();
  });
  const std::size_t max_faces = 20 * static_cast<std::size_t>(n) + 64;
  for (int idx : order) {
    if (std::find(tet->begin(), tet->end(), idx) != tet->end()) continue;
    hull.AddPoint(idx);
    if (hull.num_faces() > max_faces) return AllPoints(p.size());  // degenerate: give up
  }
  const std::optional<ConvexHull> result = hull.Result();
  return result ? *result : AllPoints(p.size());
}

}  // namespace sparksim
