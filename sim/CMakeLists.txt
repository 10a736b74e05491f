# sparksim_sim: inputs, assets, world, rendering and labels.
add_library(sparksim_sim
  src/ablation.cc
  src/asset.cc
  src/asset_gltf.cc
  src/asset_assimp.cc
  src/camera_io.cc
  src/coco_format.cc
  src/convex_hull.cc
  src/dataset.cc
  src/detector_config.cc
  src/detector_pipeline.cc
  src/error.cc
  src/file_util.cc
  src/frame_dir.cc
  src/frame_plan.cc
  src/gltf_util.cc
  src/image_io.cc
  src/kitti_format.cc
  src/labeler.cc
  src/overlay.cc
  src/parallel.cc
  src/random_frames.cc
  src/renderer.cc
  src/scenario.cc
  src/scenario_run.cc
  src/scene_export.cc
  src/stage.cc
  src/sweep.cc
  src/track.cc
  src/track_geometry.cc
  src/world.cc
  src/yaml_reader.cc
  src/yolo_format.cc
)
target_include_directories(sparksim_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                        PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)

# The oracle presets (detector/presets/*.yaml) compiled into the binary, so that
# `--detector oracle:paper_like` works from any directory; the files stay the one source.
set(ORACLE_PRESETS exact paper_like harsh)
list(LENGTH ORACLE_PRESETS _num_presets)
set(_presets "// Generated from detector/presets/*.yaml by sim/CMakeLists.txt. Do not edit.\n")
string(APPEND _presets "#pragma once\n#include <array>\n#include <string_view>\n#include <utility>\n")
string(APPEND _presets "namespace sparksim {\ninline constexpr std::array<std::pair<std::string_view, ")
string(APPEND _presets "std::string_view>, ${_num_presets}> kOraclePresets = {{\n")
foreach(_preset ${ORACLE_PRESETS})
  set(_file ${SPARKSIM_SOURCE_DIR}/detector/presets/${_preset}.yaml)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_file})
  file(READ ${_file} _yaml)
  string(APPEND _presets "    {\"${_preset}\", R\"sparksim_yaml(${_yaml})sparksim_yaml\"},\n")
endforeach()
string(APPEND _presets "}};\n}  // namespace sparksim\n")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/generated/oracle_presets.h.new "${_presets}")
configure_file(${CMAKE_CURRENT_BINARY_DIR}/generated/oracle_presets.h.new
               ${CMAKE_CURRENT_BINARY_DIR}/generated/oracle_presets.h COPYONLY)
target_compile_definitions(sparksim_sim PRIVATE SPARKSIM_VERSION="${PROJECT_VERSION}")
# tinygltf decodes no images here: textures are not part of the car asset, and every image
# file of the project goes through OpenImageIO.
target_compile_definitions(sparksim_sim PRIVATE TINYGLTF_NO_STB_IMAGE TINYGLTF_NO_STB_IMAGE_WRITE
                                                TINYGLTF_NO_EXTERNAL_IMAGE)
target_link_libraries(sparksim_sim
  PUBLIC sparksim_geometry sparksim_detector yaml-cpp nlohmann_json::nlohmann_json TBB::tbb opencv_imgproc
  PRIVATE assimp::assimp embree OpenImageIO::OpenImageIO)

# The command-line tool.
add_executable(sparksim
  app/main.cc
  app/cmd_asset.cc
  app/bench_detector.cc
  app/cmd_bench.cc
  app/cmd_render.cc
  app/cmd_dataset.cc
  app/cmd_detect.cc
  app/cmd_eval.cc
  app/cmd_run.cc
  app/cmd_sweep.cc
  app/detector_args.cc
  app/eval_report.cc
  app/cmd_export_scene.cc
  app/frame_args.cc
)
target_compile_definitions(sparksim PRIVATE SPARKSIM_TOOLS_DIR="${SPARKSIM_SOURCE_DIR}/tools")
target_link_libraries(sparksim PRIVATE sparksim_sim sparksim_assets CLI11::CLI11 TBB::tbb benchmark::benchmark)
