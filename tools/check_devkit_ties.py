#!/usr/bin/env python3
"""What the official nuScenes devkit makes of detections that all have one score.

200 cars, each detected with a known centre error; the devkit's own accumulate + calc_tp
(nuscenes.eval.detection.algo) score them twice: with one score for every detection (as labels
scored as detections have) and with distinct scores. With one score the devkit's ATE is the
error of a single detection (the last sample's), not a mean: its confidence resampling meets a
flat curve. docs/results.md "Annotation noise" relies on this.

    /usr/bin/python3 -m venv --system-site-packages /tmp/nvenv
    /tmp/nvenv/bin/pip install --no-deps nuscenes-devkit==1.1.11 pyquaternion cachetools \
        descartes shapely scikit-learn joblib threadpoolctl cloudpickle narwhals
    /tmp/nvenv/bin/python tools/check_devkit_ties.py
"""
import numpy as np
from nuscenes.eval.common.data_classes import EvalBoxes
from nuscenes.eval.common.utils import center_distance
from nuscenes.eval.detection.algo import accumulate, calc_tp
from nuscenes.eval.detection.data_classes import DetectionBox

N = 200


def box(token, x, score=-1.0):
    return DetectionBox(sample_token=token, translation=(x, 0.0, 0.0), size=(1.9, 5.2, 1.0),
                        rotation=(1.0, 0.0, 0.0, 0.0), detection_name="car",
                        detection_score=score)


def ate(gt, errors, scores):
    det = EvalBoxes()
    for i in range(N):
        det.add_boxes(f"s{i}", [box(f"s{i}", 10.0 + i + errors[i], float(scores[i]))])
    return calc_tp(accumulate(gt, det, "car", center_distance, 2.0), 0.1, "trans_err")


def main():
    rng = np.random.default_rng(1)
    errors = np.abs(rng.normal(0.0, 0.2, N))
    gt = EvalBoxes()
    for i in range(N):
        gt.add_boxes(f"s{i}", [box(f"s{i}", 10.0 + i)])
    print(f"mean centre error                {errors.mean():.4f} m")
    print(f"one score for all:  devkit ATE   {ate(gt, errors, np.ones(N)):.4f} m "
          f"(the last sample's error: {errors[-1]:.4f} m)")
    print(f"distinct scores:    devkit ATE   {ate(gt, errors, rng.uniform(0.5, 1.0, N)):.4f} m")


if __name__ == "__main__":
    main()
