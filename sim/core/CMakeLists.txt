# sparksim_core: what every other library of the simulator uses. Errors that name the input
# (InputError), files written atomically, parallel loops that run to their end, strict YAML,
# the JSON writer (with its shortest-digits doubles), the in-memory image, the memory left to
# the process and the progress line of long runs.
add_library(sparksim_core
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
target_link_libraries(sparksim_core PUBLIC yaml-cpp nlohmann_json::nlohmann_json PRIVATE TBB::tbb)
