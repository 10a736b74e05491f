# EAV24 front-left camera (Leopard Imaging IMX728 as logged: 1920x1080), as in the public A2RL
# simulator configuration. Keys are documented in sim/io/include/sparksim/io/camera_io.h and
# docs/camera.md.
name: eav24_front_left
width: 1920
height: 1080
fx: 1371.0          # px: 70 deg horizontal field of view
fy: 1371.0
cx: 959.5           # image centre (pixel (0,0) is the centre of the top-left pixel)
cy: 539.5
distortion: [-0.08, 0.012, 0.0, 0.0, 0.0]   # mild barrel: k1 k2 p1 p2 k3
vehicle_from_cam:
  # 0.62 m ahead of the centre of gravity, 0.16 m left, 0.66 m above the ground. The ego's
  # centre of gravity is taken at the centre of its box (the vehicle-frame origin in x, y).
  translation: [0.62, 0.16, 0.66]
  yaw_deg: 0.0
  pitch_deg: 0.0
  roll_deg: 0.0
