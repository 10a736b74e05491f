#include "sparksim/geometry/convex_hull.h"

#include <algorithm>
#include <cmath>
#include <map>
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

}  // namespace

ConvexHull ComputeConvexHull(const std::vector<Eigen::Vector3d>& p, double tolerance) {
  const int n = static_cast<int>(p.size());
  if (n < 4) return AllPoints(p.size());
  // Initial tetrahedron: extreme points along x, then the farthest from that line, then from
  // that plane.
  int i0 = 0, i1 = 0;
  for (int i = 1; i < n; ++i) {
    if (p[i].x() < p[i0].x()) i0 = i;
    if (p[i].x() > p[i1].x()) i1 = i;
  }
  if ((p[i1] - p[i0]).norm() <= tolerance) return AllPoints(p.size());
  const Eigen::Vector3d axis = (p[i1] - p[i0]).normalized();
  int i2 = -1;
  double best = tolerance;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d d = p[i] - p[i0];
    const double dist = (d - d.dot(axis) * axis).norm();
    if (dist > best) best = dist, i2 = i;
  }
  if (i2 < 0) return AllPoints(p.size());
  const Eigen::Vector3d plane_normal = (p[i1] - p[i0]).cross(p[i2] - p[i0]).normalized();
  int i3 = -1;
  best = tolerance;
  for (int i = 0; i < n; ++i) {
    const double dist = std::abs(plane_normal.dot(p[i] - p[i0]));
    if (dist > best) best = dist, i3 = i;
  }
  if (i3 < 0) return AllPoints(p.size());

  std::vector<Face> faces;
  // Directed edge (a, b) -> the live face that contains it in that direction.
  std::map<std::pair<int, int>, int> edge_face;
  const Eigen::Vector3d centroid = (p[i0] + p[i1] + p[i2] + p[i3]) / 4.0;
  auto link = [&](int f) {
    const auto& v = faces[f].v;
    for (int k = 0; k < 3; ++k) edge_face[{v[k], v[(k + 1) % 3]}] = f;
  };
  auto add_face = [&](int a, int b, int c) {
    Face f = MakeFace(p, a, b, c);
    if (f.normal.dot(centroid) > f.offset) f = MakeFace(p, a, c, b);  // inward: flip
    faces.push_back(f);
    link(static_cast<int>(faces.size()) - 1);
  };
  add_face(i0, i1, i2);
  add_face(i0, i1, i3);
  add_face(i0, i2, i3);
  add_face(i1, i2, i3);

  // Insert points in a fixed order: farthest from the centroid first keeps the hull small
  // early on (fewer faces to test for the interior points that follow).
  std::vector<int> order(n);
  for (int i = 0; i < n; ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return (p[a] - centroid).squaredNorm() > (p[b] - centroid).squaredNorm();
  });

  std::vector<int> visible, stack;
  std::vector<char> is_visible;
  const std::size_t max_faces = 20 * static_cast<std::size_t>(n) + 64;
  for (int idx : order) {
    if (idx == i0 || idx == i1 || idx == i2 || idx == i3) continue;
    // The face this point sees best, then every face connected to it that it also sees: the
    // visible region is kept connected, so its boundary (the horizon) is one loop.
    int seed = -1;
    double best_dist = tolerance;
    for (int f = 0; f < static_cast<int>(faces.size()); ++f) {
      if (!faces[f].alive) continue;
      const double dist = faces[f].normal.dot(p[idx]) - faces[f].offset;
      if (dist > best_dist) best_dist = dist, seed = f;
    }
    if (seed < 0) continue;
    is_visible.assign(faces.size(), 0);
    visible.clear();
    stack.assign(1, seed);
    is_visible[seed] = 1;
    while (!stack.empty()) {
      const int f = stack.back();
      stack.pop_back();
      visible.push_back(f);
      const auto& v = faces[f].v;
      for (int k = 0; k < 3; ++k) {
        const auto it = edge_face.find({v[(k + 1) % 3], v[k]});  // the neighbour across
        if (it == edge_face.end()) continue;
        const int g = it->second;
        if (is_visible[g] || faces[g].normal.dot(p[idx]) - faces[g].offset <= tolerance) continue;
        is_visible[g] = 1;
        stack.push_back(g);
      }
    }
    std::vector<std::pair<int, int>> horizon;
    for (int f : visible) {
      const auto& v = faces[f].v;
      for (int k = 0; k < 3; ++k) {
        const auto it = edge_face.find({v[(k + 1) % 3], v[k]});
        if (it == edge_face.end() || !is_visible[it->second])
          horizon.push_back({v[k], v[(k + 1) % 3]});
      }
    }
    for (int f : visible) {
      faces[f].alive = false;
      const auto& v = faces[f].v;
      for (int k = 0; k < 3; ++k) edge_face.erase({v[k], v[(k + 1) % 3]});
    }
    for (const auto& e : horizon) {
      faces.push_back(MakeFace(p, e.first, e.second, idx));  // keeps the outward orientation
      link(static_cast<int>(faces.size()) - 1);
    }
    if (faces.size() > max_faces) return AllPoints(p.size());  // degenerate input: give up
  }
  faces.erase(std::remove_if(faces.begin(), faces.end(), [](const Face& f) { return !f.alive; }),
              faces.end());

  // Verify: every point inside or on every face (a looser tolerance for accumulated error).
  for (const Face& f : faces) {
    if (f.normal.isZero()) return AllPoints(p.size());
    for (int i = 0; i < n; ++i) {
      if (f.normal.dot(p[i]) - f.offset > 100.0 * tolerance) return AllPoints(p.size());
    }
  }
  ConvexHull hull;
  std::set<int> vertex_set;
  std::set<std::pair<int, int>> edge_set;
  for (const Face& f : faces) {
    hull.faces.push_back(f.v);
    for (int k = 0; k < 3; ++k) {
      vertex_set.insert(f.v[k]);
      const int a = f.v[k];
      const int b = f.v[(k + 1) % 3];
      edge_set.insert({std::min(a, b), std::max(a, b)});
    }
  }
  hull.vertices.assign(vertex_set.begin(), vertex_set.end());
  for (const auto& e : edge_set) hull.edges.push_back({e.first, e.second});
  hull.exact = true;
  return hull;
}

}  // namespace sparksim
