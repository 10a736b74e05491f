# The EAV24 front-left camera of eav24_front_left.yaml with a rolling shutter and an exposure,
# for studies of what a moving camera does to labels and to PnP. The times are plausible for
# an IMX728 in daylight, not measured on the car: the sensor streams 3840x2160 at up to 45 Hz,
# so a full-frame readout takes at most 1/45 s = 22 ms (20 ms here); 4 ms is a bright-day
# exposure. Keys: sim/io/include/sparksim/io/camera_io.h and docs/camera.md ("Shutter").
name: eav24_front_left_rolling
width: 1920
height: 1080
fx: 1371.0
fy: 1371.0
cx: 959.5
cy: 539.5
distortion: [-0.08, 0.012, 0.0, 0.0, 0.0]
vehicle_from_cam:
  translation: [0.62, 0.16, 0.66]
shutter:
  readout_ms: 20.0      # top row to bottom row
  exposure_ms: 4.0      # each row's integration time
  timestamp: middle     # the middle row's mid-exposure
