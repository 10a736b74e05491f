# sweep_rolling_shutter.yaml with paper_like keypoints (the paper's pixel noise, visibility
# errors and outliers), 16 repeats a cell: does the rolling shutter's error still show through
# the keypoints' own? A sweep, not a scenario (keys: sim/harness/include/sparksim/harness/sweep.h).
# `sparksim sweep scenarios/sweep_rolling_shutter_paper_like.yaml --out DIR` (docs/results.md).
name: rolling_shutter_paper_like
scene: ../scenes/yas_marina_straight.yaml
camera: ../assets/cameras/eav24_front_left_rolling.yaml
ego: {s: 100, d: 0}
range_m: {from: 10, to: 120, step: 10}
heading_deg: [0, 90]
lateral_m: [2.0]
detector: paper_like       # the paper's keypoint noise, visibility errors and outliers
ego_speed_mps: [0, 35, 70]
ego_yaw_rate_deg_s: [0, 14.3239, 28.6479]   # 0, 0.25, 0.5 rad/s
relative_speed_mps: [0, -20]
readout_ms: [0, 10, 20, 30]
pnp_row_time: [off, rotation, full]
repeats: 16
seed: 1
