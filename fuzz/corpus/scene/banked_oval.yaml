# A banked oval: two 400 m straights and two 180 deg turns of 200 m radius banked at 10 deg,
# driven anticlockwise (left turns, so the outside is the right side). A concrete wall with a
# debris fence runs around the outside; inside, a flat kerb, an asphalt apron and grass.
# The loop closes exactly: 400 + pi 200 + 400 + pi 200 m. Keys: sim/scene/include/sparksim/scene/track.h
# and docs/scenes.md.
name: banked_oval
closed: true

track:
  width: 14.0
  edge_line_width: 0.2
  transition_m: 120           # banking ramps over 60 m either side of each join

left:                         # inside
  runoff:
    - {surface: asphalt, width: 4.0, color: "#5c5c5e"}
    - {surface: grass, width: 5.0}
right:                        # outside
  runoff:
    - {surface: painted_asphalt, width: 1.5, color: "#7a7a7a"}
  barrier: {type: wall, height: 1.2, fence_height: 3.5}

segments:
  - {type: straight, length: 400}
  - type: arc
    radius: 200
    angle_deg: 180
    bank_deg: 10
    left:
      kerb: {width: 1.0, height: 0.03, stripe_length: 2.0, colors: [white, blue]}
  - {type: straight, length: 400}
  - type: arc
    radius: 200
    angle_deg: 180
    bank_deg: 10
    left:
      kerb: {width: 1.0, height: 0.03, stripe_length: 2.0, colors: [white, blue]}

ground:
  color: grass
  margin: 600

sky:
  zenith_color: "#3d6fb6"
  horizon_color: "#c4d6e6"
  haze_density: 0.0004

sun:
  elevation_deg: 50
  azimuth_deg: 120

props:
  - {type: grandstand, s: 190, side: right, distance: 6, length: 300, rows: 30,
     color: "#c8161e"}
  - {type: gantry, s: 370, height: 7.0, post_distance: 11, color: white}
  - {type: light_poles, side: right, spacing: 60, distance: 4, height: 16}
  - {type: light_poles, side: left, from_s: 30, to_s: 370, spacing: 85, distance: 13,
     height: 16}
