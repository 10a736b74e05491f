# sparksim_geometry: plain geometry shared with the detector (camera model, keypoint table,
# rigid transforms). Links Eigen and OpenCV only, so the detector can depend on it.
add_library(sparksim_geometry
  geometry/src/camera.cc
  geometry/src/keypoints.cc
  geometry/src/labels.cc
)
target_include_directories(sparksim_geometry PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/geometry/include)
target_link_libraries(sparksim_geometry PUBLIC Eigen3::Eigen opencv_core opencv_calib3d
                                         nlohmann_json::nlohmann_json)

# sparksim_sim: inputs, assets, world, rendering and labels.
add_library(sparksim_sim
  src/asset.cc
  src/asset_gltf.cc
  src/asset_assimp.cc
  src/camera_io.cc
  src/coco_format.cc
  src/convex_hull.cc
  src/dataset.cc
  src/error.cc
  src/file_util.cc
  src/frame_plan.cc
  src/gltf_util.cc
  src/image_io.cc
  src/kitti_format.cc
  src/labeler.cc
  src/overlay.cc
  src/random_frames.cc
  src/renderer.cc
  src/scenario.cc
  src/scene_export.cc
  src/stage.cc
  src/track.cc
  src/track_geometry.cc
  src/world.cc
  src/yaml_reader.cc
  src/yolo_format.cc
)
target_include_directories(sparksim_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_definitions(sparksim_sim PRIVATE SPARKSIM_VERSION="${PROJECT_VERSION}")
# tinygltf decodes no images here: textures are not part of the car asset, and every image
# file of the project goes through OpenImageIO.
target_compile_definitions(sparksim_sim PRIVATE TINYGLTF_NO_STB_IMAGE TINYGLTF_NO_STB_IMAGE_WRITE
                                                TINYGLTF_NO_EXTERNAL_IMAGE)
target_link_libraries(sparksim_sim
  PUBLIC sparksim_geometry yaml-cpp nlohmann_json::nlohmann_json TBB::tbb opencv_imgproc
  PRIVATE assimp::assimp embree OpenImageIO::OpenImageIO)

# The command-line tool.
add_executable(sparksim
  app/main.cc
  app/cmd_asset.cc
  app/cmd_bench.cc
  app/cmd_render.cc
  app/cmd_dataset.cc
  app/cmd_export_scene.cc
  app/frame_args.cc
)
target_link_libraries(sparksim PRIVATE sparksim_sim sparksim_assets CLI11::CLI11 TBB::tbb benchmark::benchmark)
