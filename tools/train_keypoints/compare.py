#!/usr/bin/python3
"""Compares a training run's final validation figures with the shipped model's.

  tools/train_keypoints/compare.py out/train_keypoints/run/metrics.json \
      assets/models/spark_tiny.metrics.json

Exit 0 when every figure is within its tolerance (TOLERANCE below), 1 otherwise. The training
is deterministic on one machine (same data, seed and thread count give the same weights); the
tolerances allow for other CPUs, whose vector units round the convolutions differently.
"""

import json
import sys

# figure: largest |run - shipped| accepted
TOLERANCE = {
    "ap50": 0.02,
    "recall": 0.02,
    "precision": 0.02,
    "kpt_px_med": 0.3,   # px at the 512 x 288 input
    "kpt_px_mean": 0.5,
    "vis_acc": 0.01,
}


def main():
    if len(sys.argv) != 3:
        raise SystemExit(__doc__)
    run = json.load(open(sys.argv[1]))["final"]
    shipped = json.load(open(sys.argv[2]))["final"]
    ok = True
    for key, tol in TOLERANCE.items():
        diff = run[key] - shipped[key]
        good = abs(diff) <= tol
        ok = ok and good
        print(f"{key:12s} run {run[key]:.4f}  shipped {shipped[key]:.4f}  diff {diff:+.4f}  "
              f"tolerance {tol}  {'ok' if good else 'OUT OF TOLERANCE'}")
    print("reproduced" if ok else "NOT reproduced")
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
