axes: vehicle       # gltf (+Y up, +Z forward, +X left) or vehicle (x fwd, y left, z up)
scale: 1.0        # optional, multiplies everything (on top of --scale)
keypoints:        # all 9 names required, [x, y, z] in the mesh's axes and units
  wheel_front_left: [0.895, 0.31, 1.7165]
  wheel_front_right: [-0.895, 0.31, 1.7165]
  wheel_rear_left: [0.95, 0.31, -1.3985]
  wheel_rear_right: [-0.95, 0.31, -1.3985]
  top_camera: [0.0, 0.96, -0.35]
  front_wing_left: [0.9, 0.25, 2.6]
  front_wing_right: [-0.9, 0.25, 2.6]
  rear_wing_left: [0.475, 0.95, -2.6]
  rear_wing_right: [-0.475, 0.95, -2.6]
