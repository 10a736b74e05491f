# Fuzz targets (libFuzzer, clang): one per parser of user input, each linking only the library
# of its parser. Built with -DSPARKSIM_FUZZ=ON and clang (`./run fuzz`); every library is then
# instrumented for coverage and built with AddressSanitizer and UndefinedBehaviorSanitizer.
set(SPARKSIM_FUZZ_TARGETS
  "scene|sparksim_scene" "scenario|sparksim_scene" "random_frames|sparksim_scene"
  "sweep|sparksim_harness" "camera|sparksim_io" "labels_json|sparksim_io"
  "kitti|sparksim_kitti,sparksim_core,sparksim_geometry" "keypoints|sparksim_asset")
foreach(entry ${SPARKSIM_FUZZ_TARGETS})
  string(REGEX REPLACE "[|,]" ";" parts "${entry}")
  list(POP_FRONT parts name)
  add_executable(${name}_fuzz ${name}_fuzz.cc)
  target_link_libraries(${name}_fuzz PRIVATE ${parts})
  target_compile_definitions(${name}_fuzz PRIVATE SPARKSIM_SOURCE_DIR="${SPARKSIM_SOURCE_DIR}")
  target_link_options(${name}_fuzz PRIVATE -fsanitize=fuzzer)
endforeach()
