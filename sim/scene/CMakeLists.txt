# sparksim_scene: what a frame shows before anything is traced. Track scenes and their
# triangles, frame plans, scripted scenarios and random frames.
add_library(sparksim_scene
  src/frame_plan.cc
  src/frame_source.cc
  src/planned_frames.cc
  src/random_frames.cc
  src/scenario.cc
  src/track.cc
  src/track_geometry.cc
)
target_include_directories(sparksim_scene PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sparksim_scene PUBLIC sparksim_core sparksim_geometry sparksim_io
                                     sparksim_asset)
