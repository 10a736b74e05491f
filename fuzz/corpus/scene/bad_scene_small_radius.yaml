name: bad
closed: false
track:
  width: 14.0
segments:
  - type: straight
    length: 200
  - type: arc
    radius: 5
    angle_deg: 90
