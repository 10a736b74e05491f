# side_by_side: close range, oblique views. The ego holds the right half of the Yas Marina
# straight (d = -3.5 m) at 60 m/s; the opponent passes on the left, starting almost level
# with the ego (3 m ahead and 5.5 m to the left, outside the 70 deg field of view) and pulling
# ahead to 15 m while it moves across to 3 m left of the ego, its heading up to 4 deg off the
# track direction (more than its sideways speed alone would give: the point is the yaw
# estimate). Tests truncated cars at the left image edge, large side-on views at close range
# and yaw estimation for small heading offsets. Keys: sim/scene/include/sparksim/scene/scenario.h and
# docs/scenarios.md.
name: side_by_side
description: >-
  Opponent passes on the left from 3 m to 15 m ahead while moving across the track, with
  heading offsets of a few degrees; the ego stays in the right half.
scene: ../scenes/yas_marina_straight.yaml
camera: ../assets/cameras/eav24_front_left.yaml
rate_hz: 20
duration_s: 5.0                  # 101 frames

ego: {s: 150, d: -3.5, speed_mps: 60}
opponents:
  - name: red
    livery: red
    relative_to: ego             # s and d are offsets from the ego's s and d
    keyframes:
      - {t: 0.0, s: 3.0, d: 5.5, yaw_deg: 0}     # abs. d = 2.0, almost level with the ego
      - {t: 0.8, s: 7.5, d: 5.5, yaw_deg: 1}
      - {t: 1.6, s: 10.0, d: 5.2, yaw_deg: -1}
      - {t: 2.5, s: 12.0, d: 4.5, yaw_deg: -3}   # moving across to the right
      - {t: 3.5, s: 13.5, d: 3.5, yaw_deg: -4}
      - {t: 4.3, s: 14.5, d: 3.0, yaw_deg: -2}
      - {t: 5.0, s: 15.0, d: 3.0, yaw_deg: 0}    # abs. d = -0.5, 15 m ahead



# Limits, set from the run of `sparksim run` with this detector (labels only, seed 0): recall
# 10 % below the measured value (at least 0.05), ATE 30 % above, AOE 1.5 x (at least +0.5 deg),
# rounded. Injected faults this block catches (tests/CMakeLists.txt, scenario_run_fault_*):
#   distortion: ATE 0-10 m, ATE 10-20 m
#   visibility: recall overall, ATE overall, AOE overall ...
#   keypoint-order: recall overall, ATE overall, AOE overall ...
expect:
  detector: oracle:paper_like
  min_recall: 0.7
  max_ate_m: 0.6
  max_aoe_deg: 5.5
  range_bins:
    - {range_m: [0, 10], min_recall: 0.15, max_ate_m: 0.8, max_aoe_deg: 56.5}
    - {range_m: [10, 20], min_recall: 0.85, max_ate_m: 0.55, max_aoe_deg: 1}
