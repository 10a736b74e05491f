# A sweep (not a scenario; keys: sim/harness/include/sparksim/harness/sweep.h): what a rolling
# shutter does to SPARK's poses, and what a row-time-aware PnP gets back. The front camera with
# a 4 ms exposure and a readout of 0-30 ms; the ego at 0-70 m/s turning at 0-0.5 rad/s; the
# opponent 2 m left of the ego's line at the ego's speed or closing at 20 m/s; SPARK's PnP as
# published (every keypoint at the frame's timestamp) against the row-time-aware one.
# `sparksim sweep scenarios/sweep_rolling_shutter.yaml --out DIR` (docs/results.md).
name: rolling_shutter
scene: ../scenes/yas_marina_straight.yaml
camera: ../assets/cameras/eav24_front_left_rolling.yaml
ego: {s: 100, d: 0}
range_m: {from: 10, to: 120, step: 10}
heading_deg: [0, 90]
lateral_m: [2.0]
detector: exact            # exact keypoints and visibility: only the shutter's errors
ego_speed_mps: [0, 35, 70]
ego_yaw_rate_deg_s: [0, 14.3239, 28.6479]   # 0, 0.25, 0.5 rad/s
relative_speed_mps: [0, -20]
readout_ms: [0, 10, 20, 30]
pnp_row_time: [off, rotation, full]
repeats: 1
seed: 1
