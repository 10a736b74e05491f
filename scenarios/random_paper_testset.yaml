# Random frames shaped like SPARK's real test set, for comparing with the paper's ground-truth
# row (docs/results.md "Annotation noise", tools/fit_annotation.py): ranges 5-111 m (mean 58 m,
# as the real annotations' mean), one or two opponents (the real set has few occlusions),
# annotator-faithful visibility (`feature`, docs/labels.md). Otherwise as
# scenarios/random_default.yaml; keys in sim/scene/include/sparksim/scene/random_frames.h.
scenes:
  - {file: ../scenes/yas_marina_straight.yaml, weight: 2}
  - {file: ../scenes/banked_oval.yaml, weight: 1}
  - {file: ../scenes/esses.yaml, weight: 1}
camera: ../assets/cameras/eav24_front_left.yaml
visibility: feature

cars: {min: 1, max: 2}              # opponents per frame
range_m: {min: 5, max: 111}         # camera centre to the car's 3D box centre, mean 58 m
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
