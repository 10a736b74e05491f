# Default randomised dataset: `sparksim dataset --random scenarios/random_default.yaml`.
# Keys, units and the sampling are documented in sim/scene/include/sparksim/scene/random_frames.h.
#
# Frame k of seed S is a pure function of (this file, S, k): the same frames come out whatever
# the shard, the thread count or the order. Each frame picks a scene by weight, puts the ego
# (and so the camera) at a uniform s on it, then places 1 to 4 opponents ahead, each at a
# uniform camera-to-box-centre range (the label's distance_m) and a uniform relative heading
# (the label's heading), and draws the sun, a livery per car, the exposure and the split.
#
# Range: uniform 5-120 m averages 62.5 m; the real dataset averages 58 m. Uniform keeps the
# 20 m range bins of the evaluation equally populated out to 120 m; {min: 5, max: 111} would
# match the real mean (58 m) at the cost of the last bin.
scenes:
  - {file: ../scenes/yas_marina_straight.yaml, weight: 2}
  - {file: ../scenes/banked_oval.yaml, weight: 1}
  - {file: ../scenes/esses.yaml, weight: 1}
camera: ../assets/cameras/eav24_front_left.yaml

cars: {min: 1, max: 4}              # opponents per frame
range_m: {min: 5, max: 120}         # camera centre to the car's 3D box centre
heading_deg: {min: 0, max: 360}     # 0: driving away from the camera, 180: facing it
lateral_m: {min: -6, max: 6}        # the opponent's d, within the road band of each scene
ego:
  d_m: {min: -4, max: 4}            # the ego's d; its s is uniform over the track

sun:
  elevation_deg: {min: 15, max: 75}
  azimuth_deg: {min: 0, max: 360}

livery: [red, blue, yellow, green, orange, white, black, teal, "#1a1a1a"]
exposure: {min: 0.45, max: 0.8}
split: {train: 0.8, val: 0.1, test: 0.1}

min_gap_m: 0.5                      # plan-view clearance between any two cars, ego included
max_attempts: 50                    # lateral draws per car before it is dropped
image_margin_px: 0                  # the box centre projects inside the image
