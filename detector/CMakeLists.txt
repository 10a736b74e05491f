# sparksim_kitti: the KITTI object-detection text formats (label_2 lines, calib files), plain
# data on Eigen alone. The evaluator reads them, and the simulator's KITTI dataset writer and
# `sparksim detect` write them, without either depending on the other.
add_library(sparksim_kitti src/kitti_io.cc)
target_include_directories(sparksim_kitti PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sparksim_kitti PUBLIC Eigen3::Eigen)

# sparksim_detector: the SPARK detector (keypoint sources, visibility filter, PnP) and the
# evaluator. It links OpenCV, Eigen, libonnx (to read and rewrite ONNX models), the plain
# geometry of sparksim_geometry and the KITTI text formats only, so it can be lifted into a car's stack: no Embree, assimp, OpenImageIO,
# yaml-cpp or TBB (sparksim_check_layering in the top CMakeLists.txt checks it).
add_library(sparksim_detector
  src/annotation_noise.cc
  src/detection3d.cc
  src/evaluation.cc
  src/eval_input.cc
  src/keypoint_accuracy.cc
  src/onnx_import.cc
  src/onnx_yolo_pose.cc
  src/oracle_keypoints.cc
  src/pnp.cc
  src/sqpnp.cc
)
target_include_directories(sparksim_detector PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sparksim_detector PUBLIC sparksim_geometry sparksim_kitti Eigen3::Eigen
                                               opencv_core opencv_calib3d opencv_imgproc opencv_dnn
                                        PRIVATE nlohmann_json::nlohmann_json onnx onnx_proto)
