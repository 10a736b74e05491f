#!/usr/bin/env python3
"""Fit the annotation-noise model (detector/annotation/paper.yaml) to SPARK's ground-truth row.

The paper scores its own ground-truth keypoints against its own 3D labels: KITTI BEV AP R40
67.7 %, nuScenes AP 85.4 %, ATE 0.159 m, AOE 0.001 rad. This tool renders labels-only frames
shaped like the real test set (scenarios/random_paper_testset.yaml), then scores the exact
oracle (the labels' own keypoints) through `sparksim detect --annotation FILE --eval` for a
grid of annotation models, and keeps the one closest to the paper's row: the loss is the sum
of squared relative errors of the four figures. A second, finer grid around the best point
follows. Every number it reports is measured by the harness; the fit only picks the grid point.

    /usr/bin/python3 tools/fit_annotation.py --out out/fit_annotation
    (writes fit.csv, fit.md and paper.yaml; about 15 minutes on 2 cores)

The keypoints' scores rank the cars by box height (an oracle with score_half_height_px 100 and
no other noise): with one constant score for every car, as the `exact` oracle gives, the
nuScenes devkit's ATE and AOE are the errors of a single detection (its confidence
resampling meets a flat curve), not means, and vary from seed to seed by a factor of six.

The time offset's jitter is fixed at half the 45 Hz camera's period (11.1 ms: the nearest
image to a 20 Hz LiDAR sweep) and the relative speed's spread at 10 m/s (cars racing in
company); the fit chooses the sync bias, the box fit's position and yaw error and the
refinement's click error, on a coarse grid and then by a coordinate search from its best point.
"""
import argparse
import concurrent.futures
import csv
import itertools
import json
import os
import shutil
import subprocess
import sys
import tempfile

PAPER = {"kitti": 67.7, "nuscenes": 85.4, "ate": 0.159, "aoe": 0.001}
FIXED = {
    "time_offset_jitter_ms": 11.1,
    "relative_speed_mean_mps": 0.0,
    "relative_speed_sigma_mps": 10.0,
    "lateral_speed_sigma_mps": 0.0,
}
COARSE = {
    "time_offset_bias_ms": [0.0, 20.0, 40.0],
    "position_sigma_long_m": [0.0, 0.1, 0.2, 0.3],
    "position_sigma_lat_m": [0.0, 0.05, 0.1, 0.2],
    "position_sigma_per_range": [0.0, 0.001, 0.002, 0.004],
    "yaw_sigma_rad": [0.0005, 0.001, 0.0015],
    "pixel_sigma_px": [0.0125],
}
# Steps of the coordinate search that follows the grid (two passes over the parameters).
STEPS = {
    "time_offset_bias_ms": 5.0,
    "position_sigma_long_m": 0.025,
    "position_sigma_lat_m": 0.0125,
    "position_sigma_per_range": 0.00025,
    "yaw_sigma_rad": 0.000125,
    "pixel_sigma_px": 0.00625,
}


def annotation_yaml(p):
    lines = ["annotation:", "  name: paper"]
    values = dict(FIXED)
    values.update(p)
    order = ["time_offset_bias_ms", "time_offset_jitter_ms", "relative_speed_mean_mps",
             "relative_speed_sigma_mps", "lateral_speed_sigma_mps", "position_sigma_long_m",
             "position_sigma_lat_m", "position_sigma_per_range", "yaw_sigma_rad",
             "pixel_sigma_px"]
    lines += [f"  {k}: {values[k]:g}" for k in order]
    return "\n".join(lines) + "\n"


ORACLE = "name: ground_truth\nscore_half_height_px: 100\n"


def score(sparksim, frames, work, p, policy):
    """The ground-truth oracle's overall metrics with annotation `p` (None: the exact labels)."""
    d = tempfile.mkdtemp(dir=work)
    path = "exact"
    if p is not None:
        path = os.path.join(d, "annotation.yaml")
        with open(path, "w") as f:
            f.write(annotation_yaml(p))
    subprocess.run([sparksim, "detect", "--frames", frames, "--detector",
                    "oracle:" + os.path.join(work, "ground_truth.yaml"),
                    "--annotation", path, "--eval", "--gt-min-visible", str(policy), "--threads",
                    "1", "-q", "--out", os.path.join(d, "det")], check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    with open(os.path.join(d, "det", "metrics.json")) as f:
        m = json.load(f)["overall"]
    shutil.rmtree(d)
    return {"kitti": m["kitti_bev_ap_r40"], "nuscenes": m["nuscenes_ap"], "ate": m["ate_m"],
            "aoe": m["aoe_rad"]}


def loss(r):
    return sum(((r[k] - PAPER[k]) / PAPER[k]) ** 2 for k in PAPER)


def run_grid(sparksim, frames, work, grid, policy, jobs):
    keys = list(grid)
    points = [dict(zip(keys, values)) for values in itertools.product(*(grid[k] for k in keys))]
    with concurrent.futures.ThreadPoolExecutor(jobs) as pool:
        results = list(pool.map(lambda p: score(sparksim, frames, work, p, policy), points))
    return [(p, r, loss(r)) for p, r in zip(points, results)]


def coordinate_search(sparksim, frames, work, start, policy, jobs, rows):
    """From the grid's best point, each parameter in turn moved by +-STEPS while that helps."""
    best_p, best_r, best_loss = start
    for _ in range(2):
        for k in STEPS:
            trials = [dict(best_p, **{k: round(best_p[k] + s * STEPS[k], 6)}) for s in (-1, 1)]
            trials = [p for p in trials if p[k] >= 0.0 or k == "time_offset_bias_ms"]
            with concurrent.futures.ThreadPoolExecutor(jobs) as pool:
                results = list(pool.map(lambda p: score(sparksim, frames, work, p, policy), trials))
            for p, r in zip(trials, results):
                rows.append((p, r, loss(r)))
                if loss(r) < best_loss:
                    best_p, best_r, best_loss = p, r, loss(r)
    return best_p, best_r, best_loss


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sparksim", default="build/sim/sparksim")
    ap.add_argument("--config", default="scenarios/random_paper_testset.yaml")
    ap.add_argument("--frames", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--policy", type=int, default=0, help="--gt-min-visible of the fit")
    ap.add_argument("--held-out-seeds", default="2027,2028",
                    help="seeds of the frames the fitted model is checked on")
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 2)
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    work = tempfile.mkdtemp(prefix="fit_annotation_")
    with open(os.path.join(work, "ground_truth.yaml"), "w") as f:
        f.write(ORACLE)

    def make_frames(seed):
        frames = os.path.join(work, f"frames_{seed}")
        subprocess.run([a.sparksim, "dataset", "--random", a.config, "--frames", str(a.frames),
                        "--seed", str(seed), "--labels-only", "--format", "kitti", "-q", "--out",
                        frames], check=True)
        return frames

    frames = make_frames(a.seed)
    rows = run_grid(a.sparksim, frames, work, COARSE, a.policy, a.jobs)
    best_p, best_r, best_loss = coordinate_search(
        a.sparksim, frames, work, min(rows, key=lambda row: row[2]), a.policy, a.jobs, rows)
    rows.sort(key=lambda row: row[2])

    with open(os.path.join(a.out, "fit.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(list(COARSE) + list(PAPER) + ["loss"])
        for p, r, l in rows:
            w.writerow([p[k] for k in COARSE] + [r[k] for k in PAPER] + [l])
    with open(os.path.join(a.out, "paper.yaml"), "w") as f:
        f.write(annotation_yaml(best_p))

    table = [("paper, ground-truth keypoints (real data)", PAPER)]
    held_out = [int(x) for x in a.held_out_seeds.split(",") if x]
    for policy in (0, 4):
        name = "all cars in view" if policy == 0 else ">= 4 visible"
        table.append((f"exact labels, {name}, seed {a.seed}",
                      score(a.sparksim, frames, work, None, policy)))
        table.append((f"`paper` annotation, {name}, seed {a.seed} (fitted)",
                      score(a.sparksim, frames, work, best_p, policy)))
    for seed in held_out:
        table.append((f"`paper` annotation, all cars in view, seed {seed} (held out)",
                      score(a.sparksim, make_frames(seed), work, best_p, 0)))
    with open(os.path.join(a.out, "fit.md"), "w") as f:
        f.write(f"{a.frames} frames of {a.config}, seed {a.seed}; fit with --gt-min-visible "
                f"{a.policy}; the best of {len(rows)} models (loss {best_loss:.4f}):\n\n")
        for k in COARSE:
            f.write(f"- {k}: {best_p[k]:g}\n")
        f.write("\n| labels | KITTI BEV AP R40 % | nuScenes AP % | ATE m | AOE rad |\n")
        f.write("|---|---|---|---|---|\n")
        for name, r in table:
            f.write(f"| {name} | {r['kitti']:.1f} | {r['nuscenes']:.1f} | {r['ate']:.3f} | "
                    f"{r['aoe']:.4f} |\n")
    shutil.rmtree(work)
    sys.stdout.write(open(os.path.join(a.out, "fit.md")).read())


if __name__ == "__main__":
    main()
