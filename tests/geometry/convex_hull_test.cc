// Convex hull: known answers for a cube with interior and face points, points on a sphere,
// and degenerate (planar) input.
#include "sparksim/geometry/convex_hull.h"

#include <gtest/gtest.h>

#include "sparksim/geometry/random.h"

namespace sparksim {
namespace {

TEST(ConvexHullTest, CubeKeepsItsEightCorners) {
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 8; ++i) points.emplace_back(i & 1 ? 1 : -1, i & 2 ? 2 : -2, i & 4 ? 0.5 : 0);
  CounterRng rng(1, 0, "hull");
  for (int i = 0; i < 500; ++i) {  // inside, and on the faces
    Eigen::Vector3d q(rng.Uniform(-1, 1), rng.Uniform(-2, 2), rng.Uniform(0, 0.5));
    if (i % 3 == 0) q.x() = 1.0;
    points.push_back(q);
  }
  const ConvexHull hull = ComputeConvexHull(points);
  ASSERT_TRUE(hull.exact);
  // Every corner is a hull vertex; any other vertex is a point on a face (coplanar points met
  // before the corners stay in the triangulation, harmless for projection extremes).
  for (int i = 0; i < 8; ++i) EXPECT_EQ(hull.vertices[i], i);
  for (std::size_t k = 8; k < hull.vertices.size(); ++k) {
    const Eigen::Vector3d& q = points[hull.vertices[k]];
    EXPECT_TRUE(std::abs(std::abs(q.x()) - 1) < 1e-12 || std::abs(std::abs(q.y()) - 2) < 1e-12 ||
                q.z() < 1e-12 || q.z() > 0.5 - 1e-12);
  }
  EXPECT_LE(hull.vertices.size(), 16u);  // the interior points are gone
  // Outward, counter-clockwise faces: every point is on the inner side of every face.
  for (const auto& f : hull.faces) {
    const Eigen::Vector3d n = (points[f[1]] - points[f[0]]).cross(points[f[2]] - points[f[0]]);
    for (const Eigen::Vector3d& q : points) EXPECT_LE(n.dot(q - points[f[0]]), 1e-9);
  }
}

TEST(ConvexHullTest, PointsOnASphereAreAllOnTheHull) {
  std::vector<Eigen::Vector3d> points;
  CounterRng rng(2, 0, "sphere");
  for (int i = 0; i < 400; ++i) {
    Eigen::Vector3d q(rng.Normal(), rng.Normal(), rng.Normal());
    points.push_back(q.normalized());
  }
  points.emplace_back(0.1, 0.2, -0.3);  // inside
  const ConvexHull hull = ComputeConvexHull(points);
  ASSERT_TRUE(hull.exact);
  EXPECT_EQ(hull.vertices.size(), 400u);
  EXPECT_EQ(hull.faces.size(), 2 * 400u - 4);  // Euler: F = 2V - 4 for a triangulated sphere
}

TEST(ConvexHullTest, PlanarInputFallsBackToAllPoints) {
  std::vector<Eigen::Vector3d> points = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {0.5, 0.5, 0}};
  const ConvexHull hull = ComputeConvexHull(points);
  EXPECT_FALSE(hull.exact);
  EXPECT_EQ(hull.vertices.size(), points.size());
}

}  // namespace
}  // namespace sparksim
