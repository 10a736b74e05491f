cmake_minimum_required(VERSION 3.25)
project(sparksim VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# Position-independent code throughout: the Python module (python/) is a shared object that
# links the static libraries.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Floating-point results must not depend on the build: no -ffast-math, no FMA contraction
# that differs between translation units. -fno-math-errno changes no value (nothing reads
# errno) and -fno-trapping-math none either (no FP trap is ever enabled); together they let
# sqrt be an instruction and branches become selects, so shading loops are vectorised.
add_compile_options(-Wall -Wextra -Wno-unused-parameter -ffp-contract=off -fno-math-errno
                    -fno-trapping-math)

# SPARKSIM_SANITIZE=address,undefined builds everything instrumented (`./run sanitize`): every
# memory error and every undefined behaviour stops the program with a report.
set(SPARKSIM_SANITIZE "" CACHE STRING "Sanitizers to build with, e.g. address,undefined")
if(SPARKSIM_SANITIZE)
  add_compile_options(-fsanitize=${SPARKSIM_SANITIZE} -fno-sanitize-recover=all
                      -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=${SPARKSIM_SANITIZE})
endif()

# SPARKSIM_FUZZ builds the fuzz targets of fuzz/ (clang only, `./run fuzz`).
option(SPARKSIM_FUZZ "Build the libFuzzer targets (clang)" OFF)
if(SPARKSIM_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all -g)
  add_link_options(-fsanitize=address,undefined)
endif()

# SPARKSIM_DETECTOR_ONLY builds and tests the detector alone (what a car's stack lifts): plain
# geometry, the detector and its tests, with OpenCV, Eigen and nlohmann-json; no Embree,
# assimp, OpenImageIO, yaml-cpp or TBB.
option(SPARKSIM_DETECTOR_ONLY "Build only the geometry and detector libraries and their tests" OFF)

# Third-party packages (all from Debian 12; ./run installs them).
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core calib3d imgproc imgcodecs dnn)
find_package(nlohmann_json 3 REQUIRED)
find_package(Protobuf REQUIRED)  # libonnx's ModelProto
find_package(ONNX REQUIRED)

set(SPARKSIM_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR})

# `cmake --install build --prefix DIR`: DIR/bin/sparksim, the Python module in
# DIR/${SPARKSIM_INSTALL_PYTHONDIR}/ and the shipped data in DIR/share/sparksim/, in the source
# tree's layout (the data's install rules are at the end, the binary's in sim/app/, the module's
# in python/). The binary and the module find the data relative to themselves
# (sim/core/include/sparksim/core/data_dir.h).
include(GNUInstallDirs)
set(SPARKSIM_INSTALL_DATADIR ${CMAKE_INSTALL_DATADIR}/sparksim)
set(SPARKSIM_INSTALL_PYTHONDIR lib/python3/dist-packages CACHE STRING
    "Where cmake --install puts the Python module, relative to the prefix")

add_subdirectory(sim/geometry)
add_subdirectory(detector)

# The layering (docs/architecture.md), checked at every configure: what the detector builds on
# links none of the simulator's heavy dependencies, geometry writes no JSON, and of sim/ only
# the harness links the detector.
include(cmake/SparksimLayering.cmake)
function(sparksim_check_layering)
  set(heavy embree OpenImageIO::OpenImageIO assimp::assimp yaml-cpp TBB::tbb)
  foreach(target sparksim_geometry sparksim_kitti sparksim_detector)
    sparksim_forbid_links(TARGET ${target} FORBIDDEN ${heavy})
  endforeach()
  sparksim_forbid_links(TARGET sparksim_geometry FORBIDDEN nlohmann_json::nlohmann_json)
  if(TARGET sparksim_dataset)
    foreach(target sparksim_core sparksim_io sparksim_asset sparksim_scene sparksim_render
                   sparksim_dataset)
      sparksim_forbid_links(TARGET ${target} FORBIDDEN sparksim_detector)
    endforeach()
    # Only the Python module (python/) links Python: the libraries and the binary run without.
    foreach(target sparksim_core sparksim_geometry sparksim_sensor sparksim_io sparksim_asset
                   sparksim_scene sparksim_shading sparksim_render sparksim_dataset
                   sparksim_harness sparksim_detector sparksim_kitti sparksim)
      sparksim_forbid_links(TARGET ${target}
                            FORBIDDEN pybind11::module pybind11::headers Python::Module)
    endforeach()
  endif()
endfunction()

if(SPARKSIM_DETECTOR_ONLY)
  include(CTest)
  if(BUILD_TESTING)
    find_package(GTest REQUIRED)
    add_subdirectory(tests/detector)
  endif()
  sparksim_check_layering()
  return()
endif()

find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)
find_package(assimp REQUIRED)
find_package(TBB REQUIRED)
find_package(embree 3 REQUIRED)
find_package(OpenImageIO REQUIRED)
find_package(benchmark REQUIRED)

add_subdirectory(assets)
add_subdirectory(sim)
# SPARKSIM_PYTHON builds the Python module `sparksim` (python/, docs/python.md) with Debian's
# pybind11; not in sanitizer or fuzz builds (an instrumented module needs an instrumented
# interpreter).
option(SPARKSIM_PYTHON "Build the Python module sparksim (pybind11)" ON)
if(SPARKSIM_PYTHON AND NOT SPARKSIM_SANITIZE AND NOT SPARKSIM_FUZZ)
  add_subdirectory(python)
endif()
sparksim_check_layering()

if(SPARKSIM_FUZZ)
  add_subdirectory(fuzz)
  return()
endif()

# The shipped data, in the source tree's layout under share/sparksim/: what the binary's and the
# module's defaults and the YAML files' references name.
install(DIRECTORY detector/presets DESTINATION ${SPARKSIM_INSTALL_DATADIR}/detector
        FILES_MATCHING PATTERN "*.yaml")
install(DIRECTORY scenes scenarios DESTINATION ${SPARKSIM_INSTALL_DATADIR}
        FILES_MATCHING PATTERN "*.yaml")
install(DIRECTORY assets/cameras assets/models DESTINATION ${SPARKSIM_INSTALL_DATADIR}/assets
        FILES_MATCHING PATTERN "*.yaml" PATTERN "*.onnx" PATTERN "*.md" PATTERN "*.json")
install(FILES assets/eav24/eav24.glb DESTINATION ${SPARKSIM_INSTALL_DATADIR}/assets/eav24)
install(PROGRAMS tools/plot_sweep.py tools/plot_coverage.py
        DESTINATION ${SPARKSIM_INSTALL_DATADIR}/tools)

include(CTest)
if(BUILD_TESTING)
  find_package(GTest REQUIRED)
  add_subdirectory(tests/detector)
  add_subdirectory(tests)
endif()
