#!/usr/bin/env python3
"""Trains a YOLO11-pose network with Ultralytics and SPARK's visibility loss, and exports it as
Ultralytics exports it (`format=onnx`, default opset, onnxslim), for `sparksim detect`.

    ./run train-yolo-pose        (renders the data, runs the loss test, trains, exports)

or by hand, in ./run's virtual environment:

    .venv/bin/python tools/train_yolo_pose/train.py --data out/train_yolo_pose/data \\
        --out out/train_yolo_pose/run --epochs 14

The architecture is Ultralytics' own yolo11-pose.yaml at a scale given by --scale (default the
"t" scale [0.33, 0.125, 1024]: depth 0.33, width 0.125, about a third of YOLO11n's parameters,
the smallest width at which C2PSA's attention has one head), with the SPARK head
(`kpt_shape: [9, 3]`, one class). The loss is SparkPoseLoss (spark_pose.py). Training is
Ultralytics' trainer with its defaults except: rect batches at the 512 x 288 letterbox of the
1920 x 1080 camera (no mosaic, as rect training has none), `flipud 0`, `fliplr 0.5` with the
data's flip_idx, no AMP, 2 workers, the given seed, deterministic.

Writes OUT/weights/{best,last}.pt (Ultralytics checkpoints that stock Ultralytics loads: the
model class is PoseModel again, the training criterion dropped), OUT/MODEL.onnx (the export of best.pt) and
OUT/visibility.json: on the validation split, the network's mean visibility score of the
keypoints labelled visible (v = 2), occluded (v = 1) and outside (v = 0), over the cars it found
(IoU >= 0.5 with the label's box).
"""

import argparse
import copy
import json
import os
import shutil
import sys
import time

os.environ.setdefault("YOLO_OFFLINE", "1")
os.environ.setdefault("YOLO_AUTOINSTALL", "false")

import numpy as np  # noqa: E402
import yaml  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from spark_pose import SparkPoseTrainer  # noqa: E402
from ultralytics import YOLO  # noqa: E402
from ultralytics.nn.tasks import yaml_model_load  # noqa: E402

SCALES = {"t": [0.33, 0.125, 1024], "n": None}


def model_yaml(scale, path):
    cfg = copy.deepcopy(yaml_model_load("yolo11n-pose.yaml"))
    cfg.update(nc=1, kpt_shape=[9, 3])
    if SCALES[scale] is not None:
        cfg.update(scales={scale: SCALES[scale]}, scale=scale)
    cfg.pop("yaml_file", None)
    with open(path, "w") as f:
        yaml.safe_dump(cfg, f, sort_keys=False)
    return path


def box_iou(a, b):
    x1, y1 = max(a[0], b[0]), max(a[1], b[1])
    x2, y2 = min(a[2], b[2]), min(a[3], b[3])
    inter = max(0.0, x2 - x1) * max(0.0, y2 - y1)
    union = (a[2] - a[0]) * (a[3] - a[1]) + (b[2] - b[0]) * (b[3] - b[1]) - inter
    return inter / union if union > 0 else 0.0


def visibility_by_label(model, data_dir, imgsz):
    """Mean visibility score per label value over found cars of the validation split."""
    images = os.path.join(data_dir, "images", "val")
    sums, counts = np.zeros(3), np.zeros(3)
    found = total = 0
    for name in sorted(os.listdir(images)):
        label = os.path.join(data_dir, "labels", "val", os.path.splitext(name)[0] + ".txt")
        if not os.path.exists(label):
            continue
        r = model.predict(os.path.join(images, name), imgsz=imgsz, conf=0.25, iou=0.7,
                          verbose=False)[0]
        h, w = r.orig_shape
        boxes = r.boxes.xyxy.numpy()
        kpts = r.keypoints.data.numpy() if r.keypoints is not None else np.zeros((0, 9, 3))
        for line in open(label):
            v = [float(x) for x in line.split()]
            cx, cy, bw, bh = v[1] * w, v[2] * h, v[3] * w, v[4] * h
            gt = [cx - bw / 2, cy - bh / 2, cx + bw / 2, cy + bh / 2]
            total += 1
            ious = [box_iou(gt, b) for b in boxes]
            if not ious or max(ious) < 0.5:
                continue
            found += 1
            k = kpts[int(np.argmax(ious))]
            for i in range(9):
                label_v = int(v[5 + 3 * i + 2])
                sums[label_v] += k[i, 2]
                counts[label_v] += 1
    mean = [float(s / c) if c else None for s, c in zip(sums, counts)]
    return {"cars": total, "found": found,
            "mean_visibility_score": {"outside (v=0)": mean[0], "occluded (v=1)": mean[1],
                                      "visible (v=2)": mean[2]},
            "keypoints": {"outside": int(counts[0]), "occluded": int(counts[1]),
                          "visible": int(counts[2])}}


def make_stock_checkpoints(weights_dir):
    """Rewrites best.pt and last.pt so that stock Ultralytics loads them without this folder:
    the model's class back to Ultralytics' PoseModel and the training criterion dropped (the
    loss is training-only; the network is the same)."""
    import torch
    from ultralytics.nn.tasks import PoseModel
    for name in ("best.pt", "last.pt"):
        path = os.path.join(weights_dir, name)
        if not os.path.exists(path):
            continue
        ckpt = torch.load(path, map_location="cpu")
        for key in ("model", "ema"):
            m = ckpt.get(key)
            if m is not None:
                m.__class__ = PoseModel
                m.__dict__.pop("criterion", None)
        torch.save(ckpt, path)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--data", help="a sparksim YOLO-pose dataset")
    parser.add_argument("--out")
    parser.add_argument("--epochs", type=int, default=14)
    parser.add_argument("--imgsz", type=int, default=512)
    parser.add_argument("--batch", type=int, default=16)
    parser.add_argument("--scale", choices=sorted(SCALES), default="t")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--name", default="yolo11t_pose_spark")
    parser.add_argument("--stock-checkpoints", metavar="WEIGHTS_DIR",
                        help="only rewrite the checkpoints of an earlier run (see above)")
    args = parser.parse_args()
    if args.stock_checkpoints:
        make_stock_checkpoints(args.stock_checkpoints)
        return
    if not args.data or not args.out:
        parser.error("--data and --out are required")
    out = os.path.abspath(args.out)
    os.makedirs(out, exist_ok=True)
    cfg = model_yaml(args.scale, os.path.join(out, f"yolo11{args.scale}-pose-spark.yaml"))
    model = YOLO(cfg, task="pose")
    start = time.time()
    model.train(trainer=SparkPoseTrainer, data=os.path.join(os.path.abspath(args.data), "data.yaml"),
                epochs=args.epochs, imgsz=args.imgsz, rect=True, batch=args.batch, workers=2,
                device="cpu", amp=False, plots=False, project=os.path.dirname(out),
                name=os.path.basename(out), exist_ok=True, seed=args.seed, deterministic=True,
                flipud=0.0, fliplr=0.5, verbose=False)
    train_s = time.time() - start
    make_stock_checkpoints(os.path.join(out, "weights"))
    best = YOLO(os.path.join(out, "weights", "best.pt"), task="pose")
    exported = best.export(format="onnx", imgsz=[288, 512], verbose=False)
    onnx_path = os.path.join(out, args.name + ".onnx")
    shutil.move(exported, onnx_path)
    report = visibility_by_label(best, os.path.abspath(args.data), [288, 512])
    report.update(train_seconds=round(train_s), epochs=args.epochs, scale=args.scale,
                  imgsz=[288, 512], onnx=onnx_path)
    with open(os.path.join(out, "visibility.json"), "w") as f:
        json.dump(report, f, indent=1)
    print(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
