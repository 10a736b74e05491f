# Annotation preset `paper`: labels as SPARK's real dataset has them (a 20 Hz LiDAR box carried
# into the nearest 45 Hz image, keypoints refined by hand), fitted to the paper's ground-truth
# row by tools/fit_annotation.py (docs/results.md "Annotation noise"). Every key is documented
# in detector/include/sparksim/detector/annotation_noise.h and docs/detector.md.
annotation:
  name: paper
  time_offset_bias_ms: 0
  time_offset_jitter_ms: 11.1
  relative_speed_mean_mps: 0
  relative_speed_sigma_mps: 10
  lateral_speed_sigma_mps: 0
  position_sigma_long_m: 0
  position_sigma_lat_m: 0.1
  position_sigma_per_range: 0.002
  yaw_sigma_rad: 0.001125
  pixel_sigma_px: 0.025
