# The EAV24 digital-twin generator: builds the car mesh and its keypoints from one table of
# dimensions (eav24_generator.h).
add_library(sparksim_assets
  generator/src/eav24_generator.cc
  generator/src/mesh_builder.cc
)
target_include_directories(sparksim_assets PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/generator/include)
target_link_libraries(sparksim_assets PUBLIC sparksim_sim)
