# The opponent's keyframes end at t = 4 s; the run lasts 5 s.
scene: ../../scenes/yas_marina_straight.yaml
camera: ../../assets/cameras/eav24_front_left.yaml
rate_hz: 20
duration_s: 5.0
ego: {s: 100, speed_mps: 50}
opponents:
  - name: short
    keyframes:
      - {t: 0, s: 150}
      - {t: 2, s: 250}
      - {t: 4, s: 350}
