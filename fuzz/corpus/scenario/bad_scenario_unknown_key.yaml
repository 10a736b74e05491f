# A misspelt key: `speed_mp` instead of `speed_mps`.
scene: ../../scenes/yas_marina_straight.yaml
camera: ../../assets/cameras/eav24_front_left.yaml
duration_s: 2.0
ego: {s: 100, speed_mps: 50}
opponents:
  - name: red
    s: 140
    speed_mp: 40
