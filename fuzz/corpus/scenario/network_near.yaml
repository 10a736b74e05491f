# network_near: the shipped keypoint network on rendered frames. The opponent drives ahead on
# the straight of Yas Marina, 2.5 m to the left of the ego's line, and the ego closes from 30 m
# to 6 m (centre to centre) in 2.4 s: the range where assets/models/spark_tiny.onnx (input
# 512 x 288) sees the car at 40 to 200 px and is expected to work. A broken decoder, letterbox
# or channel order, or a model that no longer finds cars, fails this scenario in CI
# (scenario_run_network_near). Keys: sim/scene/include/sparksim/scene/scenario.h and docs/scenarios.md.
name: network_near
description: >-
  The trained keypoint network on rendered frames: opponent ahead 2.5 m to the left, closing
  from 30 m to 6 m (rear three-quarter view).
scene: ../scenes/yas_marina_straight.yaml
camera: ../assets/cameras/eav24_front_left.yaml
rate_hz: 10
duration_s: 2.4                  # 25 frames

ego: {s: 100, d: 0, speed_mps: 60}
opponents:
  - name: red
    livery: red
    s: 130                       # 30 m ahead at t = 0, 6 m ahead at t = 2.4 s
    d: 2.5
    speed_mps: 50

# Limits, set from the run of `sparksim run scenarios/network_near.yaml` (rendered, seed 0;
# rendering and network are deterministic): found 2D 0.1 below, keypoint errors about 20-25 %
# above, recall 0.09 below, ATE 30 % above, AOE 1.35 x. Measured: found 2D 1.00; keypoint error
# median 12.6 px (0-10 m 45.3, 10-20 m 13.6, 20-30 m 8.3); recall 0.24, ATE 1.11 m, AOE 2.6 deg.
# The network handed BGR instead of RGB (scenario_run_network_fault_channel_order) still finds
# every car, its keypoints 20-45 % worse (17.0 px, 20-30 m 11.9 px) and AOE 3.8 deg: the limits
# are tight enough to catch it. A broken decoder finds nothing and misses every limit. (A wrong
# letterbox cannot show here: 1920 x 1080 fills the 512 x 288 input exactly.)
expect:
  detector: onnx:../assets/models/spark_tiny.onnx
  min_found_2d: 0.9
  max_keypoint_error_px: 15
  min_recall: 0.15
  max_ate_m: 1.45
  max_aoe_deg: 3.5
  range_bins:
    - {range_m: [0, 10], min_found_2d: 0.9, max_keypoint_error_px: 55}
    - {range_m: [10, 20], min_found_2d: 0.9, max_keypoint_error_px: 16.5}
    - {range_m: [20, 30], min_found_2d: 0.9, max_keypoint_error_px: 10.5}
