// Small meshes with known geometry for tests: spheres, boxes, planes.
#pragma once

#include <map>
#include <utility>

#include "sparksim/asset/asset.h"

namespace sparksim::testing {

// Appends a closed box [lo, hi] (12 triangles, counter-clockwise from outside).
inline void AddBox(TriangleMesh& mesh, const Eigen::Vector3f& lo, const Eigen::Vector3f& hi) {
  const int b = static_cast<int>(mesh.vertices.size());
  for (int i = 0; i < 8; ++i) {
    mesh.vertices.emplace_back(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(),
                               i & 4 ? hi.z() : lo.z());
  }
  const int faces[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& f : faces) {
    mesh.triangles.emplace_back(b + f[0], b + f[1], b + f[2]);
    mesh.triangles.emplace_back(b + f[0], b + f[2], b + f[3]);
  }
}

// Appends a square in the plane z = height, centred at (cx, cy), facing up.
inline void AddGroundSquare(TriangleMesh& mesh, float half_size, float height = 0.0f,
                            float cx = 0.0f, float cy = 0.0f) {
  const int b = static_cast<int>(mesh.vertices.size());
  mesh.vertices.emplace_back(cx - half_size, cy - half_size, height);
  mesh.vertices.emplace_back(cx + half_size, cy - half_size, height);
  mesh.vertices.emplace_back(cx + half_size, cy + half_size, height);
  mesh.vertices.emplace_back(cx - half_size, cy + half_size, height);
  mesh.triangles.emplace_back(b + 0, b + 1, b + 2);
  mesh.triangles.emplace_back(b + 0, b + 2, b + 3);
}

// Appends an icosphere (20 * 4^levels triangles) of `radius` around `centre`.
inline void AddSphere(TriangleMesh& mesh, const Eigen::Vector3f& centre, float radius,
                      int levels = 4) {
  const float t = (1.0f + std::sqrt(5.0f)) / 2.0f;
  std::vector<Eigen::Vector3f> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0},
                                    {0, -1, t}, {0, 1, t}, {0, -1, -t}, {0, 1, -t},
                                    {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  for (auto& p : v) p.normalize();
  std::vector<Eigen::Vector3i> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                    {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                    {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                    {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int l = 0; l < levels; ++l) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      return mid[key] = static_cast<int>(v.size()) - 1;
    };
    std::vector<Eigen::Vector3i> next;
    for (const auto& tri : f) {
      const int a = midpoint(tri[0], tri[1]);
      const int b = midpoint(tri[1], tri[2]);
      const int c = midpoint(tri[2], tri[0]);
      next.emplace_back(tri[0], a, c);
      next.emplace_back(tri[1], b, a);
      next.emplace_back(tri[2], c, b);
      next.emplace_back(a, b, c);
    }
    f = std::move(next);
  }
  const int base = static_cast<int>(mesh.vertices.size());
  for (const auto& p : v) mesh.vertices.push_back(centre + radius * p);
  for (const auto& tri : f)
    mesh.triangles.emplace_back(base + tri[0], base + tri[1], base + tri[2]);
}

}  // namespace sparksim::testing

namespace sparksim::testing {

// A box-shaped "car" (length along x, width along y, height along z, origin at the bottom
// centre) whose 9 keypoints lie on its faces: wheels at the centres of the side faces' four
// quarters, the top camera at the centre of the top face, the wings at the four top corners
// (front left/right at +x, rear at -x).
inline CarAsset BoxCar(float length, float width, float height) {
  CarAsset car;
  car.name = "box";
  AddBox(car.mesh, {-length / 2, -width / 2, 0.0f}, {length / 2, width / 2, height});
  car.materials = {Material{}};
  car.parts = {MeshPart{"body", 0, 0, static_cast<std::uint32_t>(car.mesh.triangles.size())}};
  const double l = length / 2, w = width / 2, h = height;
  car.keypoints = {Eigen::Vector3d(l / 2, w, h / 4),  Eigen::Vector3d(l / 2, -w, h / 4),
                   Eigen::Vector3d(-l / 2, w, h / 4), Eigen::Vector3d(-l / 2, -w, h / 4),
                   Eigen::Vector3d(0, 0, h),          Eigen::Vector3d(l, w, h),
                   Eigen::Vector3d(l, -w, h),         Eigen::Vector3d(-l, w, h),
                   Eigen::Vector3d(-l, -w, h)};
  car.dims = {length, width, height};
  return car;
}

}  // namespace sparksim::testing
