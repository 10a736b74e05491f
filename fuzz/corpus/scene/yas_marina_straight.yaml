# A 1.1 km straight ending in a 180 deg hairpin, then a short straight back, after the long
# back straight of Yas Marina (Abu Dhabi). Concrete walls with debris fences line the
# straight; the braking zone and the outside of the hairpin have TecPro in front of the
# wall and a gravel trap. Keys: sim/scene/include/sparksim/scene/track.h and docs/scenes.md.
name: yas_marina_straight
closed: false
start: {x: 0, y: 0, z: 0, heading_deg: 0}

track:
  width: 15.0
  edge_line_width: 0.2
  transition_m: 20

# Both sides by default: painted run-off, a wall with a debris fence.
roadside:
  runoff:
    - {surface: painted_asphalt, width: 3.0}
  barrier: {type: wall, height: 1.1, fence_height: 3.0}
# The left side faces the straight back across a 15 m median.
left:
  runoff:
    - {surface: painted_asphalt, width: 2.5}

segments:
  - type: straight            # exit of the previous corner
    length: 120
    roadside:
      kerb: {width: 1.2, height: 0.05, stripe_length: 1.0, colors: [red, white]}
    right:
      kerb: {width: 1.2, height: 0.05, stripe_length: 1.0, colors: [red, white]}
      runoff:
        - {surface: painted_asphalt, width: 1.8}
  - type: straight            # the straight proper
    length: 830
  - type: straight            # braking zone: TecPro in front of the walls
    length: 150
    right:
      runoff:
        - {surface: painted_asphalt, width: 3.0}
      barrier: {type: tecpro, rows: 2, height: 1.1, fence_height: 3.0, colors: [red, blue]}
  - type: arc                 # the hairpin
    radius: 18
    angle_deg: 180
    left:                     # inside: kerb, then the same wall as the straight
      kerb: {width: 1.5, height: 0.06, stripe_length: 1.0, colors: [red, white]}
      runoff:
        - {surface: painted_asphalt, width: 1.0}
    right:                    # outside: kerb, painted asphalt, gravel, two rows of TecPro
      kerb: {width: 1.5, height: 0.06, stripe_length: 1.0, colors: [red, white]}
      runoff:
        - {surface: painted_asphalt, width: 4.0}
        - {surface: gravel, width: 10.0, color: "#b3a58c"}
      barrier: {type: tecpro, rows: 2, height: 1.1, fence_height: 3.0,
                colors: [red, white, blue]}
  - type: straight            # hairpin exit
    length: 60
    roadside:
      kerb: {width: 1.2, height: 0.05, stripe_length: 1.0, colors: [red, white]}
    left:
      kerb: {width: 1.2, height: 0.05, stripe_length: 1.0, colors: [red, white]}
      runoff:
        - {surface: painted_asphalt, width: 1.3}
  - type: straight            # the straight back
    length: 240

ground:
  color: sand
  margin: 600

sky:
  zenith_color: "#4a7fc4"
  horizon_color: "#d6dde0"
  haze_density: 0.0006

sun:
  elevation_deg: 38
  azimuth_deg: 215

props:
  - {type: grandstand, s: 780, side: right, distance: 6, length: 160, rows: 20,
     color: "#1f5fa8"}
  - {type: grandstand, s: 1128.27, side: right, distance: 24, length: 70, rows: 14,
     color: "#c8161e"}
  - {type: gantry, s: 260, height: 6.5, post_distance: 4.5, color: light_grey}
  - {type: light_poles, side: left, from_s: 30, to_s: 1080, spacing: 60, distance: 4.5,
     height: 14}
  - {type: light_poles, side: right, from_s: 60, to_s: 660, spacing: 60, distance: 4.5,
     height: 14}
