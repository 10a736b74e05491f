# network_yolo11: the shipped YOLO11-pose network (assets/models/yolo11t_pose_spark.onnx, trained
# by Ultralytics with SPARK's visibility loss, tools/train_yolo_pose/) on the frames of
# network_near: the opponent 2.5 m to the left, closing from 30 m to 6 m. It runs as Ultralytics
# exported it, with nothing but its metadata (input 512 x 288, one class), so a stock YOLO11
# export's import (the graph rewrites, the attention fix against OpenCV's fusion) is exercised
# on rendered frames in CI (scenario_run_network_yolo11). Only 2D limits: the network finds the
# car but its keypoints are too rough for PnP (model card).
name: network_yolo11
description: >-
  The YOLO11-pose network trained with Ultralytics on rendered frames: opponent ahead 2.5 m to
  the left, closing from 30 m to 6 m (rear three-quarter view).
scene: ../scenes/yas_marina_straight.yaml
camera: ../assets/cameras/eav24_front_left.yaml
rate_hz: 10
duration_s: 2.4                  # 25 frames

ego: {s: 100, d: 0, speed_mps: 60}
opponents:
  - name: red
    livery: red
    s: 130                       # 30 m ahead at t = 0, 6 m ahead at t = 2.4 s
    d: 2.5
    speed_mps: 50

# Limits, set from the run of `sparksim run scenarios/network_yolo11.yaml` (rendered, seed 0;
# deterministic): found 2D 1.00 (limit 0.9); keypoint error median 33.9 px overall (limit 40),
# 29.1 px at 10-20 m (35), 11.1 px at 20-30 m (14). A broken decoder, letterbox or rewrite finds
# nothing or misplaces every keypoint and misses them.
expect:
  detector: onnx:../assets/models/yolo11t_pose_spark.onnx
  min_found_2d: 0.9
  max_keypoint_error_px: 40
  range_bins:
    - {range_m: [10, 20], min_found_2d: 0.9, max_keypoint_error_px: 35}
    - {range_m: [20, 30], min_found_2d: 0.9, max_keypoint_error_px: 14}
