// Shading and light for renderer tests: one material everywhere; and for tests that measure
// coverage, every surface white and evenly lit, no sun, no sky, so a pixel's linear value is
// the fraction of it the geometry covers.
#pragma once

#include <cmath>
#include <cstddef>

#include "sparksim/render/renderer.h"

namespace sparksim::testing {

// One white material for every static and car triangle.
inline ShadingTables UniformShading(std::size_t static_triangles, std::size_t car_triangles) {
  ShadingTables shading;
  ShadingMaterial white;
  white.albedo = Eigen::Vector3f::Ones();
  shading.static_materials = {white};
  shading.static_triangle_material.assign(static_triangles, 0);
  shading.car_materials = {{white}};
  shading.car_triangle_material.assign(car_triangles, 0);
  return shading;
}

// Material `m` for every static triangle and for the cars.
inline ShadingTables OneMaterial(const ShadingMaterial& m, std::size_t static_triangles) {
  ShadingTables t;
  t.static_materials = {m};
  t.static_triangle_material.assign(static_triangles, 0);
  t.car_materials = {{m}};
  return t;
}

// Uniform brightness on every surface, black background: pixel values measure coverage.
inline Lighting CoverageLighting() {
  Lighting l;
  l.sun_radiance.setZero();
  l.sky_zenith = l.sky_horizon = l.ground_below_horizon = Eigen::Vector3f::Constant(0.5f);
  l.ambient = 1.0f;
  l.haze_per_m = 0.0f;
  l.draw_sky = false;
  return l;
}

// An 8-bit sRGB code value (0..1) back to linear.
inline double SrgbDecode(double c) {
  return c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
}

}  // namespace sparksim::testing
