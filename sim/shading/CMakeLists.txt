# sparksim_shading: physically based shading maths, pure functions: the glTF metallic-roughness
# BRDF (GGX, height-correlated Smith, multiple-scattering compensation, energy-conserving
# diffuse, clear coat) with its importance sampling, and the Preetham analytic daylight sky and
# sun, procedural surface textures filtered by the pixel's footprint, and many spot lights
# with a light hierarchy that samples them (docs/shading.md).
# Links Eigen, and sparksim_geometry for OptionError and the counter-based hash.
add_library(sparksim_shading
  src/bsdf.cc
  src/lights.cc
  src/sky.cc
  src/texture.cc
)
target_include_directories(sparksim_shading PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sparksim_shading PUBLIC Eigen3::Eigen sparksim_geometry)
