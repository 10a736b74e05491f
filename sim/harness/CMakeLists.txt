# sparksim_harness: the SPARK detector run on the simulator's frames. Detector configuration,
# detection over frame directories, scenario runs with expectations, sweeps and the ablation.
# The only library of sim/ that links the detector.
add_library(sparksim_harness
  src/ablation.cc
  src/detector_config.cc
  src/detector_pipeline.cc
  src/metrics.cc
  src/scenario_run.cc
  src/sweep.cc
)
target_include_directories(sparksim_harness PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                            PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)

# YAML presets compiled into the binary, so that `--detector oracle:paper_like` and
# `--annotation paper` work from any directory; the files stay the one source.
#   sparksim_embed_yaml(HEADER VARIABLE DIR NAME...) writes generated/HEADER with
#   `kVARIABLE`, an array of {name, text} of DIR/NAME.yaml in the order given.
function(sparksim_embed_yaml header variable dir)
  list(LENGTH ARGN _count)
  set(_out "// Generated from ${dir}/*.yaml by sim/harness/CMakeLists.txt. Do not edit.\n")
  string(APPEND _out "#pragma once\n#include <array>\n#include <string_view>\n#include <utility>\n")
  string(APPEND _out "namespace sparksim {\ninline constexpr std::array<std::pair<std::string_view, ")
  string(APPEND _out "std::string_view>, ${_count}> ${variable} = {{\n")
  foreach(_name ${ARGN})
    set(_file ${SPARKSIM_SOURCE_DIR}/${dir}/${_name}.yaml)
    set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_file})
    file(READ ${_file} _yaml)
    string(APPEND _out "    {\"${_name}\", R\"sparksim_yaml(${_yaml})sparksim_yaml\"},\n")
  endforeach()
  string(APPEND _out "}};\n}  // namespace sparksim\n")
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/generated/${header}.new "${_out}")
  configure_file(${CMAKE_CURRENT_BINARY_DIR}/generated/${header}.new
                 ${CMAKE_CURRENT_BINARY_DIR}/generated/${header} COPYONLY)
endfunction()
sparksim_embed_yaml(oracle_presets.h kOraclePresets detector/presets exact paper_like harsh)
sparksim_embed_yaml(annotation_presets.h kAnnotationPresets detector/annotation paper)

target_link_libraries(sparksim_harness PUBLIC sparksim_dataset sparksim_detector
                                       PRIVATE TBB::tbb OpenImageIO::OpenImageIO)
