# The opponent starts inside the ego car (3 m ahead, 1 m to the left).
scene: ../../scenes/yas_marina_straight.yaml
camera: ../../assets/cameras/eav24_front_left.yaml
duration_s: 2.0
ego: {s: 100, d: 0, speed_mps: 50}
opponents:
  - {name: far, s: 300, speed_mps: 50}
  - name: inside
    relative_to: ego
    s: 3
    d: 1
