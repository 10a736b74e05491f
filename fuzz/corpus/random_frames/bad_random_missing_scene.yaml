# A random dataset configuration naming a scene file that does not exist.
scenes:
  - {file: ../../scenes/yas_marina_straight.yaml, weight: 2}
  - file: ../../scenes/no_such_scene.yaml
    weight: 1
camera: ../../assets/cameras/eav24_front_left.yaml
