# car_train: mutual occlusion. Three opponents drive in line ahead of the ego on the Yas
# Marina straight, about 20, 35 and 50 m ahead and up to 2 m to either side of its line. The
# first car is always clear (6 keypoints visible); the second starts with its left side
# hidden by the first and moves out to the right, ending with 6 visible; the third stays
# mostly hidden behind the first and then the second (1 to 3 keypoints visible). Tests
# keypoints occluded by other cars (occluder car:<id>), associating keypoints with the right
# car, and not reporting a pose for a car with too few visible keypoints. Keys:
# sim/scene/include/sparksim/scene/scenario.h and docs/scenarios.md.
name: car_train
description: >-
  Three opponents in line 20, 35 and 50 m ahead, slightly offset laterally, hiding each
  other in part.
scene: ../scenes/yas_marina_straight.yaml
camera: ../assets/cameras/eav24_front_left.yaml
rate_hz: 20
duration_s: 4.0                  # 81 frames

ego: {s: 200, d: 0, speed_mps: 55}
opponents:
  - {name: first, livery: red, relative_to: ego, s: 20, d: 1.5, speed_mps: -0.5}
  - name: second                 # moves out from behind the first car to its right
    livery: blue
    relative_to: ego
    keyframes:
      - {t: 0, s: 35, d: 0.8}
      - {t: 2, s: 36, d: -0.2}
      - {t: 4, s: 37, d: -1.5}
  - name: third                  # behind the first car, then behind the second
    livery: yellow
    relative_to: ego
    keyframes:
      - {t: 0, s: 50, d: 2.0}
      - {t: 2, s: 48, d: 0.6}
      - {t: 4, s: 52, d: -0.6}



# Limits, set from the run of `sparksim run` with this detector (labels only, seed 0): recall
# 10 % below the measured value (at least 0.05), ATE 30 % above, AOE 1.5 x (at least +0.5 deg),
# rounded. Injected faults this block catches (tests/CMakeLists.txt, scenario_run_fault_*):
#   distortion: none (the car stays near the image centre)
#   visibility: recall overall, ATE overall, AOE overall ...
#   keypoint-order: recall overall, ATE overall, AOE overall ...
expect:
  detector: oracle:paper_like
  min_recall: 0.4
  max_ate_m: 0.85
  max_aoe_deg: 1
  range_bins:
    - {range_m: [0, 30], min_recall: 0.85, max_ate_m: 0.85, max_aoe_deg: 1}
    - {range_m: [30, 60], min_recall: 0.15, max_ate_m: 1.15, max_aoe_deg: 1}
