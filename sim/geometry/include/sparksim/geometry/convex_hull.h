// 3D convex hull of a point set (incremental, with horizon tracking).
//
// Used to reduce a car mesh to the few points whose projections can bound its silhouette: for a
// pinhole camera the extreme image coordinates of a solid are attained at vertices of its
// convex hull, because the projection is linear-fractional and preserves convexity.
#pragma once

#include <array>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace sparksim {

struct ConvexHull {
  std::vector<int> vertices;              // indices into the input, ascending
  std::vector<std::array<int, 3>> faces;  // input indices, counter-clockwise from outside
  std::vector<std::array<int, 2>> edges;  // undirected, each once (a < b)
  // True when every input point was verified to lie inside or on the hull (within
  // tolerance). When the construction fails on degenerate input (all points coplanar, say),
  // `vertices` holds every input point, `faces`/`edges` are empty and this is false.
  bool exact = false;
};

// `tolerance` is the distance (in the points' units) within which a point counts as on a
// face plane. Deterministic: the result depends only on the input.
ConvexHull ComputeConvexHull(const std::vector<Eigen::Vector3d>& points, double tolerance = 1e-7);

}  // namespace sparksim
