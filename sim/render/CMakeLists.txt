# sparksim_render: one frame made. The Embree world (every rtc* call is in world.cc), stages
# (a scene and a car made ready), the renderer, the labeler, the frame pipeline, and the glTF
# export of a frame for Blender; the physically based shading model on sparksim_shading.
add_library(sparksim_render
  src/coverage.cc
  src/frame.cc
  src/frame_placer.cc
  src/labeler.cc
  src/pbr_shading.cc
  src/renderer.cc
  src/scene_export.cc
  src/sky_light.cc
  src/stage.cc
  src/world.cc
)
target_include_directories(sparksim_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sparksim_render PUBLIC sparksim_scene sparksim_asset sparksim_io sparksim_sensor
                                             sparksim_shading sparksim_geometry sparksim_core
                                      PRIVATE embree TBB::tbb)
