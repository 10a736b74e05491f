#!/usr/bin/env python3
"""Writes tests/fixtures/ultralytics/: real Ultralytics YOLO-pose exports and Ultralytics' own
predictions on rendered frames, the reference that `sparksim detect` and `sparksim model check`
are tested against.

Run it through ./run, which makes the pinned virtual environment (.venv, Ultralytics 8.3.166 on
Debian's torch 1.13, onnxslim and onnxruntime as `yolo export` pulls them in) and builds the
binary:

    ./run ultralytics-fixtures

What it makes, for two architectures, each the stock Ultralytics model YAML with its own
`scales:` entry (depth, width, max channels) scaled down so the files stay small, and the
SPARK head (`kpt_shape: [9, 3]`, `nc: 1`, the class named `car`):

  yolov8t_pose   yolov8-pose.yaml  scale [0.33, 0.0625, 1024]
  yolo11t_pose   yolo11-pose.yaml  scale [0.33, 0.125, 1024]  (C2PSA's attention needs
                                   1024 * width / 2 >= 64 channels for one head)

the exports `yolo export format=onnx` makes with its defaults (onnxslim on) at

  _640_opset12      imgsz 640, opset 12
  _640              imgsz 640, the exporter's default opset
  _960              imgsz 960, the default opset
  _384x640_opset12  imgsz [384, 640] (rectangular), opset 12

and `<export>.json` beside each: Ultralytics' predictions with the PyTorch model
(`model.predict(..., imgsz, conf=0.25, iou=0.7, rect=False)`, i.e. the letterbox of a fixed-size
export) on the rendered frames frame_*.png, in Ultralytics' coordinates (corner-based pixels of
the original image; boxes and keypoints clipped to the image, as its scale_boxes/scale_coords
do).

The weights are random, but chosen so that the network behaves like a trained one numerically:
every convolution's weights are rounded to 5 significant bits (few distinct values: the files
compress well in git), every BatchNorm is calibrated on the frames layer by layer and then set
to a power-of-two scale with running_var = 1 - eps, so that Ultralytics' conv+BN fusion is exact
and the PyTorch model and its export compute the same function; each level's class bias is set
so that about 0.3 % of its anchors score above 0.25, so the decode, NMS and the score order are
exercised with a few dozen detections per frame from all three strides.

Deterministic in everything but the export's `date` metadata entry (torch.manual_seed).
"""

import argparse
import copy
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile

os.environ.setdefault("YOLO_OFFLINE", "1")
os.environ.setdefault("YOLO_AUTOINSTALL", "false")
os.environ.setdefault("YOLO_VERBOSE", "false")

import cv2  # noqa: E402
import numpy as np  # noqa: E402
import torch  # noqa: E402
import yaml  # noqa: E402

import ultralytics  # noqa: E402
from ultralytics import YOLO  # noqa: E402
from ultralytics.nn.tasks import yaml_model_load  # noqa: E402

ULTRALYTICS_VERSION = "8.3.166"
OUT_DIR = os.path.join("tests", "fixtures", "ultralytics")

ARCHITECTURES = {
    "yolov8t_pose": ("yolov8n-pose.yaml", [0.33, 0.0625, 1024], 1),
    "yolo11t_pose": ("yolo11n-pose.yaml", [0.33, 0.125, 1024], 2),
}
EXPORTS = [  # (suffix, imgsz, opset; None = the exporter's default)
    ("640_opset12", 640, 12),
    ("640", 640, None),
    ("960", 960, None),
    ("384x640_opset12", [384, 640], 12),
]
CONF, IOU = 0.25, 0.7
TARGET_POSITIVE_FRACTION = 0.003  # anchors per level scoring above CONF on the frames

# The frames: `sparksim render` arguments (full 1920x1080, the camera the network sees).
FRAMES = [
    ["--scene", "scenes/yas_marina_straight.yaml", "--ego", "s=100", "--car", "s=112,d=1.5",
     "--car", "s=140,d=-2,yaw_deg=25,livery=blue",
     "--car", "s=175,d=-3.5,yaw_deg=-10,livery=yellow"],
    ["--scene", "scenes/banked_oval.yaml", "--ego", "s=150", "--car", "s=158,d=-1.5,yaw_deg=20",
     "--car", "s=185,d=2,livery=blue"],
    ["--scene", "scenes/esses.yaml", "--ego", "s=150", "--car", "s=166,d=1",
     "--car", "s=230,d=-2,livery=yellow"],
]


def quantise(t, bits=5):
    """Rounds a tensor to `bits` significant bits of its largest magnitude (a power-of-two step)."""
    peak = float(t.abs().max())
    if peak == 0.0:
        return t
    step = 2.0 ** (math.floor(math.log2(peak)) - (bits - 1))
    return torch.round(t / step) * step


def render_frames(sparksim, out_dir):
    paths = []
    for i, args in enumerate(FRAMES):
        tmp = tempfile.mkdtemp()
        subprocess.run([sparksim, "render", *args, "--out", tmp], check=True,
                       stdout=subprocess.DEVNULL)
        path = os.path.join(out_dir, f"frame_{i}.png")
        shutil.copyfile(os.path.join(tmp, "rgb.png"), path)
        shutil.rmtree(tmp)
        paths.append(path)
    return paths


def letterbox_batch(images_bgr, size):
    from ultralytics.data.augment import LetterBox
    lb = LetterBox((size, size), auto=False)
    batch = [lb(image=im)[..., ::-1].transpose(2, 0, 1) / 255.0 for im in images_bgr]
    return torch.from_numpy(np.ascontiguousarray(np.stack(batch))).float()


def make_model(name, seed, images_bgr, base=None, scale=None, calibrate=True):
    if base is None:
        base, scale, _ = ARCHITECTURES[name]
    cfg = copy.deepcopy(yaml_model_load(base))
    cfg.update(nc=1, kpt_shape=[9, 3])
    if scale is not None:
        cfg.update(scales={"t": scale}, scale="t")
    cfg.pop("yaml_file", None)
    tmp = tempfile.mkdtemp()
    cfg_path = os.path.join(tmp, f"{name}.yaml")
    with open(cfg_path, "w") as f:
        yaml.safe_dump(cfg, f, sort_keys=False)
    torch.manual_seed(seed)
    yolo = YOLO(cfg_path, task="pose")
    model = yolo.model
    model.names = {0: "car"}
    model.kpt_shape = [9, 3]  # as Ultralytics' PoseTrainer sets it from the dataset
    head = model.model[-1]
    dfl = getattr(head, "dfl", None)
    with torch.no_grad():
        for m in model.modules():
            if not calibrate:
                break
            if isinstance(m, torch.nn.Conv2d) and (dfl is None or m is not dfl.conv):
                m.weight.copy_(quantise(m.weight))
                if m.bias is not None:
                    m.bias.copy_(torch.round(m.bias * 64) / 64)
    x = letterbox_batch(images_bgr, 640)
    bns = [m for m in model.modules() if isinstance(m, torch.nn.BatchNorm2d)] if calibrate else []
    if not calibrate:  # one pass for every BatchNorm at once: statistics, no rounding
        model.train()
        for bn in model.modules():
            if isinstance(bn, torch.nn.BatchNorm2d):
                bn.reset_running_stats()
                bn.momentum = None
        with torch.no_grad():
            model(x)
    for bn in bns:  # layer by layer: each one sees its inputs as the frozen layers before make them
        model.eval()
        bn.train()
        bn.reset_running_stats()
        bn.momentum = None  # cumulative average over the batch
        with torch.no_grad():
            model(x)
            std = torch.sqrt(bn.running_var + bn.eps)
            bn.weight.copy_(2.0 ** torch.round(-torch.log2(std)))
            bn.bias.zero_()
            bn.running_mean.copy_(torch.round(bn.running_mean * 256) / 256)
            bn.running_var.fill_(1.0 - bn.eps)
            assert torch.all(torch.sqrt(bn.running_var + bn.eps) == 1.0), "fusion would not be exact"
        bn.eval()
    model.eval()
    with torch.no_grad():  # each level's class bias: ~0.3 % of its anchors above CONF
        y = model(x)[0]  # (B, 4 + 1 + 27, N), scores sigmoid-activated
        logits = torch.logit(y[:, 4].clamp(1e-7, 1 - 1e-7))
        start = 0
        for level, stride in enumerate(head.stride.tolist()):
            n = (640 // int(stride)) ** 2
            q = torch.quantile(logits[:, start:start + n].flatten(), 1 - TARGET_POSITIVE_FRACTION)
            shift = math.log(CONF / (1 - CONF)) - float(q)
            head.cv3[level][-1].bias += round(shift * 64) / 64
            start += n
    return yolo, tmp


def predictions(yolo, images_bgr, imgsz):
    results = []
    for im in images_bgr:
        r = yolo.predict(im, imgsz=imgsz, conf=CONF, iou=IOU, rect=False, verbose=False)[0]
        dets = []
        boxes = r.boxes.xyxy.numpy().astype(float)
        scores = r.boxes.conf.numpy().astype(float)
        kpts = r.keypoints.data.numpy().astype(float)
        for b, s, k in zip(boxes, scores, kpts):
            dets.append({"box_xyxy": [round(v, 4) for v in b.tolist()], "score": round(float(s), 6),
                         "keypoints": [[round(a, 4), round(c, 4), round(v, 6)]
                                       for a, c, v in k.tolist()]})
        results.append(dets)
    return results


# Full-size stock architectures for `sparksim bench detector --models DIR` (not committed):
# random weights, BatchNorm statistics from one pass over the frames and the class bias set as
# above (so a frame has a few dozen detections, as the fixtures), 640 and 960.
FULL_SIZE = ["yolov8n-pose.yaml", "yolo11n-pose.yaml", "yolo11s-pose.yaml", "yolo11m-pose.yaml"]


def full_size(args):
    os.makedirs(args.full_size, exist_ok=True)
    frames = render_frames(args.sparksim, tempfile.mkdtemp())
    images_bgr = [cv2.imread(p) for p in frames]
    for base in FULL_SIZE:
        name = base[:-len(".yaml")].replace("-", "_")
        yolo, tmp = make_model(name, 0, images_bgr, base=base, calibrate=False)
        for imgsz in (640, 960):
            exported = yolo.export(format="onnx", imgsz=imgsz, verbose=False)
            shutil.move(exported, os.path.join(args.full_size, f"{name}_{imgsz}.onnx"))
            print(f"{name}_{imgsz}.onnx")
        shutil.rmtree(tmp)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--sparksim", default="build/sim/sparksim")
    parser.add_argument("--out", default=OUT_DIR)
    parser.add_argument("--full-size", metavar="DIR",
                        help="instead: full-size " + ", ".join(FULL_SIZE) + " exports into DIR")
    args = parser.parse_args()
    if ultralytics.__version__ != ULTRALYTICS_VERSION:
        sys.exit(f"needs ultralytics=={ULTRALYTICS_VERSION}, found {ultralytics.__version__}")
    if args.full_size:
        full_size(args)
        return
    os.makedirs(args.out, exist_ok=True)
    frames = render_frames(args.sparksim, args.out)
    images_bgr = [cv2.imread(p) for p in frames]
    index = {"ultralytics": ULTRALYTICS_VERSION, "torch": torch.__version__, "conf": CONF,
             "iou": IOU, "frames": [os.path.basename(p) for p in frames],
             "fixtures": []}
    for name, (_, scale, seed) in ARCHITECTURES.items():
        yolo, tmp = make_model(name, seed, images_bgr)
        for suffix, imgsz, opset in EXPORTS:
            kwargs = {"format": "onnx", "imgsz": imgsz, "verbose": False}
            if opset is not None:
                kwargs["opset"] = opset
            exported = yolo.export(**kwargs)
            model_file = f"{name}_{suffix}.onnx"
            shutil.move(exported, os.path.join(args.out, model_file))
            dets = predictions(yolo, images_bgr, imgsz)
            ref = {"model": model_file, "architecture": name, "scale": scale, "imgsz": imgsz,
                   "opset": opset, "frames": [{"image": os.path.basename(p), "detections": d}
                                              for p, d in zip(frames, dets)]}
            with open(os.path.join(args.out, f"{name}_{suffix}.json"), "w") as f:
                json.dump(ref, f, indent=1)
            counts = [len(d) for d in dets]
            index["fixtures"].append({"model": model_file, "reference": f"{name}_{suffix}.json",
                                      "detections_per_frame": counts})
            print(f"{model_file}: {os.path.getsize(os.path.join(args.out, model_file))} bytes, "
                  f"detections per frame {counts}")
        shutil.rmtree(tmp)
    with open(os.path.join(args.out, "index.json"), "w") as f:
        json.dump(index, f, indent=1)


if __name__ == "__main__":
    main()
