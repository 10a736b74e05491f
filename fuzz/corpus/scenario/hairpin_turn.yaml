# hairpin_turn: heading sweep. Both cars brake down the Yas Marina braking zone into the
# 180 deg hairpin (radius 18 m, s = 1100 to 1156.5 m). The opponent, ahead, drives through it
# on a racing line (outside, apex, outside) with track-relative yaw 0, so its heading turns
# through 180 deg while the ego, still braking, follows into the corner. Tests orientation
# estimation through rear, rear-three-quarter and side views, and the inside wall of the
# hairpin hiding the opponent on the exit. Keys: sim/scene/include/sparksim/scene/scenario.h and
# docs/scenarios.md.
name: hairpin_turn
description: >-
  The opponent ahead brakes into the 180 deg hairpin and turns through it while the ego
  follows; relative heading sweeps from a rear view to a side view.
scene: ../scenes/yas_marina_straight.yaml
camera: ../assets/cameras/eav24_front_left.yaml
rate_hz: 20
duration_s: 8.0                  # 161 frames

# Both brake from about 40 and 33 m/s to 17 m/s in the braking zone, 40 to 70 m apart.
ego:
  keyframes:
    - {t: 0, s: 960, d: -1.0}
    - {t: 1, s: 997, d: -1.5}
    - {t: 2, s: 1030, d: -2.5}
    - {t: 3, s: 1057, d: -3.5}
    - {t: 4, s: 1078, d: -4.0}
    - {t: 5, s: 1096, d: -3.0}   # turn-in
    - {t: 6, s: 1113, d: 1.0}
    - {t: 7, s: 1130, d: 3.5}    # apex (the hairpin's middle is at s = 1128)
    - {t: 8, s: 1148, d: 1.0}
opponents:
  - name: yellow
    livery: yellow
    keyframes:
      - {t: 0, s: 1030, d: -4.5}
      - {t: 1, s: 1060, d: -4.5}
      - {t: 2, s: 1083, d: -4.5}
      - {t: 3, s: 1101, d: -3.5}   # turn-in
      - {t: 4, s: 1118, d: 1.5}
      - {t: 5, s: 1135, d: 3.5}    # apex
      - {t: 6, s: 1153, d: 0.5}    # exit: turned through 180 deg
      - {t: 7, s: 1174, d: -3.0}   # the exit straight
      - {t: 8, s: 1197, d: -4.0}



# Limits, set from the run of `sparksim run` with this detector (labels only, seed 0): recall
# 10 % below the measured value (at least 0.05), ATE 30 % above, AOE 1.5 x (at least +0.5 deg),
# rounded. Injected faults this block catches (tests/CMakeLists.txt, scenario_run_fault_*):
#   distortion: AOE overall, recall 0-40 m, AOE 0-40 m
#   visibility: recall overall, AOE overall, recall 0-40 m ...
#   keypoint-order: recall overall, AOE overall, recall 0-40 m ...
expect:
  detector: oracle:paper_like
  min_recall: 0.45
  max_ate_m: 1.3
  max_aoe_deg: 1.5
  range_bins:
    - {range_m: [0, 40], min_recall: 0.65, max_ate_m: 1.55, max_aoe_deg: 2}
    - {range_m: [40, 80], min_recall: 0.4, max_ate_m: 1.25, max_aoe_deg: 1}
