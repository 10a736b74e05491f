# approach_120m: range. The opponent drives straight ahead on the long
# straight of Yas Marina, 2 m to the left of the ego's line; the ego is 20 m/s faster and
# closes from 120 m to 8 m (centre to centre, along the track) in 5.6 s. Tests detection and
# PnP accuracy against range, from about 22 x 8 px at 120 m to a car a fifth of the image
# wide, seen from behind. (The 2 m offset matters: from straight behind, the wheel keypoints
# on the outer faces of the wheels are hidden by the car itself and only 3 keypoints (top
# camera, rear wing) are visible, too few for PnP; 2 m to the side, 4 to 6 are.)
# Keys: sim/scene/include/sparksim/scene/scenario.h and docs/scenarios.md.
name: approach_120m
description: >-
  Opponent ahead on the straight, 2 m to the left; the ego closes from 120 m to 8 m at
  20 m/s relative speed (rear view, range sweep).
scene: ../scenes/yas_marina_straight.yaml
camera: ../assets/cameras/eav24_front_left.yaml
rate_hz: 20
duration_s: 5.6                  # 113 frames

ego: {s: 100, d: 0, speed_mps: 70}
opponents:
  - name: blue
    livery: blue
    s: 220                       # 120 m ahead at t = 0, 8 m ahead at t = 5.6 s
    d: 2.0
    speed_mps: 50



# Limits, set from the run of `sparksim run` with this detector (labels only, seed 0): recall
# 10 % below the measured value (at least 0.05), ATE 30 % above, AOE 1.5 x (at least +0.5 deg),
# rounded. Injected faults this block catches (tests/CMakeLists.txt, scenario_run_fault_*):
#   distortion: none (the car stays near the image centre)
#   visibility: recall overall, AOE overall, recall 0-20 m ...
#   keypoint-order: recall overall, AOE overall, recall 0-20 m ...
expect:
  detector: oracle:paper_like
  min_recall: 0.4
  max_ate_m: 0.95
  max_aoe_deg: 1
  range_bins:
    - {range_m: [0, 20], min_recall: 0.9, max_ate_m: 0.5, max_aoe_deg: 1.5}
    - {range_m: [20, 40], min_recall: 0.65, max_ate_m: 1.25, max_aoe_deg: 1}
    - {range_m: [40, 60], min_recall: 0.45, max_ate_m: 1.45, max_aoe_deg: 1}
    - {range_m: [60, 90], min_recall: 0.25, max_ate_m: 1.25, max_aoe_deg: 1}
    - {range_m: [90, 125], min_recall: 0.2, max_ate_m: 1.75, max_aoe_deg: 1.5}
