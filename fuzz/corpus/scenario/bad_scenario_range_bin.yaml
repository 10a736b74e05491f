# A range bin with min >= max.
scene: ../../scenes/yas_marina_straight.yaml
camera: ../../assets/cameras/eav24_front_left.yaml
duration_s: 1.0
ego: {s: 100}
expect:
  min_recall: 0.9
  range_bins:
    - {range_m: [0, 40], min_recall: 0.95}
    - {range_m: [60, 40], min_recall: 0.8}
