name: bad
closed: false
track:
  width: -4.0
segments:
  - type: straight
    length: 200
