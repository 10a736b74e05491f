# Tight S-curves: left, right, left, right, radius 35 to 40 m, over a gentle crest. A 2.4 m
# concrete wall stands close to the inside of every corner, so a car further round the
# corner is hidden; the outsides have gravel and TecPro. Keys: sim/scene/include/sparksim/scene/track.h
# and docs/scenes.md.
name: esses
closed: false

track:
  width: 12.0
  edge_line_width: 0.2
  transition_m: 30

# Straights: a little grass and Armco on both sides.
roadside:
  runoff:
    - {surface: asphalt, width: 1.5}
    - {surface: grass, width: 3.0}
  barrier: {type: armco, rails: 2}

segments:
  - type: straight
    length: 180
  - type: arc                 # left
    radius: 35
    angle_deg: 90
    grade_pct: 2.5
    left: &inside
      kerb: {width: 0.8, height: 0.05, stripe_length: 1.0, colors: [red, white]}
      runoff:
        - {surface: asphalt, width: 1.0}
      barrier: {type: wall, height: 2.4}
    right: &outside
      kerb: {width: 1.2, height: 0.05, stripe_length: 1.0, colors: [red, white]}
      runoff:
        - {surface: asphalt, width: 2.0}
        - {surface: gravel, width: 4.0}
      barrier: {type: tecpro, rows: 1, height: 1.1, fence_height: 2.5, colors: [red, white]}
  - type: straight
    length: 30
    grade_pct: 2.5
  - type: arc                 # right, over the crest
    radius: 35
    angle_deg: -90
    left: *outside
    right: *inside
  - type: straight
    length: 30
  - type: arc                 # left
    radius: 40
    grade_pct: -2.5
    angle_deg: 75
    left: *inside
    right: *outside
  - type: straight
    length: 30
    grade_pct: -2.5
  - type: arc                 # right
    radius: 40
    angle_deg: -75
    left: *outside
    right: *inside
  - type: straight
    length: 200

ground:
  color: dry_grass
  margin: 600

sky:
  zenith_color: "#3a6cb4"
  horizon_color: "#c9d7e3"
  haze_density: 0.0005

sun:
  elevation_deg: 24
  azimuth_deg: 300

props:
  - {type: grandstand, s: 90, side: right, distance: 9, length: 80, rows: 14, color: "#2f8f3a"}
  - {type: gantry, s: 60, height: 6.0, post_distance: 6.0, color: light_grey}
  - {type: light_poles, side: left, from_s: 20, to_s: 170, spacing: 50, distance: 7,
     height: 12}
  - {type: light_poles, side: right, from_s: 450, to_s: 680, spacing: 50, distance: 7,
     height: 12}
