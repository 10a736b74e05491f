# A random dataset configuration whose split sums to 1.1.
scenes:
  - {file: ../../scenes/yas_marina_straight.yaml}
camera: ../../assets/cameras/eav24_front_left.yaml
cars: {min: 1, max: 2}
split: {train: 0.8, val: 0.1, test: 0.2}
