# Training data of the shipped keypoint model (assets/models/spark_tiny.onnx):
#   build/sim/sparksim dataset --random tools/train_keypoints/train_data.yaml --frames 6000 \
#     --seed 8 --format yolo --resolution-scale 0.26666667 --out out/train_keypoints/data
# Same distributions as scenarios/random_default.yaml except range: 4-70 m, where a network
# at 512 x 288 input sees the car at 13-230 px wide and can place keypoints. Beyond that the
# car is under 13 px at this input and the model is not expected to find it (docs/results.md).
scenes:
  - {file: ../../scenes/yas_marina_straight.yaml, weight: 2}
  - {file: ../../scenes/banked_oval.yaml, weight: 1}
  - {file: ../../scenes/esses.yaml, weight: 1}
camera: ../../assets/cameras/eav24_front_left.yaml

cars: {min: 1, max: 3}
range_m: {min: 4, max: 70}
heading_deg: {min: 0, max: 360}
lateral_m: {min: -6, max: 6}
ego:
  d_m: {min: -4, max: 4}

sun:
  elevation_deg: {min: 15, max: 75}
  azimuth_deg: {min: 0, max: 360}

livery: [red, blue, yellow, green, orange, white, black, teal, "#1a1a1a"]
exposure: {min: 0.45, max: 0.8}
split: {train: 0.9, val: 0.1, test: 0.0}

min_gap_m: 0.5
max_attempts: 50
image_margin_px: 0
