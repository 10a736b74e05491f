# Randomised appearance: random_default's frames (the same scenes, poses, sun, liveries,
# exposure and split for the same seed: `appearance` and `night` are drawn on their own) under
# a look drawn per frame: half of them physically based under Preetham's sky at a turbidity of
# 2-6, half with surface textures (each with its own seed), and one in ten at night under the
# scenes' floodlights. `sparksim dataset --random scenarios/random_appearance.yaml`. Keys:
# sim/scene/include/sparksim/scene/random_frames.h; docs/shading.md, "Randomised appearance".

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

appearance: {pbr: 0.5, turbidity: {min: 2, max: 6}, textures: 0.5}
night: {probability: 0.1}

livery: [red, blue, yellow, green, orange, white, black, teal, "#1a1a1a"]
exposure: {min: 0.45, max: 0.8}
split: {train: 0.8, val: 0.1, test: 0.1}

min_gap_m: 0.5                      # plan-view clearance between any two cars, ego included
max_attempts: 50                    # lateral draws per car before it is dropped
image_margin_px: 0                  # the box centre projects inside the image
