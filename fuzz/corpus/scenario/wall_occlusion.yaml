# wall_occlusion: occlusion by the track. On the esses, the opponent runs about 50 m ahead
# of the ego into the first left-hander (radius 35 m, s = 180 to 235 m). The ego keeps to the
# inside of the track (d = +3.5 m); seen from there the 2.4 m concrete wall on the inside of
# the corner first covers the opponent's wheels, then the whole car (all nine keypoints
# occluded by the track), then, as the ego turns in, the opponent sits at the left image edge
# half outside the image and still behind the wall, and finally it reappears beyond the wall
# when the ego has come round far enough and the opponent pulls away on the exit.
# Tests that fully hidden frames yield no detection (and no false pose), partly hidden and
# truncated cars, and that the detector picks the car up again. Keys:
# sim/scene/include/sparksim/scene/scenario.h and docs/scenarios.md.
name: wall_occlusion
description: >-
  The opponent 50 m ahead disappears behind the inside wall of the first left-hander of the
  esses and reappears beyond it as the ego comes round.
scene: ../scenes/esses.yaml
camera: ../assets/cameras/eav24_front_left.yaml
rate_hz: 20
duration_s: 5.0                  # 101 frames

ego: {s: 130, d: 3.5, speed_mps: 20}
opponents:
  - name: green
    livery: green
    relative_to: ego             # s and d are offsets from the ego's s and d
    keyframes:
      - {t: 0.0, s: 52, d: -3.5}  # abs. d = 0: on the centreline
      - {t: 3.5, s: 50, d: -3.5}
      - {t: 5.0, s: 60, d: -3.5}  # pulls away out of the corner



# Limits, set from the run of `sparksim run` with this detector (labels only, seed 0): recall
# 10 % below the measured value (at least 0.05), ATE 30 % above, AOE 1.5 x (at least +0.5 deg),
# rounded. Injected faults this block catches (tests/CMakeLists.txt, scenario_run_fault_*):
#   distortion: none (the car stays near the image centre)
#   visibility: none (the car stays near the image centre)
#   keypoint-order: recall overall, AOE overall, recall 0-60 m ...
expect:
  detector: oracle:paper_like
  min_recall: 0.2
  max_ate_m: 1.4
  max_aoe_deg: 9.5
  range_bins:
    - {range_m: [0, 60], min_recall: 0.2, max_ate_m: 1.4, max_aoe_deg: 9.5}
