# sparksim_geometry: plain geometry shared with the detector. The camera model, the keypoint
# table, the labels' structure, the shutter's timing, poses over time, counter-based random
# draws and convex hulls.
# Links Eigen and OpenCV only (no file formats, no JSON), so the detector can depend on it.
add_library(sparksim_geometry
  src/camera.cc
  src/convex_hull.cc
  src/keypoints.cc
  src/labels.cc
  src/shutter.cc
  src/trajectory.cc
)
target_include_directories(sparksim_geometry PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sparksim_geometry PUBLIC Eigen3::Eigen opencv_core opencv_calib3d)
