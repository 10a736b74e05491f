# The scene file does not exist.
name: missing_scene
scene: ../../scenes/no_such_scene.yaml
camera: ../../assets/cameras/eav24_front_left.yaml
duration_s: 2.0
ego: {s: 100, speed_mps: 50}
