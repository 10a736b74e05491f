#!/usr/bin/env python3
"""ONNX Runtime on a model as exported against OpenCV 4.6 on the graph sparksim rewrote from it.

    build/sim/sparksim model check MODEL.onnx --write-rewritten /tmp/rewritten.onnx
    .venv/bin/python tools/compare_with_onnxruntime.py MODEL.onnx /tmp/rewritten.onnx [IMAGE]

Both get the same input blob (IMAGE, default tests/fixtures/ultralytics/frame_0.png, letterboxed
to the model's input as Ultralytics does); prints the largest absolute difference of the raw
outputs on boxes and keypoints (network-input px) and on scores, with OpenCV's layer fusion on
and off. ONNX Runtime (tools/requirements-ultralytics.txt) is the reference: it runs the stock
export unchanged, so a difference is the rewrite's or OpenCV's.
"""

import sys

import cv2
import numpy as np
import onnx
import onnxruntime as ort


def letterbox(rgb, width, height):
    h, w = rgb.shape[:2]
    r = min(height / h, width / w)
    nw, nh = round(w * r), round(h * r)
    im = cv2.resize(rgb, (nw, nh), interpolation=cv2.INTER_LINEAR)
    top, left = round((height - nh) / 2 - 0.1), round((width - nw) / 2 - 0.1)
    im = cv2.copyMakeBorder(im, top, height - nh - top, left, width - nw - left,
                            cv2.BORDER_CONSTANT, value=(114, 114, 114))
    return (im.transpose(2, 0, 1)[None] / 255.0).astype(np.float32)


def main():
    if len(sys.argv) not in (3, 4):
        sys.exit(__doc__)
    original, rewritten = sys.argv[1], sys.argv[2]
    image = sys.argv[3] if len(sys.argv) == 4 else "tests/fixtures/ultralytics/frame_0.png"
    dims = onnx.load(original).graph.input[0].type.tensor_type.shape.dim
    height, width = dims[2].dim_value, dims[3].dim_value
    x = letterbox(cv2.imread(image)[..., ::-1], width, height)
    session = ort.InferenceSession(original, providers=["CPUExecutionProvider"])
    reference = session.run(None, {session.get_inputs()[0].name: x})[0]
    channels = reference.shape[1]
    score_rows = [4] + list(range(7, channels, 3))  # one class, then the keypoints' visibility
    coordinate_rows = [c for c in range(channels) if c not in score_rows]
    for fusion in (True, False):
        net = cv2.dnn.readNetFromONNX(rewritten)
        net.enableFusion(fusion)
        net.setInput(x)
        d = np.abs(net.forward() - reference)[0]
        print(f"{original}: OpenCV fusion {'on ' if fusion else 'off'}: max |difference| "
              f"{d[coordinate_rows].max():.4g} px (boxes, keypoints), "
              f"{d[score_rows].max():.3g} (scores)")


if __name__ == "__main__":
    main()
