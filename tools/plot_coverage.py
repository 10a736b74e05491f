#!/usr/bin/env python3
"""Plots `sparksim asset coverage` output: per visibility model, the fewest visible keypoints
over the lateral offsets at each (relative heading, range), for one camera height, with the
cells below the claim's threshold outlined; and the share of poses with enough keypoints per
camera height.

  tools/plot_coverage.py COVERAGE_DIR OUT.png [--camera-height 0.66] [--min-visible 4]
"""
import argparse
import collections
import csv
import json
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("coverage_dir")
    parser.add_argument("out")
    parser.add_argument("--camera-height", type=float, default=0.66)
    parser.add_argument("--min-visible", type=int, default=4)
    args = parser.parse_args()
    fewest = collections.defaultdict(lambda: 99)
    models, headings, ranges = [], set(), set()
    with open(os.path.join(args.coverage_dir, "coverage.csv")) as f:
        for row in csv.DictReader(f):
            if int(row["in_image"]) < 9:  # the whole car in view only
                continue
            if abs(float(row["camera_height_m"]) - args.camera_height) > 1e-9:
                continue
            model = row["model"]
            if model not in models:
                models.append(model)
            h, r = float(row["heading_deg"]), float(row["range_m"])
            headings.add(h)
            ranges.add(r)
            key = (model, h, r)
            fewest[key] = min(fewest[key], int(row["visible"]))
    with open(os.path.join(args.coverage_dir, "summary.json")) as f:
        summary = json.load(f)
    headings, ranges = sorted(headings), sorted(ranges)
    fig, axes = plt.subplots(1, len(models), figsize=(6.2 * len(models), 4.6), squeeze=False)
    for ax, model in zip(axes[0], models):
        grid = np.full((len(ranges), len(headings)), np.nan)
        for i, r in enumerate(ranges):
            for j, h in enumerate(headings):
                v = fewest.get((model, h, r), 99)
                if v != 99:
                    grid[i, j] = v
        image = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis", vmin=0, vmax=9,
                          extent=(headings[0] - 2.5, headings[-1] + 2.5, -0.5, len(ranges) - 0.5))
        for i in range(len(ranges)):
            for j, h in enumerate(headings):
                if grid[i, j] < args.min_visible:
                    ax.add_patch(plt.Rectangle((h - 2.5, i - 0.5), 5, 1, fill=False, ec="red", lw=1.2))
        ax.set_yticks(range(len(ranges)))
        ax.set_yticklabels([f"{r:g}" for r in ranges])
        ax.set_xticks(range(0, 360, 45))
        ax.set_xlabel("relative heading, deg (0: driving away, 180: towards the camera)")
        ax.set_ylabel("range, m")
        share = summary[model]["fraction_at_least"]
        ax.set_title(f"{model} model: fewest visible keypoints over lateral -3..3 m\n"
                     f"(camera {args.camera_height:g} m; red: < {args.min_visible}); all heights: "
                     f"{100 * share:.1f} % of poses >= {args.min_visible}", fontsize=9)
        fig.colorbar(image, ax=ax, label="visible keypoints")
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)


if __name__ == "__main__":
    main()
