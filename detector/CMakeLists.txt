# sparksim_detector: the SPARK detector (keypoint sources, visibility filter, PnP) and the
# KITTI label format. It links OpenCV, Eigen and the plain geometry of sparksim_geometry only,
# so it can be lifted into a car's stack: no Embree, assimp, OpenImageIO, yaml-cpp or TBB.
add_library(sparksim_detector
  src/detection3d.cc
  src/evaluation.cc
  src/eval_input.cc
  src/keypoint_accuracy.cc
  src/kitti_io.cc
  src/onnx_yolo_pose.cc
  src/oracle_keypoints.cc
  src/pnp.cc
  src/sqpnp.cc
)
target_include_directories(sparksim_detector PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sparksim_detector PUBLIC sparksim_geometry Eigen3::Eigen opencv_core
                                               opencv_calib3d opencv_imgproc opencv_dnn)
