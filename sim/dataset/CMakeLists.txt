# sparksim_dataset: the frames of a source written as a dataset. Runs, shards, resume, the
# merge, and the dataset formats.
add_library(sparksim_dataset
  src/dataset.cc
)
target_include_directories(sparksim_dataset PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_definitions(sparksim_dataset PRIVATE SPARKSIM_VERSION="${PROJECT_VERSION}")
target_link_libraries(sparksim_dataset PUBLIC sparksim_render sparksim_scene sparksim_io
                                              sparksim_core
                                       PRIVATE TBB::tbb)
