# The shipped keypoint network over range and heading, on rendered cells:
#   sparksim sweep scenarios/sweep_network.yaml --out DIR
# Every cell is one opponent on the straight of Yas Marina, 2 m to the left of the ego's line,
# rendered at 1920 x 1080 (one render per repeat, anti-aliasing seeds differ) and run through
# assets/models/spark_tiny.onnx, its visibility filter and SQPnP. Keys:
# sim/harness/include/sparksim/harness/sweep.h. Results: docs/results.md.
name: network_range_heading
scene: ../scenes/yas_marina_straight.yaml
camera: ../assets/cameras/eav24_front_left.yaml
ego: {s: 100, d: 0}
range_m: {from: 5, to: 60, step: 5}
heading_deg: {from: 0, to: 330, step: 30}
lateral_m: [2.0]
detector: onnx:../assets/models/spark_tiny.onnx
t_vis: [0.5]
repeats: 1
edge_spp: 4
seed: 1
