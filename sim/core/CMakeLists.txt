# sparksim_core: what every other library of the simulator uses. Errors that name the input
# (InputError), files written atomically, parallel loops that run to their end, strict YAML,
# the JSON writer (with its shortest-digits doubles), the in-memory image, the memory left to
# the process, the progress line of long runs and where the shipped data is found.
add_library(sparksim_core
  src/data_dir.cc
  src/error.cc
  src/file_lock.cc
  src/file_util.cc
  src/interrupt.cc
  src/json_writer.cc
  src/memory.cc
  src/parallel.cc
  src/progress.cc
  src/shortest_double.cc
  src/yaml_reader.cc
)
target_include_directories(sparksim_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sparksim_core PUBLIC yaml-cpp nlohmann_json::nlohmann_json
                                    PRIVATE TBB::tbb ${CMAKE_DL_LIBS})

# The installed data directory relative to the installed binary and Python module (data_dir.h):
# relative, so that a moved prefix still works.
cmake_path(ABSOLUTE_PATH SPARKSIM_INSTALL_DATADIR BASE_DIRECTORY ${CMAKE_INSTALL_PREFIX}
           OUTPUT_VARIABLE _data)
cmake_path(ABSOLUTE_PATH SPARKSIM_INSTALL_PYTHONDIR BASE_DIRECTORY ${CMAKE_INSTALL_PREFIX}
           OUTPUT_VARIABLE _python)
file(RELATIVE_PATH _data_from_bin ${CMAKE_INSTALL_FULL_BINDIR} ${_data})
file(RELATIVE_PATH _data_from_python ${_python} ${_data})
target_compile_definitions(sparksim_core PRIVATE SPARKSIM_DATA_FROM_BIN_DIR="${_data_from_bin}"
                                                 SPARKSIM_DATA_FROM_PYTHON_DIR="${_data_from_python}")
