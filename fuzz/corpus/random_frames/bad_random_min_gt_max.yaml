# A random dataset configuration whose range has min > max.
scenes:
  - {file: ../../scenes/yas_marina_straight.yaml}
camera: ../../assets/cameras/eav24_front_left.yaml
range_m:
  min: 130
  max: 120
