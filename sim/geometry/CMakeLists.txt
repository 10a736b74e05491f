# sparksim_geometry: plain geometry shared with the detector (camera model, keypoint table,
# rigid transforms). Links Eigen and OpenCV only, so the detector can depend on it.
add_library(sparksim_geometry
  src/camera.cc
  src/json_writer.cc
  src/shortest_double.cc
  src/keypoints.cc
  src/labels.cc
)
target_include_directories(sparksim_geometry PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sparksim_geometry PUBLIC Eigen3::Eigen opencv_core opencv_calib3d
                                         nlohmann_json::nlohmann_json)

