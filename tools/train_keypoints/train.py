#!/usr/bin/python3
"""Trains SparkTiny on a `sparksim dataset --format yolo` directory (see README.md here).

  tools/train_keypoints/train.py --data out/train_keypoints/data --out out/train_keypoints/run

Deterministic for a given --seed, data directory and thread count: the shuffles and the
augmentations come from one torch.Generator, and the CPU kernels are run with a fixed number of
threads. Writes to --out:
  model.pt        the weights (state_dict) after the last epoch
  metrics.json    the validation figures of every epoch and the final ones (see evaluate())
  train.log       one line per 50 steps
"""

import argparse
import json
import math
import os
import sys
import time

import numpy as np
import torch
import torch.nn.functional as F
from PIL import Image

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from spark_tiny import FLIP_IDX, NUM_KEYPOINTS, SparkTiny  # noqa: E402

PAD = 114.0 / 255.0  # Ultralytics' letterbox grey


# ----------------------------------------------------------------------------------------------
# Data


def load_split(root, split, width, height):
    """Images (M, H, W, 3) uint8 and labels: per image an (n, 5 + 27) float array in pixels."""
    image_dir = os.path.join(root, "images", split)
    label_dir = os.path.join(root, "labels", split)
    names = sorted(n for n in os.listdir(image_dir) if n.endswith((".jpg", ".png")))
    images = np.empty((len(names), height, width, 3), np.uint8)
    labels = []
    for i, name in enumerate(names):
        with Image.open(os.path.join(image_dir, name)) as im:
            im = im.convert("RGB")
            if im.size != (width, height):
                raise SystemExit(f"{name}: image is {im.size}, the network input {width}x{height}")
            images[i] = np.asarray(im)
        stem = os.path.splitext(name)[0]
        rows = np.loadtxt(os.path.join(label_dir, stem + ".txt"), ndmin=2, dtype=np.float64)
        rows = rows.reshape(-1, 5 + 3 * NUM_KEYPOINTS)
        out = np.zeros((rows.shape[0], 4 + 3 * NUM_KEYPOINTS), np.float32)
        cx, cy, w, h = rows[:, 1] * width, rows[:, 2] * height, rows[:, 3] * width, rows[:, 4] * height
        out[:, 0:4] = np.stack([cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2], 1)
        k = rows[:, 5:].reshape(-1, NUM_KEYPOINTS, 3)
        k[:, :, 0] *= width
        k[:, :, 1] *= height
        out[:, 4:] = k.reshape(-1, 3 * NUM_KEYPOINTS)
        labels.append(out)
    return names, images, labels


def augment(images, labels, gen, width, height):
    """Random horizontal flip, scale 0.6-1.6 with translation, colour jitter.

    images: (B, 3, H, W) float 0..1; labels: list of (n, 31) arrays (xyxy + 9 x (x, y, v)) in
    pixels. Keypoints that leave the image become v = 0; boxes are clipped and dropped below
    4 px or 25 % of their area.
    """
    b = images.shape[0]
    flip = torch.rand(b, generator=gen) < 0.5
    scale = torch.exp(torch.empty(b).uniform_(math.log(0.6), math.log(1.6), generator=gen))
    # Translation in output pixels: the scaled image's centre anywhere that keeps some overlap.
    tx = (torch.rand(b, generator=gen) - 0.5) * width * 0.5
    ty = (torch.rand(b, generator=gen) - 0.5) * height * 0.3
    gain = torch.empty(b, 3).uniform_(0.85, 1.15, generator=gen)
    bright = torch.empty(b).uniform_(0.7, 1.3, generator=gen)

    # Output pixel p (corner-based) comes from input pixel q = (p - c - t) / s + c.
    cxw, cyh = width / 2.0, height / 2.0
    theta = torch.zeros(b, 2, 3)
    sx = torch.where(flip, -1.0 / scale, 1.0 / scale)
    theta[:, 0, 0] = sx
    theta[:, 1, 1] = 1.0 / scale
    # Normalised coordinates: x_n = (x - cxw) / cxw (align_corners=False).
    theta[:, 0, 2] = -sx * tx / cxw
    theta[:, 1, 2] = -ty / scale / cyh
    grid = F.affine_grid(theta, list(images.shape), align_corners=False)
    out = F.grid_sample(images - PAD, grid, mode="bilinear", padding_mode="zeros",
                        align_corners=False) + PAD
    out = out * (gain * bright[:, None]).view(b, 3, 1, 1)
    out = out.clamp(0.0, 1.0)

    new_labels = []
    for i in range(b):
        lab = labels[i].copy()
        if lab.shape[0] == 0:
            new_labels.append(lab)
            continue
        s, f = float(scale[i]), bool(flip[i])
        x_off, y_off = float(tx[i]), float(ty[i])

        def fx(x):
            x = (width - x) if f else x
            return (x - cxw) * s + cxw + x_off

        def fy(y):
            return (y - cyh) * s + cyh + y_off

        x1, x2 = fx(lab[:, 0]), fx(lab[:, 2])
        box = np.stack([np.minimum(x1, x2), fy(lab[:, 1]), np.maximum(x1, x2), fy(lab[:, 3])], 1)
        area0 = (box[:, 2] - box[:, 0]) * (box[:, 3] - box[:, 1])
        box[:, [0, 2]] = box[:, [0, 2]].clip(0, width)
        box[:, [1, 3]] = box[:, [1, 3]].clip(0, height)
        area = (box[:, 2] - box[:, 0]) * (box[:, 3] - box[:, 1])
        k = lab[:, 4:].reshape(-1, NUM_KEYPOINTS, 3)
        if f:
            k = k[:, FLIP_IDX]
        kx, ky, kv = fx(k[:, :, 0]), fy(k[:, :, 1]), k[:, :, 2].copy()
        outside = (kx < 0) | (kx >= width) | (ky < 0) | (ky >= height)
        kv[outside] = 0
        kx[kv == 0] = 0
        ky[kv == 0] = 0
        keep = ((box[:, 2] - box[:, 0]) >= 4) & ((box[:, 3] - box[:, 1]) >= 3) & (area >= 0.25 * area0)
        new = np.concatenate([box, np.stack([kx, ky, kv], 2).reshape(-1, 3 * NUM_KEYPOINTS)], 1)
        new_labels.append(new[keep].astype(np.float32))
    return out, new_labels


# ----------------------------------------------------------------------------------------------
# Assignment and loss


LEVEL_RANGE = {8: (0.0, 96.0), 16: (48.0, 192.0), 32: (96.0, 1e9)}  # max(w, h), input px


def box_iou_pairs(a, b):
    """IoU and GIoU of matching rows of (n, 4) xyxy boxes."""
    lt = torch.max(a[:, :2], b[:, :2])
    rb = torch.min(a[:, 2:], b[:, 2:])
    inter = (rb - lt).clamp(min=0).prod(1)
    area_a = (a[:, 2:] - a[:, :2]).clamp(min=0).prod(1)
    area_b = (b[:, 2:] - b[:, :2]).clamp(min=0).prod(1)
    union = area_a + area_b - inter + 1e-9
    iou = inter / union
    hull = (torch.max(a[:, 2:], b[:, 2:]) - torch.min(a[:, :2], b[:, :2])).clamp(min=0).prod(1)
    return iou, iou - (hull - union) / (hull + 1e-9)


def assign(model, labels):
    """Per image: positive anchor indices and the ground-truth row each is assigned to.

    An anchor is positive for a car when its level suits the car's size (LEVEL_RANGE) and its
    centre is within 1.5 strides of the box centre in x and y; an anchor claimed by two cars
    goes to the smaller one.
    """
    centres, strides = model.centres, model.strides
    lo = torch.tensor([LEVEL_RANGE[int(s)][0] for s in strides.tolist()])
    hi = torch.tensor([LEVEL_RANGE[int(s)][1] for s in strides.tolist()])
    result = []
    for lab in labels:
        if lab.shape[0] == 0:
            result.append((torch.zeros(0, dtype=torch.long), torch.zeros(0, dtype=torch.long)))
            continue
        g = torch.from_numpy(lab[:, :4])
        gc = (g[:, :2] + g[:, 2:]) / 2
        size = (g[:, 2:] - g[:, :2]).max(1).values
        area = (g[:, 2:] - g[:, :2]).prod(1)
        near = ((centres[None] - gc[:, None]).abs() < 1.5 * strides[None, :, None]).all(2)
        level_ok = (size[:, None] >= lo[None]) & (size[:, None] < hi[None])
        ok = near & level_ok  # (G, N)
        cost = torch.where(ok, area[:, None], torch.full_like(ok, 1e18, dtype=torch.float32))
        best_cost, best_gt = cost.min(0)
        pos = torch.nonzero(best_cost < 1e17).squeeze(1)
        result.append((pos, best_gt[pos]))
    return result


def loss_fn(model, raw, labels, weights):
    pred = model.decode(raw)  # (B, 32, N)
    b = raw.shape[0]
    cls_logit = raw[:, 4]  # (B, N)
    cls_target = torch.zeros_like(cls_logit)
    box_l, kpt_l, vis_l, n_pos = 0.0, 0.0, 0.0, 0
    for i, (pos, gt) in enumerate(assign(model, labels)):
        if pos.numel() == 0:
            continue
        lab = torch.from_numpy(labels[i])[gt]  # (P, 31)
        p = pred[i][:, pos].T  # (P, 32)
        pbox = torch.cat([p[:, :2] - p[:, 2:4] / 2, p[:, :2] + p[:, 2:4] / 2], 1)
        iou, giou = box_iou_pairs(pbox, lab[:, :4])
        cls_target[i, pos] = iou.detach().clamp(min=0.05)
        box_l = box_l + (1.0 - giou).sum()
        k_gt = lab[:, 4:].reshape(-1, NUM_KEYPOINTS, 3)
        k_p = p[:, 5:].reshape(-1, NUM_KEYPOINTS, 3)
        wh = (lab[:, 2:4] - lab[:, 0:2]).clamp(min=1.0)
        norm = (wh.prod(1).sqrt() + 4.0)[:, None]  # box scale, px
        d = (k_p[:, :, :2] - k_gt[:, :, :2]).norm(dim=2) / norm  # (P, 9)
        labelled = (k_gt[:, :, 2] > 0).float()
        kpt_l = kpt_l + (d * labelled).sum() / NUM_KEYPOINTS
        vis_logit = raw[i][5:, pos].T.reshape(-1, NUM_KEYPOINTS, 3)[:, :, 2]
        vis_l = vis_l + F.binary_cross_entropy_with_logits(
            vis_logit, (k_gt[:, :, 2] == 2).float(), reduction="sum") / NUM_KEYPOINTS
        n_pos += pos.numel()
    n = max(n_pos, 1)
    p_cls = torch.sigmoid(cls_logit)
    cls_l = (F.binary_cross_entropy_with_logits(cls_logit, cls_target, reduction="none") *
             (cls_target - p_cls).abs().pow(2.0)).sum()  # quality focal loss
    parts = {"cls": cls_l / n, "box": box_l / n, "kpt": kpt_l / n, "vis": vis_l / n}
    total = sum(weights[k] * v for k, v in parts.items())
    return total, {k: float(v) for k, v in parts.items()}


# ----------------------------------------------------------------------------------------------
# Validation


def nms(boxes, scores, iou_threshold):
    order = np.argsort(-scores, kind="stable")
    keep = []
    while order.size:
        i = order[0]
        keep.append(i)
        rest = order[1:]
        lt = np.maximum(boxes[i, :2], boxes[rest, :2])
        rb = np.minimum(boxes[i, 2:], boxes[rest, 2:])
        inter = np.clip(rb - lt, 0, None).prod(1)
        area = lambda x: np.clip(x[..., 2:] - x[..., :2], 0, None).prod(-1)
        iou = inter / (area(boxes[i]) + area(boxes[rest]) - inter + 1e-9)
        order = rest[iou <= iou_threshold]
    return np.array(keep, dtype=np.int64)


def detections(output, conf, iou_threshold=0.7, max_det=300):
    """(32, N) decoded output -> (boxes xyxy, scores, keypoints (n, 9, 3)) after NMS."""
    out = output.T
    out = out[out[:, 4] > conf]
    out = out[np.argsort(-out[:, 4], kind="stable")[:300]]  # the 300 best enter NMS
    boxes = np.concatenate([out[:, :2] - out[:, 2:4] / 2, out[:, :2] + out[:, 2:4] / 2], 1)
    keep = nms(boxes, out[:, 4], iou_threshold)[:max_det]
    return boxes[keep], out[keep, 4], out[keep, 5:].reshape(-1, NUM_KEYPOINTS, 3)


def pair_iou(a, b):
    lt = np.maximum(a[:, None, :2], b[None, :, :2])
    rb = np.minimum(a[:, None, 2:], b[None, :, 2:])
    inter = np.clip(rb - lt, 0, None).prod(2)
    area = lambda x: np.clip(x[:, 2:] - x[:, :2], 0, None).prod(1)
    return inter / (area(a)[:, None] + area(b)[None] - inter + 1e-9)


def evaluate(model, images, labels, batch=32):
    """Validation figures at IoU 0.5, in network-input pixels:

    ap50        box AP (all-point interpolation) over every score above 0.01
    recall      recall at the C++ default confidence 0.25
    precision   precision at 0.25
    kpt_px_med  median keypoint error of matched cars (confidence 0.25), keypoints with v = 2
    kpt_px_mean mean of the same
    vis_acc     accuracy of visibility > 0.5 against v = 2, keypoints with v > 0
    """
    model.eval()
    scored, n_gt = [], 0
    tp25 = fp25 = 0
    errors, vis_right, vis_total = [], 0, 0
    with torch.no_grad():
        for start in range(0, len(images), batch):
            x = torch.from_numpy(images[start:start + batch]).permute(0, 3, 1, 2).float() / 255.0
            out = model(x).numpy()
            for j in range(out.shape[0]):
                lab = labels[start + j]
                n_gt += lab.shape[0]
                boxes, scores, kpts = detections(out[j], 0.01)
                matched = np.zeros(lab.shape[0], bool)
                if lab.shape[0] and boxes.shape[0]:
                    ious = pair_iou(boxes, lab[:, :4])
                else:
                    ious = np.zeros((boxes.shape[0], lab.shape[0]))
                for d in range(boxes.shape[0]):  # greedy by score
                    g = int(np.argmax(ious[d])) if lab.shape[0] else -1
                    hit = g >= 0 and ious[d, g] >= 0.5 and not matched[g]
                    if hit:
                        matched[g] = True
                    scored.append((scores[d], hit))
                    if scores[d] > 0.25:
                        tp25 += hit
                        fp25 += not hit
                        if hit:
                            k_gt = lab[g, 4:].reshape(NUM_KEYPOINTS, 3)
                            v2 = k_gt[:, 2] == 2
                            errors.extend(np.linalg.norm(kpts[d, v2, :2] - k_gt[v2, :2], axis=1))
                            labelled = k_gt[:, 2] > 0
                            vis_right += int(((kpts[d, :, 2] > 0.5) == v2)[labelled].sum())
                            vis_total += int(labelled.sum())
    scored.sort(key=lambda t: -t[0])
    hits = np.array([h for _, h in scored], float)
    tp = np.cumsum(hits)
    fp = np.cumsum(1.0 - hits)
    rec = tp / max(n_gt, 1)
    prec = tp / np.maximum(tp + fp, 1e-9)
    mrec = np.concatenate([[0.0], rec, [1.0]])
    mpre = np.concatenate([[1.0], prec, [0.0]])
    mpre = np.flip(np.maximum.accumulate(np.flip(mpre)))
    ap = float(np.sum((mrec[1:] - mrec[:-1]) * mpre[1:]))
    model.train()
    return {
        "ap50": ap,
        "recall": tp25 / max(n_gt, 1),
        "precision": tp25 / max(tp25 + fp25, 1),
        "kpt_px_med": float(np.median(errors)) if errors else float("nan"),
        "kpt_px_mean": float(np.mean(errors)) if errors else float("nan"),
        "vis_acc": vis_right / max(vis_total, 1),
        "cars": n_gt,
    }


# ----------------------------------------------------------------------------------------------


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--data", required=True, help="sparksim dataset --format yolo directory")
    ap.add_argument("--out", required=True, help="output directory")
    ap.add_argument("--width", type=int, default=512)
    ap.add_argument("--height", type=int, default=288)
    ap.add_argument("--epochs", type=int, default=12)
    ap.add_argument("--batch", type=int, default=16)
    ap.add_argument("--lr", type=float, default=3e-3)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--val-every", type=int, default=4, help="validate every N epochs and at the end")
    ap.add_argument("--limit", type=int, default=0, help="use only the first N training images")
    args = ap.parse_args()

    torch.set_num_threads(args.threads)
    torch.manual_seed(args.seed)
    gen = torch.Generator().manual_seed(args.seed)
    os.makedirs(args.out, exist_ok=True)
    log = open(os.path.join(args.out, "train.log"), "w")

    def say(text):
        print(text, flush=True)
        log.write(text + "\n")
        log.flush()

    t0 = time.time()
    _, train_images, train_labels = load_split(args.data, "train", args.width, args.height)
    _, val_images, val_labels = load_split(args.data, "val", args.width, args.height)
    if args.limit:
        train_images, train_labels = train_images[:args.limit], train_labels[:args.limit]
    say(f"data: {len(train_images)} train, {len(val_images)} val images, loaded in "
        f"{time.time() - t0:.1f} s")

    model = SparkTiny(args.width, args.height)
    weights = {"cls": 1.0, "box": 2.0, "kpt": 4.0, "vis": 1.0}
    decay, no_decay = [], []
    for name, p in model.named_parameters():
        (no_decay if p.ndim <= 1 else decay).append(p)
    opt = torch.optim.AdamW([{"params": decay, "weight_decay": 5e-4},
                             {"params": no_decay, "weight_decay": 0.0}], lr=args.lr)
    steps_per_epoch = len(train_images) // args.batch
    total = steps_per_epoch * args.epochs
    warmup = min(300, total // 10)

    def lr_at(step):
        if step < warmup:
            return args.lr * (step + 1) / warmup
        return args.lr * (0.02 + 0.98 * 0.5 * (1 + math.cos(math.pi * (step - warmup) / (total - warmup))))

    history, step, t_train = [], 0, time.time()
    for epoch in range(args.epochs):
        order = torch.randperm(len(train_images), generator=gen).numpy()
        running = {}
        for it in range(steps_per_epoch):
            idx = np.sort(order[it * args.batch:(it + 1) * args.batch])
            x = torch.from_numpy(train_images[idx]).permute(0, 3, 1, 2).float() / 255.0
            x, labs = augment(x, [train_labels[i] for i in idx], gen, args.width, args.height)
            for g in opt.param_groups:
                g["lr"] = lr_at(step)
            loss, parts = loss_fn(model, model.raw(x), labs, weights)
            opt.zero_grad(set_to_none=True)
            loss.backward()
            torch.nn.utils.clip_grad_norm_(model.parameters(), 10.0)
            opt.step()
            for k, v in list(parts.items()) + [("_n", 1)]:
                running[k] = running.get(k, 0.0) + v
            step += 1
            if step % 50 == 0 or it == steps_per_epoch - 1:
                n = running.pop("_n")
                avg = " ".join(f"{k} {v / n:.4f}" for k, v in running.items())
                running = {}
                say(f"epoch {epoch} step {step}/{total} lr {lr_at(step):.5f} {avg} "
                    f"({time.time() - t_train:.0f} s)")
        torch.save(model.state_dict(), os.path.join(args.out, "model.pt"))
        if (epoch + 1) % args.val_every and epoch + 1 != args.epochs:
            continue
        metrics = evaluate(model, val_images, val_labels)
        metrics["epoch"] = epoch
        metrics["seconds"] = time.time() - t_train
        history.append(metrics)
        say("val " + json.dumps(metrics))

    result = {
        "command": " ".join(sys.argv),
        "args": vars(args),
        "torch": torch.__version__,
        "train_seconds": time.time() - t_train,
        "final": history[-1],
        "history": history,
    }
    tmp = os.path.join(args.out, "metrics.json.tmp")
    with open(tmp, "w") as f:
        json.dump(result, f, indent=1)
    os.replace(tmp, os.path.join(args.out, "metrics.json"))
    say(f"done in {time.time() - t0:.0f} s: " + json.dumps(history[-1]))


if __name__ == "__main__":
    main()
