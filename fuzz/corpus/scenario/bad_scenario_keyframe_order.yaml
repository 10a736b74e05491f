# The third keyframe of the second opponent goes back in time.
scene: ../../scenes/yas_marina_straight.yaml
camera: ../../assets/cameras/eav24_front_left.yaml
duration_s: 4.0
ego: {s: 100, speed_mps: 50}
opponents:
  - {name: first, s: 160, speed_mps: 50}
  - name: second
    keyframes:
      - {t: 0, s: 200}
      - {t: 2, s: 300}
      - {t: 1.5, s: 350}
      - {t: 4, s: 400}
