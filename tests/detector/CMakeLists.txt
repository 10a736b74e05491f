# Unit tests of the detector library alone (they link neither the simulator nor Embree).
include(GoogleTest)
add_executable(sparksim_detector_tests
  annotation_noise_test.cc
  evaluation_test.cc
  keypoint_accuracy_test.cc
  onnx_import_test.cc
  onnx_yolo_pose_test.cc
  oracle_keypoints_test.cc
  pnp_test.cc
  spark_tiny_test.cc
  sqpnp_test.cc
  ultralytics_export_test.cc
)
target_link_libraries(sparksim_detector_tests PRIVATE sparksim_detector opencv_imgcodecs
                                                      nlohmann_json::nlohmann_json onnx onnx_proto
                                                      GTest::gtest_main)
target_compile_definitions(sparksim_detector_tests PRIVATE
  SPARKSIM_SOURCE_DIR="${SPARKSIM_SOURCE_DIR}")
gtest_discover_tests(sparksim_detector_tests DISCOVERY_TIMEOUT 60)
