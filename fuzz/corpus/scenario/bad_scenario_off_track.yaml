# The opponent runs off the end of the open track (1456.5 m) before t = 3 s.
scene: ../../scenes/yas_marina_straight.yaml
camera: ../../assets/cameras/eav24_front_left.yaml
duration_s: 3.0
ego: {s: 1200, speed_mps: 50}
opponents:
  - name: late
    s: 1300
    speed_mps: 60
