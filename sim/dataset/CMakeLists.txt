# sparksim_dataset: the frames of a source written as a dataset. Runs, shards, resume, the
# merge, and the dataset formats (one adapter per format, in the registry of
# dataset_format.cc).
find_package(ZLIB REQUIRED)
add_library(sparksim_dataset
  src/dataset.cc
  src/dataset_format.cc
  src/format_coco.cc
  src/format_images.cc
  src/format_kitti.cc
  src/format_yolo.cc
  src/journal.cc
  src/layout.cc
  src/merge.cc
)
target_include_directories(sparksim_dataset PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_definitions(sparksim_dataset PRIVATE SPARKSIM_VERSION="${PROJECT_VERSION}")
target_link_libraries(sparksim_dataset PUBLIC sparksim_render sparksim_scene sparksim_io
                                              sparksim_core
                                       PRIVATE TBB::tbb ZLIB::ZLIB)
