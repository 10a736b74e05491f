# A sweep (not a scenario; keys: sim/harness/include/sparksim/harness/sweep.h): pose errors of exact and noisy
# keypoints over range 5-120 m and every heading, the opponent 2 m left of the ego's line on
# the Yas Marina straight. `sparksim sweep scenarios/sweep_range_heading.yaml --out DIR`.
name: range_heading
scene: ../scenes/yas_marina_straight.yaml
camera: ../assets/cameras/eav24_front_left.yaml
ego: {s: 100, d: 0}
range_m: {from: 5, to: 120, step: 5}
heading_deg: {from: 0, to: 345, step: 15}
lateral_m: [2.0]
detector: exact            # exact visibility, no outliers: only the pixel noise below
noise_px: [0, 0.5, 1, 2]
repeats: 8
seed: 1
