# The Python module `sparksim` (docs/python.md): frames, labels, the detector and the
# evaluator for Python and PyTorch, built on the same libraries as the command line. Debian's
# pybind11 for /usr/bin/python3; the module lands in build/python/ (PYTHONPATH=build/python).
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the module is built for")
endif()
find_package(Python 3 REQUIRED COMPONENTS Interpreter Development.Module)
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.10 CONFIG REQUIRED)

# NO_EXTRAS: no link-time optimisation (the libraries are not built with it) and no stripping.
pybind11_add_module(sparksim_python MODULE NO_EXTRAS
  src/module.cc
  src/errors.cc
  src/frames.cc
  src/numpy_image.cc
)
target_link_libraries(sparksim_python PRIVATE sparksim_harness TBB::tbb)
target_compile_definitions(sparksim_python PRIVATE SPARKSIM_VERSION="${PROJECT_VERSION}")
set_target_properties(sparksim_python PROPERTIES OUTPUT_NAME sparksim
                                                 LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
install(TARGETS sparksim_python LIBRARY DESTINATION ${SPARKSIM_INSTALL_PYTHONDIR})
# The interpreter the module is for: the tests run it (tests/CMakeLists.txt).
set(SPARKSIM_PYTHON_EXECUTABLE ${Python_EXECUTABLE} CACHE INTERNAL "")
