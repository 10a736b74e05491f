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

# The oracle presets (detector/presets/*.yaml) compiled into the binary, so that
# `--detector oracle:paper_like` works from any directory; the files stay the one source.
set(ORACLE_PRESETS exact paper_like harsh)
list(LENGTH ORACLE_PRESETS _num_presets)
set(_presets "// Generated from detector/presets/*.yaml by sim/harness/CMakeLists.txt. Do not edit.\n")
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

target_link_libraries(sparksim_harness PUBLIC sparksim_dataset sparksim_detector
                                       PRIVATE TBB::tbb OpenImageIO::OpenImageIO)
