#!/usr/bin/python3
"""Exports a trained SparkTiny to ONNX for OpenCV 4.6 DNN, with the reference the C++ test uses.

  tools/train_keypoints/export.py --weights out/train_keypoints/run/model.pt \
      --image out/train_keypoints/data/images/val/000014.jpg

Writes
  assets/models/spark_tiny.onnx    the model: input `images` (1, 3, H, W) RGB 0..1, output
                                   `output0` (1, 32, N) in the Ultralytics YOLO-pose layout
  assets/models/spark_tiny.yaml    its sidecar, read by `sparksim` beside the model: the input
                                   size and the detection and NMS thresholds
  tests/fixtures/onnx/spark_tiny_input.png       a rendered frame at the input size (lossless)
  tests/fixtures/onnx/spark_tiny_reference.bin   PyTorch's output on it: float32 little-endian,
                                                 (32, N) row-major
The C++ test (tests/detector/spark_tiny_test.cc) runs the ONNX file through OpenCV on the PNG
and compares with the reference to 1e-4.

What OpenCV 4.6 needs (checked here on the exported graph):
  1. torch.onnx.export emits Identity nodes for initialisers used twice, which OpenCV 4.6
     rejects: each becomes an initialiser of its own (a copy under the Identity's output name).
  2. OpenCV 4.6 fails on Add/Mul broadcasting a constant along the channel axis: the decode
     constants in spark_tiny.py are full-size (1, C, N), and this script refuses any Add/Mul/
     Sub/Div whose constant operand is not the full shape of the other operand.
"""

import argparse
import os
import sys

import numpy as np
import onnx
import torch
from onnx import numpy_helper
from PIL import Image

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from spark_tiny import CHANNELS, SparkTiny  # noqa: E402

OPSET = 12


def replace_identities(model):
    """Identity(initialiser) -> an initialiser of the Identity's output name."""
    graph = model.graph
    inits = {i.name: i for i in graph.initializer}
    kept, replaced = [], 0
    for node in graph.node:
        if node.op_type == "Identity" and node.input[0] in inits:
            copy = onnx.TensorProto()
            copy.CopyFrom(inits[node.input[0]])
            copy.name = node.output[0]
            graph.initializer.append(copy)
            replaced += 1
        else:
            kept.append(node)
    if any(n.op_type == "Identity" for n in kept):
        raise SystemExit("an Identity node of a computed value remains; OpenCV 4.6 would reject it")
    del graph.node[:]
    graph.node.extend(kept)
    return replaced


def check_broadcasts(model):
    """Every elementwise op with a constant operand gets it at the other operand's full size."""
    inferred = onnx.shape_inference.infer_shapes(model)
    shapes = {}
    for v in list(inferred.graph.value_info) + list(inferred.graph.input) + list(inferred.graph.output):
        shapes[v.name] = [d.dim_value for d in v.type.tensor_type.shape.dim]
    inits = {i.name: list(i.dims) for i in model.graph.initializer}
    for node in model.graph.node:
        if node.op_type not in ("Add", "Mul", "Sub", "Div"):
            continue
        a, b = node.input
        for const, other in ((a, b), (b, a)):
            if const in inits and other in shapes:
                cshape, oshape = inits[const], shapes[other]
                if int(np.prod(cshape)) not in (1, int(np.prod(oshape))):
                    raise SystemExit(f"{node.name}: constant {cshape} broadcasts onto {oshape}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--weights", required=True)
    ap.add_argument("--image", required=True, help="a rendered frame at the network input size")
    ap.add_argument("--width", type=int, default=512)
    ap.add_argument("--height", type=int, default=288)
    ap.add_argument("--confidence", type=float, default=0.35,
                    help="the model's detection threshold, written to the sidecar")
    ap.add_argument("--nms-iou", type=float, default=0.4,
                    help="the model's NMS IoU threshold, written to the sidecar")
    ap.add_argument("--out", default="assets/models/spark_tiny.onnx")
    ap.add_argument("--fixtures", default="tests/fixtures/onnx")
    args = ap.parse_args()

    torch.set_num_threads(2)
    model = SparkTiny(args.width, args.height)
    model.load_state_dict(torch.load(args.weights, map_location="cpu"))
    model.eval()

    dummy = torch.zeros(1, 3, args.height, args.width)
    tmp = args.out + ".tmp"
    torch.onnx.export(model, dummy, tmp, opset_version=OPSET, input_names=["images"],
                      output_names=["output0"], do_constant_folding=True)
    onnx_model = onnx.load(tmp)
    replaced = replace_identities(onnx_model)
    check_broadcasts(onnx_model)
    onnx_model.producer_name = "sparksim tools/train_keypoints"
    onnx.checker.check_model(onnx_model)
    onnx.save(onnx_model, tmp)
    os.replace(tmp, args.out)

    sidecar = os.path.splitext(args.out)[0] + ".yaml"
    with open(sidecar + ".tmp", "w") as f:
        f.write(f"# {os.path.basename(args.out)}: its input and thresholds, read by sparksim "
                "beside the model\n# (sim/harness/include/sparksim/harness/detector_config.h). Written by "
                "tools/train_keypoints/export.py;\n# the thresholds were chosen on the "
                "validation split (tools/train_keypoints/README.md).\n")
        f.write(f"input_width: {args.width}\ninput_height: {args.height}\n"
                f"confidence: {args.confidence}\nnms_iou: {args.nms_iou}\n")
    os.replace(sidecar + ".tmp", sidecar)

    with Image.open(args.image) as im:
        im = im.convert("RGB")
        if im.size != (args.width, args.height):
            raise SystemExit(f"{args.image}: {im.size}, expected {args.width}x{args.height}")
        pixels = np.asarray(im)
    os.makedirs(args.fixtures, exist_ok=True)
    Image.fromarray(pixels).save(os.path.join(args.fixtures, "spark_tiny_input.png"))
    x = torch.from_numpy(pixels.copy()).permute(2, 0, 1).float().unsqueeze(0) / 255.0
    with torch.no_grad():
        out = model(x)[0].numpy().astype("<f4")
    assert out.shape[0] == CHANNELS
    out.tofile(os.path.join(args.fixtures, "spark_tiny_reference.bin"))
    best = int(np.argmax(out[4]))
    print(f"{args.out}: {os.path.getsize(args.out) / 1e6:.2f} MB, {replaced} Identity nodes "
          f"replaced, output {tuple(out.shape)}; best anchor {best} score {out[4, best]:.4f} "
          f"box {out[0:4, best].round(2).tolist()}")


if __name__ == "__main__":
    main()
