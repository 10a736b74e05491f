#!/usr/bin/python3
"""Plots of a `sparksim sweep` run (Debian's python3-matplotlib and numpy only).

    tools/plot_sweep.py OUT/sweep.csv --out OUT/plots

writes
  error_vs_range.png   median translation and depth error against range, one line per
                       keypoint noise level (medians over the headings and lateral offsets)
  yaw_vs_heading.png   median yaw error against relative heading (polar), one line per noise level
  heatmap_range_heading.png  range x heading map of the median translation error (the first
                       variant with keypoint noise)
  detection_rate.png   detection rate against range per noise level
  rolling_shutter.png  (motion sweeps) median translation and yaw error against range, one
                       column per ego yaw rate, a colour per readout and a line style per PnP
                       (off: as published, rotation / full: row-time-aware), at the largest ego
                       speed and the opponent closing fastest
Cells with no detection are left out of the error plots.
"""
import argparse
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def load(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(f"{path}: no rows")
    def num(v):
        return float(v) if v != "" else math.nan
    cols = {k: [r[k] for r in rows] for k in rows[0]}
    text = {"pnp", "pnp_row_time"}
    data = {k: np.array([num(v) for v in vals]) for k, vals in cols.items() if k not in text}
    for k in text & set(cols):
        data[k] = np.array(cols[k])
    return data


def variant_keys(d):
    keys = ["noise_px", "t_vis", "pnp", "focal_error", "distortion_error"]
    if "pnp_row_time" in d:
        keys.append("pnp_row_time")
    labels = []
    for i in range(len(d["range_m"])):
        labels.append(tuple(d[k][i] for k in keys))
    return keys, labels


def label_of(keys, v, varying):
    parts = [f"{k}={v[i]}" for i, k in enumerate(keys) if k in varying]
    return ", ".join(parts) if parts else "detector"


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("csv")
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    d = load(a.csv)
    os.makedirs(a.out, exist_ok=True)
    keys, variants = variant_keys(d)
    unique = sorted(set(variants), key=lambda v: tuple(str(x) for x in v))
    varying = [k for i, k in enumerate(keys) if len({v[i] for v in unique}) > 1]
    ranges = np.unique(d["range_m"])
    headings = np.unique(d["heading_deg"])
    vidx = np.array([unique.index(v) for v in variants])

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for j, v in enumerate(unique):
        m = vidx == j
        for ax, col, title in [(axes[0], "translation_median_m", "translation"),
                               (axes[1], "depth_median_m", "depth")]:
            ys = [np.nanmedian(d[col][m & (d["range_m"] == r)]) if np.any(
                m & (d["range_m"] == r) & ~np.isnan(d[col])) else np.nan for r in ranges]
            ax.plot(ranges, ys, marker="o", ms=3, label=label_of(keys, v, varying))
            ax.set_title(f"median {title} error vs range")
            ax.set_xlabel("range (m)")
            ax.set_ylabel(f"{title} error (m)")
            ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(a.out, "error_vs_range.png"), dpi=110)
    plt.close(fig)

    fig = plt.figure(figsize=(5.5, 5.5))
    ax = fig.add_subplot(projection="polar")
    for j, v in enumerate(unique):
        m = vidx == j
        ys = [np.nanmedian(d["yaw_median_deg"][m & (d["heading_deg"] == h)]) if np.any(
            m & (d["heading_deg"] == h) & ~np.isnan(d["yaw_median_deg"])) else np.nan
              for h in headings]
        th = np.radians(np.append(headings, headings[0]))
        ax.plot(th, np.append(ys, ys[0]), marker="o", ms=3, label=label_of(keys, v, varying))
    ax.set_theta_zero_location("N")
    ax.set_title("median yaw error (deg) vs relative heading\n(0 = driving away)", fontsize=10)
    ax.legend(fontsize=7, loc="lower left", bbox_to_anchor=(-0.1, -0.15))
    fig.tight_layout()
    fig.savefig(os.path.join(a.out, "yaw_vs_heading.png"), dpi=110)
    plt.close(fig)

    # The heatmap shows one variant: the first with keypoint noise (zero noise is all zeros).
    shown = next((j for j, v in enumerate(unique) if v[0] > 0), 0)
    m0 = vidx == shown
    grid = np.full((len(ranges), len(headings)), np.nan)
    for i, r in enumerate(ranges):
        for k, h in enumerate(headings):
            sel = m0 & (d["range_m"] == r) & (d["heading_deg"] == h)
            if np.any(sel & ~np.isnan(d["translation_median_m"])):
                grid[i, k] = np.nanmedian(d["translation_median_m"][sel])
    fig, ax = plt.subplots(figsize=(8, 5))
    im = ax.imshow(grid, origin="lower", aspect="auto", cmap="viridis",
                   extent=[headings[0], headings[-1], ranges[0], ranges[-1]])
    fig.colorbar(im, ax=ax, label="median translation error (m)")
    ax.set_xlabel("relative heading (deg)")
    ax.set_ylabel("range (m)")
    ax.set_title("translation error, " + label_of(keys, unique[shown], varying) +
                 " (blank: no detection)")
    fig.tight_layout()
    fig.savefig(os.path.join(a.out, "heatmap_range_heading.png"), dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(6, 4))
    for j, v in enumerate(unique):
        m = vidx == j
        ys = [np.mean(d["detection_rate"][m & (d["range_m"] == r)]) for r in ranges]
        ax.plot(ranges, ys, marker="o", ms=3, label=label_of(keys, v, varying))
    ax.set_xlabel("range (m)")
    ax.set_ylabel("detection rate")
    ax.set_ylim(0, 1.05)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(os.path.join(a.out, "detection_rate.png"), dpi=110)
    plt.close(fig)
    if "pnp_row_time" in d:
        plot_rolling_shutter(d, ranges, os.path.join(a.out, "rolling_shutter.png"))
    print(f"plots in {a.out}")


def plot_rolling_shutter(d, ranges, path):
    speed = np.max(d["ego_speed_mps"])
    closing = np.min(d["relative_speed_mps"])
    yaw_rates = np.unique(d["ego_yaw_rate_deg_s"])
    readouts = [r for r in np.unique(d["readout_ms"]) if r > 0] or list(np.unique(d["readout_ms"]))
    modes = [m for m in ("off", "rotation", "full") if m in set(d["pnp_row_time"])]
    styles = {"off": "-", "rotation": "--", "full": ":"}
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    base = (d["ego_speed_mps"] == speed) & (d["relative_speed_mps"] == closing)
    fig, axes = plt.subplots(2, len(yaw_rates), figsize=(4.2 * len(yaw_rates), 7), squeeze=False)
    for c, w in enumerate(yaw_rates):
        for k, readout in enumerate(readouts):
            for mode in modes:
                m = base & (d["ego_yaw_rate_deg_s"] == w) & (d["readout_ms"] == readout) & (
                    d["pnp_row_time"] == mode)
                for row, col in [(0, "translation_median_m"), (1, "yaw_median_deg")]:
                    ys = [np.nanmedian(d[col][m & (d["range_m"] == r)]) if np.any(
                        m & (d["range_m"] == r) & ~np.isnan(d[col])) else np.nan for r in ranges]
                    axes[row][c].plot(ranges, ys, styles[mode], color=colours[k % len(colours)],
                                      label=f"{readout:g} ms, {mode}")
        axes[0][c].set_title(f"yaw rate {np.radians(w):.2f} rad/s")
        axes[0][c].set_ylabel("median translation error (m)")
        axes[1][c].set_ylabel("median yaw error (deg)")
        for row in range(2):
            axes[row][c].set_xlabel("range (m)")
            axes[row][c].grid(True, alpha=0.3)
    axes[0][-1].legend(fontsize=7)
    fig.suptitle(f"rolling shutter: ego {speed:g} m/s, opponent {closing:+g} m/s relative; "
                 "solid: PnP as published, dashed: row-time (rotation), dotted: (full)",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main()
