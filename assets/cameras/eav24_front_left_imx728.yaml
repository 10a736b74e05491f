# The EAV24 front-left camera of eav24_front_left_rolling.yaml (rolling shutter, 4 ms
# exposure) through the `imx728_like` sensor: an RGGB mosaic at 3840x2160 with shot and read
# noise, fixed-pattern gain and offset, a 12-bit ADC, daylight white balance, auto-exposure,
# vignetting and lateral colour, demosaiced and scaled to 1920x1080 as SPARK's pipeline does.
# The preset's numbers and their sources: docs/camera.md ("Sensor").
name: eav24_front_left_imx728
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
  readout_ms: 20.0
  exposure_ms: 4.0
  timestamp: middle
sensor: imx728_like
