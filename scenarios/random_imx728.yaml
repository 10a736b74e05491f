# random_rolling_shutter.yaml through SPARK's camera as far as it is public: the rolling
# shutter (20 ms readout, 4 ms exposure) and the imx728_like sensor
# (assets/cameras/eav24_front_left_imx728.yaml; docs/camera.md, "Sensor"), with each frame's
# read noise, auto-exposure target and white balance drawn (`sensor` below), so that a network
# sees noisier and cleaner, brighter and darker, warmer and cooler frames. Labels do not depend
# on the sensor. Keys: sim/scene/include/sparksim/scene/random_frames.h and docs/datasets.md.
scenes:
  - {file: ../scenes/yas_marina_straight.yaml, weight: 2}
  - {file: ../scenes/banked_oval.yaml, weight: 1}
  - {file: ../scenes/esses.yaml, weight: 1}
camera: ../assets/cameras/eav24_front_left_imx728.yaml

cars: {min: 1, max: 4}
range_m: {min: 5, max: 120}
heading_deg: {min: 0, max: 360}
lateral_m: {min: -6, max: 6}
ego:
  d_m: {min: -4, max: 4}

sun:
  elevation_deg: {min: 15, max: 75}
  azimuth_deg: {min: 0, max: 360}

livery: [red, blue, yellow, green, orange, white, black, teal, "#1a1a1a"]
exposure: {min: 0.45, max: 0.8}
split: {train: 0.8, val: 0.1, test: 0.1}

min_gap_m: 0.5
max_attempts: 50
image_margin_px: 0

motion:
  ego_speed_mps: {min: 30, max: 80}
  ego_yaw_rate_deg_s: {min: -30, max: 30}   # relative to the track's direction
  relative_speed_mps: {min: -15, max: 10}   # an opponent's ds/dt minus the ego's
  lateral_speed_mps: {min: -3, max: 3}

sensor:
  read_noise_e: {min: 1.5, max: 6}        # conversion gain and temperature
  ae_target: {min: 0.12, max: 0.27}       # the auto-exposure's target, a stop either way
  white_balance_scale: {min: 0.92, max: 1.08}   # an auto white balance's misjudgement
