# The command-line tool: each cmd_*.cc binds one subcommand's flags to an options struct and
# calls one library function.
add_executable(sparksim
  main.cc
  bench_detector.cc
  cmd_asset.cc
  cmd_bench.cc
  cmd_dataset.cc
  cmd_detect.cc
  cmd_eval.cc
  cmd_export_scene.cc
  cmd_model.cc
  cmd_render.cc
  cmd_run.cc
  cmd_sweep.cc
  detector_args.cc
  eval_report.cc
  frame_args.cc
  option_flags.cc
)
target_link_libraries(sparksim PRIVATE sparksim_harness sparksim_eav24_generator CLI11::CLI11 TBB::tbb
                                       benchmark::benchmark)
# build/sim/sparksim, where scripts and docs find it.
set_target_properties(sparksim PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/sim)
install(TARGETS sparksim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
