name: bad
closed: false
track:
  width: 14.0
  banking_deg: 3
segments:
  - type: straight
    length: 200
