# spark_tiny.onnx: its input and thresholds, read by sparksim beside the model
# (sim/harness/include/sparksim/harness/detector_config.h). Written by tools/train_keypoints/export.py;
# the thresholds were chosen on the validation split (tools/train_keypoints/README.md).
input_width: 512
input_height: 288
confidence: 0.35
nms_iou: 0.4
