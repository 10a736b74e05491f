"""The detector and the evaluator from Python: SPARK's visibility filter and PnP on keypoint
arrays, the oracle's keypoints, and the metrics."""

import numpy as np
import pytest

from conftest import ASSET, RANDOM


def frames_with_cars(sparksim, n):
    frames = sparksim.Frames(random=RANDOM, asset=ASSET, images=False)
    return [frames.frame(k, seed=13).labels for k in range(n)]


def test_exact_keypoints_give_the_labelled_poses(sparksim):
    asset = sparksim.load_asset(ASSET)
    solved = 0
    for labels in frames_with_cars(sparksim, 6):
        camera = sparksim.Camera.from_labels(labels)
        oracle = sparksim.oracle_keypoints(labels, "exact", seed=1)
        n = len(oracle["scores"])
        assert oracle["keypoints"].shape == (n, 9, 3) and oracle["boxes"].shape == (n, 4)
        dets = sparksim.estimate_poses(oracle["keypoints"], camera, asset, boxes=oracle["boxes"],
                                       scores=oracle["scores"], source_ids=oracle["source_ids"],
                                       labels=labels)
        d = dets.to_dict()
        assert (d["frame"], d["seed"]) == (labels["frame"], labels["seed"])
        assert len(dets) == len(d["detections"]) == dets.cam_from_car.shape[0]
        by_id = {car["id"]: car for car in labels["cars"]}
        for pose, det in zip(dets.cam_from_car, d["detections"]):
            truth = np.array(by_id[det["source_id"]]["cam_from_car"]).reshape(4, 4)
            assert np.abs(pose[:3, 3] - truth[:3, 3]).max() < 1e-6
            assert np.abs(pose[:3, :3] - truth[:3, :3]).max() < 1e-6
            solved += 1
    assert solved >= 6


def test_visibility_filter_drops_hidden_keypoints(sparksim):
    asset = sparksim.load_asset(ASSET)
    labels = frames_with_cars(sparksim, 1)[0]
    camera = sparksim.Camera.from_labels(labels)
    oracle = sparksim.oracle_keypoints(labels, "exact")
    keypoints = oracle["keypoints"].copy()
    keypoints[:, :, 2] = 0.4  # every score below t_vis = 0.5
    dets = sparksim.estimate_poses(keypoints, camera, asset)
    assert len(dets) == 0 and dets.discarded["too_few_points"] == len(keypoints)
    kept = sparksim.estimate_poses(keypoints, camera, asset, t_vis=0.3, min_points=4)
    assert len(kept) + kept.discarded["too_few_points"] + kept.discarded["below_road"] + \
        kept.discarded["behind_camera"] + kept.discarded["solver_failed"] == len(keypoints)


def test_evaluate_exact_and_empty_detections(sparksim):
    asset = sparksim.load_asset(ASSET)
    labels = frames_with_cars(sparksim, 8)
    exact, none = [], []
    for l in labels:
        camera = sparksim.Camera.from_labels(l)
        o = sparksim.oracle_keypoints(l, "exact")
        exact.append(sparksim.estimate_poses(o["keypoints"], camera, asset, boxes=o["boxes"],
                                             scores=o["scores"]))
        none.append(sparksim.estimate_poses(np.zeros((0, 9, 3)), camera, asset))
    good = sparksim.evaluate(labels, exact)
    bad = sparksim.evaluate(labels, none)
    assert good["frames"] == 8 and good["bins"]
    # Every detection is exact and matches its car; the cars the oracle cannot see (fewer than
    # 4 keypoints in view) are the misses.
    in_view = sum(car["in_view"] for l in labels for car in l["cars"])
    detected = sum(len(d) for d in exact)
    assert good["overall"]["ground_truth"] == in_view and detected > in_view / 2
    assert good["overall"]["matched"] == detected
    assert good["overall"]["detection_rate"] == pytest.approx(detected / in_view, abs=1e-12)
    assert good["overall"]["ate_m"] < 1e-6
    assert bad["overall"]["detection_rate"] == 0 and bad["overall"]["nuscenes_ap"] == 0
