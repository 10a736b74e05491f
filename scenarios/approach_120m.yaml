# approach_120m: range. The opponent drives straight ahead on the long
# straight of Yas Marina, 2 m to the left of the ego's line; the ego is 20 m/s faster and
# closes from 120 m to 8 m (centre to centre, along the track) in 5.6 s. Tests detection and
# PnP accuracy against range, from about 22 x 8 px at 120 m to a car a fifth of the image
# wide, seen from behind. (The 2 m offset matters: from straight behind, the wheel keypoints
# on the outer faces of the wheels are hidden by the car itself and only 3 keypoints (top
# camera, rear wing) are visible, too few for PnP; 2 m to the side, 4 to 6 are.)
# Keys: sim/include/sparksim/scenario.h and docs/scenarios.md.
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

# Provisional limits (to be tuned against the oracle detector): recall high where the car
# is large, errors growing with range.
expect:
  detector: oracle:paper_like
  min_recall: 0.8
  max_ate_m: 3.0
  max_aoe_deg: 15
  range_bins:
    - {range_m: [0, 20], min_recall: 0.95, max_ate_m: 0.3, max_aoe_deg: 5}
    - {range_m: [20, 40], min_recall: 0.95, max_ate_m: 0.8, max_aoe_deg: 8}
    - {range_m: [40, 60], min_recall: 0.9, max_ate_m: 1.5, max_aoe_deg: 10}
    - {range_m: [60, 90], min_recall: 0.8, max_ate_m: 3.0, max_aoe_deg: 15}
    - {range_m: [90, 125], min_recall: 0.6, max_ate_m: 6.0, max_aoe_deg: 25}
