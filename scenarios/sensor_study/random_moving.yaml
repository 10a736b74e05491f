# The sensor study (docs/results.md, "Blur and sensor noise against the network"): random
# frames with opponents at 10-60 m, the cars at racing speeds, through the rolling shutter (20 ms) and motion blur (4 ms exposure), the renderer's film.
# The three files differ in the camera only: the same seed gives the same cars, poses and light.
# Keys: sim/scene/include/sparksim/scene/random_frames.h and docs/datasets.md.
scenes:
  - {file: ../../scenes/yas_marina_straight.yaml, weight: 2}
  - {file: ../../scenes/banked_oval.yaml, weight: 1}
  - {file: ../../scenes/esses.yaml, weight: 1}
camera: ../../assets/cameras/eav24_front_left_rolling.yaml

cars: {min: 1, max: 3}
range_m: {min: 10, max: 60}
heading_deg: {min: 0, max: 360}
lateral_m: {min: -6, max: 6}
ego:
  d_m: {min: -4, max: 4}

sun:
  elevation_deg: {min: 15, max: 75}
  azimuth_deg: {min: 0, max: 360}

livery: [red, blue, yellow, green, orange, white, black, teal, "#1a1a1a"]
exposure: {min: 0.45, max: 0.8}
split: {train: 0.0, val: 0.0, test: 1.0}

min_gap_m: 0.5
max_attempts: 50
image_margin_px: 0

motion:
  ego_speed_mps: {min: 30, max: 80}
  ego_yaw_rate_deg_s: {min: -30, max: 30}
  relative_speed_mps: {min: -15, max: 10}
  lateral_speed_mps: {min: -3, max: 3}
