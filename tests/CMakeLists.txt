# Unit tests (GoogleTest) and end-to-end tests of the sparksim binary (CTest).
include(GoogleTest)

# The unit tests mirror the libraries of sim/: tests/<library>/ tests sim/<library>/.
add_executable(sparksim_tests
  core/data_dir_test.cc
  core/file_util_test.cc
  core/progress_test.cc
  core/shortest_double_test.cc
  core/yaml_reader_test.cc
  geometry/camera_test.cc
  geometry/convex_hull_test.cc
  geometry/trajectory_test.cc
  io/coco_format_test.cc
  io/image_io_test.cc
  io/kitti_format_test.cc
  io/labels_json_test.cc
  io/yolo_format_test.cc
  asset/asset_test.cc
  asset/eav24_generator_test.cc
  asset/wheels_test.cc
  scene/random_frames_test.cc
  scene/scenario_test.cc
  scene/track_test.cc
  render/floodlight_render_test.cc
  render/frame_test.cc
  render/labeler_test.cc
  render/pbr_shading_test.cc
  render/photosite_test.cc
  render/render_label_consistency_test.cc
  render/renderer_test.cc
  render/scene_export_test.cc
  render/shutter_test.cc
  render/texture_render_test.cc
  render/world_test.cc
  sensor/sensor_test.cc
  shading/bsdf_test.cc
  shading/lights_test.cc
  shading/sky_test.cc
  shading/texture_test.cc
  dataset/dataset_format_test.cc
  dataset/dataset_test.cc
  harness/detector_pipeline_test.cc
  harness/frame_identity_test.cc
  harness/metrics_test.cc
  harness/sweep_test.cc
)
target_include_directories(sparksim_tests PRIVATE support)
target_link_libraries(sparksim_tests PRIVATE sparksim_harness sparksim_shading
                                             sparksim_eav24_generator
                                             GTest::gtest_main GTest::gmock assimp::assimp
                                             opencv_imgproc TBB::tbb)
target_compile_definitions(sparksim_tests PRIVATE
  SPARKSIM_SOURCE_DIR="${SPARKSIM_SOURCE_DIR}"
  SPARKSIM_BINARY="$<TARGET_FILE:sparksim>")
gtest_discover_tests(sparksim_tests DISCOVERY_TIMEOUT 60)

# End-to-end tests of the command-line contract (exit codes and messages).
set(SPARKSIM_EXE $<TARGET_FILE:sparksim>)
set(EXPECT ${CMAKE_CURRENT_SOURCE_DIR}/cli/cli_expect.sh)
set(CLI_OUT ${CMAKE_BINARY_DIR}/cli_test_out)
file(MAKE_DIRECTORY ${CLI_OUT})

# scenarios/ also holds a random dataset configuration, sweeps and the ablation: not
# scenarios (the same rule as ScenarioFilesIn, sim/harness/include/sparksim/harness/scenario_run.h).
file(GLOB SHIPPED_SCENARIOS ${SPARKSIM_SOURCE_DIR}/scenarios/*.yaml)
list(FILTER SHIPPED_SCENARIOS EXCLUDE REGEX "/(random[^/]*|[^/]*sweep[^/]*|ablation)\\.yaml$")

# The committed car is what the generator builds today.
add_test(NAME asset_glb_up_to_date
  COMMAND sh -c "\"$1\" asset build --out \"$2\" && cmp \"$2\" \"$3\" || \
{ echo 'assets/eav24/eav24.glb is stale: run sparksim asset build --out assets/eav24/eav24.glb'; exit 1; }"
          sh ${SPARKSIM_EXE} ${CLI_OUT}/eav24.glb ${SPARKSIM_SOURCE_DIR}/assets/eav24/eav24.glb)
add_test(NAME cli_asset_info
  COMMAND ${EXPECT} 0 "\"name\": \"wheel_front_left\"" ${SPARKSIM_EXE} asset info
          ${SPARKSIM_SOURCE_DIR}/assets/eav24/eav24.glb)
add_test(NAME cli_asset_info_missing_file
  COMMAND ${EXPECT} 2 "/nonexistent/car.glb" ${SPARKSIM_EXE} asset info /nonexistent/car.glb)
add_test(NAME cli_asset_info_bad_scale
  COMMAND ${EXPECT} 2 "scale" ${SPARKSIM_EXE} asset info --scale -1
          ${SPARKSIM_SOURCE_DIR}/assets/eav24/eav24.glb)
add_test(NAME cli_asset_project
  COMMAND ${EXPECT} 0 "\"in_image\": true" ${SPARKSIM_EXE} asset project
          ${SPARKSIM_SOURCE_DIR}/assets/eav24/eav24.glb
          --camera ${SPARKSIM_SOURCE_DIR}/assets/cameras/eav24_front_left.yaml --distance-m 20)
add_test(NAME cli_asset_project_bad_camera_key
  COMMAND ${EXPECT} 2 "bad_camera.yaml:2: key 'focal_px'" ${SPARKSIM_EXE} asset project
          ${SPARKSIM_SOURCE_DIR}/assets/eav24/eav24.glb
          --camera ${CMAKE_CURRENT_SOURCE_DIR}/fixtures/bad_camera.yaml)
add_test(NAME cli_unknown_subcommand COMMAND ${EXPECT} 2 "" ${SPARKSIM_EXE} frobnicate)
add_test(NAME cli_help COMMAND ${EXPECT} 0 "asset" ${SPARKSIM_EXE} --help)
add_test(NAME cli_export_scene_missing_scene
  COMMAND ${EXPECT} 2 "/nonexistent/scene.yaml" ${SPARKSIM_EXE} export-scene
          --scene /nonexistent/scene.yaml
          --camera ${SPARKSIM_SOURCE_DIR}/assets/cameras/eav24_front_left.yaml
          --asset ${SPARKSIM_SOURCE_DIR}/assets/eav24/eav24.glb --out ${CLI_OUT}/missing_scene.glb)

# sparksim render: one small frame end to end, and its bad inputs.
set(RENDER_COMMON --camera ${SPARKSIM_SOURCE_DIR}/assets/cameras/eav24_front_left.yaml
                  --asset ${SPARKSIM_SOURCE_DIR}/assets/eav24/eav24.glb)
add_test(NAME cli_render_frame
  COMMAND sh -c "\"$@\" && test -s \"$0/rgb.png\" && test -s \"$0/depth.exr\" && \
test -s \"$0/ids.png\" && test -s \"$0/labels.json\" && test -s \"$0/overlay.png\" && \
grep -q '\"in_view\": true' \"$0/labels.json\""
          ${CLI_OUT}/render ${SPARKSIM_EXE} render
          --scene ${SPARKSIM_SOURCE_DIR}/scenes/yas_marina_straight.yaml ${RENDER_COMMON}
          --ego s=50 --car s=70,d=1,yaw_deg=20 --resolution-scale 0.25 --out ${CLI_OUT}/render)
# Through the rolling-shutter camera with the ego and a car moving: label times in labels.json.
add_test(NAME cli_render_rolling_shutter
  COMMAND sh -c "\"$@\" && grep -q '\"label_time_s\"' \"$0/labels.json\" && test -s \"$0/rgb.png\""
          ${CLI_OUT}/render_rolling ${SPARKSIM_EXE} render
          --scene ${SPARKSIM_SOURCE_DIR}/scenes/yas_marina_straight.yaml
          --camera ${SPARKSIM_SOURCE_DIR}/assets/cameras/eav24_front_left_rolling.yaml
          --asset ${SPARKSIM_SOURCE_DIR}/assets/eav24/eav24.glb
          --ego s=100,speed_mps=70,yaw_rate_deg_s=60 --car s=113,d=2,speed_mps=45,lateral_mps=-6
          --resolution-scale 0.25 --out ${CLI_OUT}/render_rolling)
# Through the imx728_like sensor: the image is developed from the photosites (a 2x mosaic)
# and the labels carry the camera's motion for row-time-aware PnP, which `detect` then uses.
add_test(NAME cli_render_imx728_sensor
  COMMAND sh -c "\"$@\" && grep -q '\"camera_motion\"' \"$0/labels.json\" && test -s \"$0/rgb.png\" && \
\"$1\" detect --frames \"$0\" --out \"$0.detect\" --pnp-row-time rotation --force \
--asset ${SPARKSIM_SOURCE_DIR}/assets/eav24/eav24.glb && \
grep -q '\"row_time\": \"rotation\"' \"$0.detect/summary.json\""
          ${CLI_OUT}/render_imx728 ${SPARKSIM_EXE} render
          --scene ${SPARKSIM_SOURCE_DIR}/scenes/yas_marina_straight.yaml
          --camera ${SPARKSIM_SOURCE_DIR}/assets/cameras/eav24_front_left_imx728.yaml
          --asset ${SPARKSIM_SOURCE_DIR}/assets/eav24/eav24.glb
          --ego s=100,speed_mps=70,yaw_rate_deg_s=20 --car s=120,d=2,speed_mps=60
          --resolution-scale 0.25 --out ${CLI_OUT}/render_imx728)
# A random dataset through the imx728_like sensor with per-frame sensor draws.
add_test(NAME cli_dataset_random_imx728
  COMMAND sh -c "\"$@\" && grep -q '\"white_balance_scale\"' \"$0/dataset.json\" && \
test -s \"$0/images/test/000000.jpg\" -o -s \"$0/images/train/000000.jpg\" -o -s \"$0/images/val/000000.jpg\""
          ${CLI_OUT}/dataset_imx728 ${SPARKSIM_EXE} dataset
          --random ${SPARKSIM_SOURCE_DIR}/scenarios/random_imx728.yaml
          --asset ${SPARKSIM_SOURCE_DIR}/assets/eav24/eav24.glb --frames 2 --seed 1
          --resolution-scale 0.25 --format yolo --force --out ${CLI_OUT}/dataset_imx728)
# The shipped randomised appearance: its keys reach dataset.json, and a night frame renders.
add_test(NAME cli_dataset_random_appearance
  COMMAND sh -c "\"$@\" && grep -q '\"appearance\"' \"$0/dataset.json\" && \
grep -q '\"night\"' \"$0/dataset.json\" && ls \"$0\"/images/*/000003.jpg >/dev/null"
          ${CLI_OUT}/dataset_appearance ${SPARKSIM_EXE} dataset
          --random ${SPARKSIM_SOURCE_DIR}/scenarios/random_appearance.yaml
          --asset ${SPARKSIM_SOURCE_DIR}/assets/eav24/eav24.glb --frames 4 --seed 5
          --resolution-scale 0.25 --format yolo --force --out ${CLI_OUT}/dataset_appearance)
# --frames A:B writes every frame into OUT/NNNNNN/ as the help says, a range of one frame too.
add_test(NAME cli_render_frames_range_of_one
  COMMAND sh -c "rm -rf \"$0\" && \"$@\" && test -s \"$0/000003/labels.json\" && test ! -e \"$0/labels.json\""
          ${CLI_OUT}/render_frames_one ${SPARKSIM_EXE} render
          --scenario ${SPARKSIM_SOURCE_DIR}/scenarios/approach_120m.yaml
          --asset ${SPARKSIM_SOURCE_DIR}/assets/eav24/eav24.glb --frames 3:4
          --resolution-scale 0.125 --out ${CLI_OUT}/render_frames_one)
add_test(NAME cli_render_bad_sensor_key
  COMMAND ${EXPECT} 2 "bad_camera_sensor_key.yaml:7: key 'sensor.read_noise'" ${SPARKSIM_EXE}
          render --scene ${SPARKSIM_SOURCE_DIR}/scenes/yas_marina_straight.yaml
          --camera ${CMAKE_CURRENT_SOURCE_DIR}/fixtures/bad_camera_sensor_key.yaml
          --asset ${SPARKSIM_SOURCE_DIR}/assets/eav24/eav24.glb --out ${CLI_OUT}/bad_sensor)
add_test(NAME cli_detect_bad_row_time
  COMMAND ${EXPECT} 2 "--pnp-row-time" ${SPARKSIM_EXE} detect --frames ${CLI_OUT}/render_imx728
          --pnp-row-time sideways --out ${CLI_OUT}/bad_row_time)
add_test(NAME cli_render_bad_rate_key
  COMMAND ${EXPECT} 2 "--car speed.*expected one of s, d, yaw_deg, livery, speed_mps" ${SPARKSIM_EXE}
          render --scene ${SPARKSIM_SOURCE_DIR}/scenes/yas_marina_straight.yaml ${RENDER_COMMON}
          --car s=40,speed=3 --out ${CLI_OUT}/bad_rate)
add_test(NAME cli_render_unknown_scene_key
  COMMAND ${EXPECT} 2 "bad_scene_unknown_key.yaml:5: key 'track.banking_deg'" ${SPARKSIM_EXE}
          render --scene ${CMAKE_CURRENT_SOURCE_DIR}/fixtures/bad_scene_unknown_key.yaml
          ${RENDER_COMMON} --out ${CLI_OUT}/bad_scene)
add_test(NAME cli_render_car_off_track
  COMMAND ${EXPECT} 2 "--car s" ${SPARKSIM_EXE} render
          --scene ${SPARKSIM_SOURCE_DIR}/scenes/yas_marina_straight.yaml ${RENDER_COMMON}
          --car s=99999 --out ${CLI_OUT}/off_track)
add_test(NAME cli_render_bad_livery
  COMMAND ${EXPECT} 2 "--car livery" ${SPARKSIM_EXE} render
          --scene ${SPARKSIM_SOURCE_DIR}/scenes/yas_marina_straight.yaml ${RENDER_COMMON}
          --car s=40,livery=nope --out ${CLI_OUT}/bad_livery)
add_test(NAME cli_render_missing_scene
  COMMAND ${EXPECT} 2 "/nonexistent/scene.yaml" ${SPARKSIM_EXE} render
          --scene /nonexistent/scene.yaml ${RENDER_COMMON} --out ${CLI_OUT}/missing)
add_test(NAME cli_render_negative_width
  COMMAND ${EXPECT} 2 "bad_scene_negative_width.yaml:4: key 'track.width'" ${SPARKSIM_EXE}
          render --scene ${CMAKE_CURRENT_SOURCE_DIR}/fixtures/bad_scene_negative_width.yaml
          ${RENDER_COMMON} --out ${CLI_OUT}/bad_width)
add_test(NAME cli_render_arc_radius_below_half_width
  COMMAND ${EXPECT} 2 "bad_scene_small_radius.yaml:9: key 'segments\\[1\\].radius'" ${SPARKSIM_EXE}
          render --scene ${CMAKE_CURRENT_SOURCE_DIR}/fixtures/bad_scene_small_radius.yaml
          ${RENDER_COMMON} --out ${CLI_OUT}/bad_radius)

# sparksim dataset: shards + merge equal the unsharded run; SIGKILL + --resume equals an
# uninterrupted run; a non-empty or differently configured output directory is refused.
add_test(NAME dataset_shard_merge_resume
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/dataset_shard_resume.sh ${SPARKSIM_EXE}
          ${SPARKSIM_SOURCE_DIR} ${CLI_OUT}/dataset_shard_resume)
set_tests_properties(dataset_shard_merge_resume PROPERTIES TIMEOUT 300)
# The write-safety model: --force on foreign directories, detect into its input, damaged
# frames found by resume and merge, signals, kill -9, a full disk, concurrent writers.
add_test(NAME dataset_write_safety
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/write_safety.sh ${SPARKSIM_EXE}
          ${SPARKSIM_SOURCE_DIR} ${CLI_OUT}/write_safety)
set_tests_properties(dataset_write_safety PROPERTIES TIMEOUT 600)
# Scenario regression: every shipped scenario passes `sparksim run` (labels only, with the
# detector its expect: block names), one fully rendered; each injected detector fault fails it.
foreach(scenario ${SHIPPED_SCENARIOS})
  get_filename_component(name ${scenario} NAME_WE)
  add_test(NAME scenario_run_${name}
    COMMAND ${EXPECT} 0 "=> passed" ${SPARKSIM_EXE} run ${scenario} --labels-only
            --asset ${SPARKSIM_SOURCE_DIR}/assets/eav24/eav24.glb --out ${CLI_OUT}/run/${name})
endforeach()
add_test(NAME scenario_run_rendered_approach_120m
  COMMAND ${EXPECT} 0 "=> passed" ${SPARKSIM_EXE} run
          ${SPARKSIM_SOURCE_DIR}/scenarios/approach_120m.yaml --edge-spp 4
          --asset ${SPARKSIM_SOURCE_DIR}/assets/eav24/eav24.glb --out ${CLI_OUT}/run_rendered)
set_tests_properties(scenario_run_rendered_approach_120m PROPERTIES TIMEOUT 600)
foreach(fault distortion visibility keypoint-order)
  add_test(NAME scenario_run_fault_${fault}
    COMMAND ${EXPECT} 1 "FAIL" ${SPARKSIM_EXE} run ${SPARKSIM_SOURCE_DIR}/scenarios --labels-only
            --inject-fault ${fault} --asset ${SPARKSIM_SOURCE_DIR}/assets/eav24/eav24.glb
            --out ${CLI_OUT}/run_fault_${fault})
  set_tests_properties(scenario_run_fault_${fault} PROPERTIES TIMEOUT 600)
endforeach()
# The shipped keypoint network handed BGR instead of RGB fails its scenario.
add_test(NAME scenario_run_network_fault_channel_order
  COMMAND ${EXPECT} 1 "FAIL" ${SPARKSIM_EXE} run ${SPARKSIM_SOURCE_DIR}/scenarios/network_near.yaml
          --inject-fault channel-order --asset ${SPARKSIM_SOURCE_DIR}/assets/eav24/eav24.glb
          --out ${CLI_OUT}/run_network_fault_channel_order)
set_tests_properties(scenario_run_network_fault_channel_order PROPERTIES TIMEOUT 600)
# The progress line: redrawn in place on a terminal (a pty), plain lines in a log, none with
# --quiet, and the same output files whatever the display.
add_test(NAME cli_progress
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/progress.sh ${SPARKSIM_EXE} ${SPARKSIM_SOURCE_DIR}
          ${CLI_OUT}/progress)
set_tests_properties(cli_progress PROPERTIES TIMEOUT 300)
add_test(NAME cli_detect
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/detect_cli.sh ${SPARKSIM_EXE} ${SPARKSIM_SOURCE_DIR}
          ${CLI_OUT}/detect)
set_tests_properties(cli_detect PROPERTIES TIMEOUT 300)
# `sparksim model check` on a stock YOLO11 export passes; without the attention rewrite its
# self-check (fusion on against fusion off) catches OpenCV's fusion bug and exits 1.
add_test(NAME cli_model_check_yolo11
  COMMAND sh -c "cd \"$0\" && \"$@\" | grep -q '^PASS'" ${SPARKSIM_SOURCE_DIR} ${SPARKSIM_EXE}
          model check ${SPARKSIM_SOURCE_DIR}/tests/fixtures/ultralytics/yolo11t_pose_384x640_opset12.onnx)
add_test(NAME cli_model_check_catches_the_fusion_bug
  COMMAND ${EXPECT} 1 "FAIL: OpenCV's fused network disagrees" ${SPARKSIM_EXE} model check
          ${SPARKSIM_SOURCE_DIR}/tests/fixtures/ultralytics/yolo11t_pose_640.onnx
          --no-safe-attention
          --image ${SPARKSIM_SOURCE_DIR}/tests/fixtures/ultralytics/frame_0.png)
add_test(NAME cli_model_check_not_a_model
  COMMAND ${EXPECT} 2 "README.md.*not an ONNX model" ${SPARKSIM_EXE} model check
          ${SPARKSIM_SOURCE_DIR}/README.md --image ${SPARKSIM_SOURCE_DIR}/tests/fixtures/ultralytics/frame_0.png)
# sparksim run --junit: JUnit XML that CI servers read, a test case per check.
add_test(NAME cli_run_junit
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/run_junit.sh ${SPARKSIM_EXE} ${SPARKSIM_SOURCE_DIR}
          ${CLI_OUT}/run_junit)
# `cmake --install` into a prefix that is then moved: the installed binary (and the Python
# module, when it is built) find the installed data relative to themselves.
set(INSTALLED_PYTHON)
if(TARGET sparksim_python)
  set(INSTALLED_PYTHON ${SPARKSIM_PYTHON_EXECUTABLE} ${SPARKSIM_INSTALL_PYTHONDIR})
endif()
add_test(NAME cli_install_moved_prefix
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/install.sh ${SPARKSIM_EXE} ${SPARKSIM_SOURCE_DIR}
          ${CLI_OUT}/install ${CMAKE_COMMAND} ${CMAKE_BINARY_DIR} ${INSTALLED_PYTHON})
set_tests_properties(cli_install_moved_prefix PROPERTIES TIMEOUT 300)
# The README's and docs' relative links resolve.
add_test(NAME doc_links COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/doc_links.sh ${SPARKSIM_SOURCE_DIR})
add_test(NAME cli_eval_kitti_classes
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/kitti_classes.sh ${SPARKSIM_EXE} ${SPARKSIM_SOURCE_DIR}
          ${CLI_OUT}/kitti_classes)
add_test(NAME cli_detect_annotation
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/annotation.sh ${SPARKSIM_EXE} ${SPARKSIM_SOURCE_DIR}
          ${CLI_OUT}/annotation)
add_test(NAME cli_eval_gt_policy
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/cli/gt_policy.sh ${SPARKSIM_EXE} ${SPARKSIM_SOURCE_DIR}
          ${CLI_OUT}/gt_policy)
add_test(NAME cli_dataset_bad_format
  COMMAND ${EXPECT} 2 "--format" ${SPARKSIM_EXE} dataset
          --random ${SPARKSIM_SOURCE_DIR}/scenarios/random_default.yaml --frames 2
          --asset ${SPARKSIM_SOURCE_DIR}/assets/eav24/eav24.glb --format yolo,voc
          --out ${CLI_OUT}/dataset_bad_format)
add_test(NAME cli_dataset_bad_shard
  COMMAND ${EXPECT} 2 "--shard" ${SPARKSIM_EXE} dataset
          --random ${SPARKSIM_SOURCE_DIR}/scenarios/random_default.yaml --frames 2
          --asset ${SPARKSIM_SOURCE_DIR}/assets/eav24/eav24.glb --shard 2/2
          --out ${CLI_OUT}/dataset_bad_shard)
add_test(NAME cli_dataset_merge_not_a_dataset
  COMMAND ${EXPECT} 2 "no dataset.json" ${SPARKSIM_EXE} dataset merge ${CMAKE_CURRENT_SOURCE_DIR})

# Scenarios: every shipped scenario renders its first frame; bad scenario files are exit 2
# with file, line and key.
foreach(scenario ${SHIPPED_SCENARIOS})
  get_filename_component(name ${scenario} NAME_WE)
  add_test(NAME scenario_renders_${name}
    COMMAND sh -c "\"$@\" && test -s \"$0/rgb.png\" && test -s \"$0/labels.json\""
            ${CLI_OUT}/scenario_${name} ${SPARKSIM_EXE} render --scenario ${scenario} --frame 0
            --asset ${SPARKSIM_SOURCE_DIR}/assets/eav24/eav24.glb --resolution-scale 0.25
            --out ${CLI_OUT}/scenario_${name})
endforeach()
add_test(NAME cli_render_scenario_frames
  COMMAND sh -c "\"$@\" && test -s \"$0/000002/labels.json\" && test ! -e \"$0/000003\" && \
grep -q '\"frame\": 2' \"$0/000002/labels.json\""
          ${CLI_OUT}/scenario_frames ${SPARKSIM_EXE} render
          --scenario ${SPARKSIM_SOURCE_DIR}/scenarios/approach_120m.yaml --frames 0:3
          --asset ${SPARKSIM_SOURCE_DIR}/assets/eav24/eav24.glb --resolution-scale 0.2
          --out ${CLI_OUT}/scenario_frames)
set(BAD_SCENARIO ${CMAKE_CURRENT_SOURCE_DIR}/fixtures)
foreach(case
    "unknown_key|bad_scenario_unknown_key.yaml:9: key 'opponents\\[0\\].speed_mp'"
    "keyframe_order|bad_scenario_keyframe_order.yaml:12: key 'opponents\\[1\\].keyframes\\[2\\].t'"
    "overlap|bad_scenario_overlap.yaml:8: key 'opponents\\[1\\]'.*overlaps the ego"
    "missing_scene|bad_scenario_missing_scene.yaml:3: key 'scene'.*not found"
    "off_track|bad_scenario_off_track.yaml:7: key 'opponents\\[0\\]'.*off the open track"
    "short_keyframes|bad_scenario_short_keyframes.yaml:12: key 'opponents\\[0\\].keyframes\\[2\\].t'")
  string(REPLACE "|" ";" parts "${case}")
  list(GET parts 0 name)
  list(GET parts 1 pattern)
  add_test(NAME cli_bad_scenario_${name}
    COMMAND ${EXPECT} 2 "${pattern}" ${SPARKSIM_EXE} render
            --scenario ${BAD_SCENARIO}/bad_scenario_${name}.yaml
            --asset ${SPARKSIM_SOURCE_DIR}/assets/eav24/eav24.glb --out ${CLI_OUT}/bad_scenario)
  add_test(NAME cli_dataset_bad_scenario_${name}
    COMMAND ${EXPECT} 2 "${pattern}" ${SPARKSIM_EXE} dataset
            --scenario ${BAD_SCENARIO}/bad_scenario_${name}.yaml --format yolo
            --asset ${SPARKSIM_SOURCE_DIR}/assets/eav24/eav24.glb --out ${CLI_OUT}/bad_scenario_ds)
endforeach()
# Values a lax parser would take: a negative seed (an unsigned parse wraps it to 2^64 - 1),
# a frame count beyond the bound.
foreach(case
    "negative_seed|--seed: a seed is a whole number|--seed;-1"
    "seed_overflow|--seed: a seed is a whole number|--seed;18446744073709551616"
    "too_many_frames|--frames.*at most 100000000 frames|--frames;1000000000000")
  string(REPLACE "|" ";" parts "${case}")
  list(GET parts 0 name)
  list(GET parts 1 pattern)
  list(SUBLIST parts 2 -1 flags)
  add_test(NAME cli_dataset_bounds_${name}
    COMMAND ${EXPECT} 2 "${pattern}" ${SPARKSIM_EXE} dataset
            --random ${SPARKSIM_SOURCE_DIR}/scenarios/random_default.yaml --labels-only
            --format coco --asset ${SPARKSIM_SOURCE_DIR}/assets/eav24/eav24.glb ${flags}
            --out ${CLI_OUT}/dataset_bounds_${name})
endforeach()
add_test(NAME cli_dataset_scenario_labels_only
  COMMAND sh -c "\"$@\" && test -s \"$0/manifest.json\" && test -s \"$0/labels/test/000000.txt\""
          ${CLI_OUT}/dataset_scenario ${SPARKSIM_EXE} dataset
          --scenario ${SPARKSIM_SOURCE_DIR}/scenarios/car_train.yaml --labels-only --force
          --format yolo,kitti,coco --asset ${SPARKSIM_SOURCE_DIR}/assets/eav24/eav24.glb
          --out ${CLI_OUT}/dataset_scenario)
# A packed labels-only dataset (--pack): 30 frames in packs of 8, read back by `detect`, which
# writes one detections file per frame; a bad pack size is exit 2 naming --pack.
add_test(NAME cli_dataset_packed_then_detect
  COMMAND sh -c "\"$1\" dataset --random \"$2/scenarios/random_default.yaml\" --asset \"$3\" \
--frames 30 --seed 9 --format coco --labels-only --pack 8 --force --out \"$4/ds\" && \
test -s \"$4/ds/gt/000024.jsonl\" && test ! -e \"$4/ds/gt/000001.json\" && \
\"$1\" detect --frames \"$4/ds\" --asset \"$3\" --force --out \"$4/det\" && \
test \"$(ls \"$4/det/detections\" | wc -l)\" -eq 30"
          sh ${SPARKSIM_EXE} ${SPARKSIM_SOURCE_DIR} ${SPARKSIM_SOURCE_DIR}/assets/eav24/eav24.glb
          ${CLI_OUT}/dataset_packed)
add_test(NAME cli_dataset_bad_pack
  COMMAND ${EXPECT} 2 "--pack" ${SPARKSIM_EXE} dataset
          --random ${SPARKSIM_SOURCE_DIR}/scenarios/random_default.yaml --frames 3 --format coco
          --labels-only --pack 0 --asset ${SPARKSIM_SOURCE_DIR}/assets/eav24/eav24.glb
          --out ${CLI_OUT}/bad_pack)
# `sparksim render --random R --seed S --frame K` renders exactly the dataset's image of frame K.
add_test(NAME cli_render_random_frame_equals_dataset_image
  COMMAND sh -c "\"$1\" dataset --random \"$2/scenarios/random_default.yaml\" --asset \"$3\" \
--frames 3 --seed 4 --format yolo --resolution-scale 0.2 --force --out \"$4/ds\" && \
\"$1\" render --random \"$2/scenarios/random_default.yaml\" --asset \"$3\" --seed 4 --frame 2 \
--resolution-scale 0.2 --format jpg --out \"$4/render\" && \
cmp \"$4/render/rgb.jpg\" \"$4\"/ds/images/*/000002.jpg"
          sh ${SPARKSIM_EXE} ${SPARKSIM_SOURCE_DIR} ${SPARKSIM_SOURCE_DIR}/assets/eav24/eav24.glb
          ${CLI_OUT}/render_equals_dataset)

# Instrumented builds (SPARKSIM_SANITIZE, `./run sanitize`) run 3-5 times slower: every test's
# time limit is five times its own.
if(SPARKSIM_SANITIZE)
  get_property(all_tests DIRECTORY PROPERTY TESTS)
  foreach(test ${all_tests})
    get_test_property(${test} TIMEOUT timeout)
    if(NOT timeout)
      set(timeout 1500)
    endif()
    math(EXPR timeout "${timeout} * 5")
    set_tests_properties(${test} PROPERTIES TIMEOUT ${timeout})
  endforeach()
endif()

# The Python module's pytest suite (tests/python/, docs/python.md), the module on PYTHONPATH.
# python_threads times two threads against one, so it runs alone.
if(TARGET sparksim_python)
  set(PYTEST_ENV "PYTHONPATH=$<TARGET_FILE_DIR:sparksim_python>" "PYTHONDONTWRITEBYTECODE=1"
                 "SPARKSIM_BINARY=$<TARGET_FILE:sparksim>" "SPARKSIM_SOURCE_DIR=${SPARKSIM_SOURCE_DIR}")
  foreach(suite frames detector dataloader threads)
    add_test(NAME python_${suite}
      COMMAND ${SPARKSIM_PYTHON_EXECUTABLE} -m pytest -q -s -p no:cacheprovider
              ${CMAKE_CURRENT_SOURCE_DIR}/python/test_${suite}.py)
    set_tests_properties(python_${suite} PROPERTIES ENVIRONMENT "${PYTEST_ENV}")
  endforeach()
  # Reported as skipped, not passed, when the machine has no second core free to time.
  set_tests_properties(python_threads PROPERTIES RUN_SERIAL TRUE
                                                 SKIP_REGULAR_EXPRESSION "[0-9]+ skipped")
endif()
