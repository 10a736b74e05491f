# A random dataset configuration with a misspelt key (azimut_deg).
scenes:
  - {file: ../../scenes/yas_marina_straight.yaml}
camera: ../../assets/cameras/eav24_front_left.yaml
sun:
  elevation_deg: {min: 15, max: 75}
  azimut_deg: {min: 0, max: 360}
