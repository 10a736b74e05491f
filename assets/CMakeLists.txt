# sparksim_eav24_generator: the EAV24 digital-twin generator. Builds the car mesh and its
# keypoints from one table of dimensions (eav24_generator.h).
add_library(sparksim_eav24_generator
  generator/src/eav24_generator.cc
  generator/src/mesh_builder.cc
)
target_include_directories(sparksim_eav24_generator PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/generator/include)
target_link_libraries(sparksim_eav24_generator PUBLIC sparksim_asset)
