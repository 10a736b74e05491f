"""Frames from Python are the command line's frames: pixels, depth, ids and labels."""

import json
import threading

import numpy as np
import pytest
from PIL import Image

from conftest import ASSET, RANDOM, SCALE, SOURCE, sparksim_cli, without_split


def test_random_frame_is_the_cli_render(sparksim, random_frames, tmp_path):
    f = random_frames.frame(3, seed=7)
    sparksim_cli("render", "--random", RANDOM, "--seed", 7, "--frame", 3, "--asset", ASSET,
                 "--resolution-scale", SCALE, "--out", tmp_path)
    # PNG decoded by Pillow, not by sparksim: the pixels themselves.
    assert np.array_equal(np.asarray(Image.open(tmp_path / "rgb.png").convert("RGB")), f.rgb)
    ids = np.asarray(Image.open(tmp_path / "ids.png")).astype(np.uint16)
    assert np.array_equal(ids, f.ids)
    assert np.array_equal(sparksim.read_image(str(tmp_path / "depth.exr"), "float32"), f.depth)
    assert (tmp_path / "labels.json").read_text() == without_split(f.labels_json)
    assert f.labels == json.loads(f.labels_json)
    assert (f.labels["frame"], f.labels["seed"]) == (3, 7)
    # Something to compare: cars in view, their pixels in the id image.
    assert any(car["in_view"] for car in f.labels["cars"])
    assert ids.max() >= 1


def test_scenario_frame_is_the_cli_render(sparksim, tmp_path):
    scenario = str(SOURCE / "scenarios/approach_120m.yaml")
    frames = sparksim.Frames(scenario=scenario, asset=ASSET, resolution_scale=0.125)
    assert frames.num_frames > 4
    f = frames.frame(4)
    sparksim_cli("render", "--scenario", scenario, "--frame", 4, "--asset", ASSET,
                 "--resolution-scale", 0.125, "--out", tmp_path)
    assert np.array_equal(np.asarray(Image.open(tmp_path / "rgb.png").convert("RGB")), f.rgb)
    assert (tmp_path / "labels.json").read_text() == without_split(f.labels_json)
    assert f.labels["split"] == "test"


def test_dataset_frames_byte_for_byte(sparksim, random_frames, tmp_path):
    """gt/NNNNNN.json is the frame's labels_json; images/ is its rgb through the same JPEG
    writer, with the frame's metadata."""
    sparksim_cli("dataset", "--random", RANDOM, "--frames", 3, "--seed", 11, "--format", "yolo",
                 "--asset", ASSET, "--resolution-scale", SCALE, "--out", tmp_path / "d")
    for k in range(3):
        f = random_frames.frame(k, seed=11)
        name = f"{k:06d}"
        assert (tmp_path / "d/gt" / f"{name}.json").read_text() == f.labels_json
        jpg = tmp_path / f"{name}.jpg"
        sparksim.write_image(str(jpg), f.rgb, description=f.image_description)
        split = f.labels["split"]
        assert jpg.read_bytes() == (tmp_path / "d/images" / split / f"{name}.jpg").read_bytes()


def test_labels_only_frames_are_the_datasets(sparksim, tmp_path):
    frames = sparksim.Frames(random=RANDOM, asset=ASSET, images=False)
    sparksim_cli("dataset", "--random", RANDOM, "--frames", 4, "--seed", 5, "--format", "yolo",
                 "--labels-only", "--asset", ASSET, "--out", tmp_path)
    for k in range(4):
        f = frames.frame(k, seed=5)
        assert f.rgb is None and f.depth is None and f.ids is None
        assert (tmp_path / "gt" / f"{k:06d}.json").read_text() == f.labels_json
        assert all(car["box2d_visible"] is None for car in f.labels["cars"])


def test_rolling_shutter_frame_is_the_datasets_in_render_too(sparksim, tmp_path):
    """Moving cars through a rolling shutter: render places them over the shutter's window as
    the dataset does, so both write the same labels."""
    rolling = str(SOURCE / "scenarios/random_rolling_shutter.yaml")
    frames = sparksim.Frames(random=rolling, asset=ASSET, resolution_scale=0.125)
    f = frames.frame(2, seed=3)
    assert any("label_time_s" in car for car in f.labels["cars"])
    sparksim_cli("render", "--random", rolling, "--seed", 3, "--frame", 2, "--asset", ASSET,
                 "--resolution-scale", 0.125, "--out", tmp_path / "r")
    sparksim_cli("dataset", "--random", rolling, "--frames", 3, "--seed", 3, "--format", "yolo",
                 "--asset", ASSET, "--resolution-scale", 0.125, "--out", tmp_path / "d")
    assert (tmp_path / "d/gt/000002.json").read_text() == f.labels_json
    assert (tmp_path / "r/labels.json").read_text() == without_split(f.labels_json)
    assert np.array_equal(np.asarray(Image.open(tmp_path / "r/rgb.png").convert("RGB")), f.rgb)


def test_arrays_shapes_dtypes_strides_without_copies(random_frames):
    f = random_frames.frame(0, seed=1)
    h, w = 270, 480
    assert (f.rgb.shape, f.rgb.dtype, f.rgb.strides) == ((h, w, 3), np.uint8, (3 * w, 3, 1))
    assert (f.depth.shape, f.depth.dtype, f.depth.strides) == ((h, w), np.float32, (4 * w, 4))
    assert (f.ids.shape, f.ids.dtype, f.ids.strides) == ((h, w), np.uint16, (2 * w, 2))
    for a in (f.rgb, f.depth, f.ids):
        assert a.flags.c_contiguous and a.flags.writeable
        assert not a.flags.owndata and a.base is not None  # the buffer the renderer filled
    assert f.rgb is f.rgb  # the same array each time, not a copy per access
    # The camera the labels name is the image's.
    assert (f.labels["camera"]["width"], f.labels["camera"]["height"]) == (w, h)
    # Ids: 0 for track and sky, car k's pixels where its visible box is.
    cars = f.labels["cars"]
    assert set(np.unique(f.ids)) <= set(range(len(cars) + 1))
    for car in cars:
        ys, xs = np.nonzero(f.ids == car["id"])
        if car["box2d_visible"] is None:
            assert len(xs) == 0
        else:
            x1, y1, x2, y2 = car["box2d_visible"]
            assert (xs.min() - 0.5, ys.min() - 0.5, xs.max() + 0.5, ys.max() + 0.5) == (
                x1, y1, x2, y2)
    # Depth: finite on cars, metres along the optical axis within the car's labelled range.
    for car in cars:
        d = f.depth[f.ids == car["id"]]
        if d.size:
            assert np.all(np.isfinite(d))
            assert abs(np.median(d) - car["cam_from_car"][11]) < 4.0
    # The arrays outlive their frame.
    rgb = f.rgb
    copy = rgb.copy()
    del f
    assert np.array_equal(rgb, copy)


def test_same_frame_on_any_thread_count(random_frames):
    one = random_frames.frame(5, seed=2, threads=1)
    two = random_frames.frame(5, seed=2, threads=2)
    results = {}
    worker = threading.Thread(target=lambda: results.update(f=random_frames.frame(5, seed=2)))
    worker.start()
    worker.join()
    for f in (two, results["f"]):
        assert f.labels_json == one.labels_json
        assert np.array_equal(f.rgb, one.rgb) and np.array_equal(f.ids, one.ids)
        assert np.array_equal(f.depth, one.depth)
    # And another seed is another frame.
    assert random_frames.frame(5, seed=3).labels_json != one.labels_json


def test_camera_projects_the_labels_keypoints(sparksim, random_frames):
    f = random_frames.frame(1, seed=4)
    camera = sparksim.Camera.from_labels(f.labels)
    assert np.allclose(camera.K, np.array(f.labels["camera"]["K"]).reshape(3, 3), rtol=0, atol=0)
    assert camera.width == random_frames.camera.width == 480
    keypoints = random_frames.asset.keypoints
    checked = 0
    for car in f.labels["cars"]:
        cam_from_car = np.array(car["cam_from_car"]).reshape(4, 4)
        points = keypoints @ cam_from_car[:3, :3].T + cam_from_car[:3, 3]
        uv, in_front, in_model = camera.project(points)
        for (u, v, vis), p, front, model in zip(car["keypoints"], uv, in_front, in_model):
            if vis > 0:
                assert front and model
                assert abs(p[0] - u) < 1e-9 and abs(p[1] - v) < 1e-9
                checked += 1
    assert checked >= 4


def test_camera_keywords_are_the_intrinsics(sparksim):
    c = sparksim.Camera(width=640, height=480, fx=500.0, fy=510.0, cx=319.5, cy=239.5,
                        dist=[-0.1, 0.01, 0.0, 0.0])
    assert c.K.tolist() == [[500.0, 0.0, 319.5], [0.0, 510.0, 239.5], [0.0, 0.0, 1.0]]
    uv, in_front, _ = c.project(np.array([[0.0, 0.0, 10.0], [1.0, 0.0, -10.0]]))
    assert uv[0].tolist() == [319.5, 239.5] and in_front.tolist() == [True, False]
    d = sparksim.Camera()
    assert (d.width, d.height, d.fx, d.cx) == (1920, 1080, 1371.0, 959.5)
    half = sparksim.load_camera(str(SOURCE / "assets/cameras/eav24_front_left.yaml")).scaled(0.5)
    assert (half.width, half.height) == (960, 540)


def test_asset_and_scene(sparksim):
    asset = sparksim.load_asset(ASSET)
    assert asset.keypoints.shape == (9, 3)
    assert abs(asset.dims["length"] - 5.233) < 1e-3
    info = asset.info()
    assert [k["name"] for k in info["keypoints"]] == list(sparksim.KEYPOINT_NAMES)
    scene = sparksim.load_scene(str(SOURCE / "scenes/banked_oval.yaml"))
    assert scene.closed and scene.length_m > 100


def test_bad_yaml_raises_with_file_line_and_key(sparksim, tmp_path):
    bad = str(SOURCE / "tests/fixtures/bad_random_unknown_key.yaml")
    with pytest.raises(sparksim.Error) as caught:
        sparksim.Frames(random=bad, asset=ASSET)
    e = caught.value
    assert isinstance(e, ValueError)
    assert (e.file, e.line, e.key) == (bad, 7, "sun.azimut_deg")
    # The command line's message, word for word.
    run = __import__("subprocess").run(
        [__import__("conftest").BINARY, "dataset", "--random", bad, "--frames", "1", "--asset",
         ASSET, "--out", str(tmp_path)], capture_output=True, text=True)
    assert run.returncode == 2 and str(e) in run.stderr
    camera = str(SOURCE / "tests/fixtures/bad_camera.yaml")
    with pytest.raises(sparksim.Error) as caught:
        sparksim.load_camera(camera)
    assert (caught.value.file, caught.value.line, caught.value.key) == (camera, 2, "focal_px")


def test_bad_options_name_the_keyword(sparksim):
    with pytest.raises(sparksim.Error) as caught:
        sparksim.Frames(random=RANDOM, asset=ASSET, edge_spp=3)
    assert caught.value.key == "edge_spp"
    with pytest.raises(sparksim.Error) as caught:
        sparksim.Frames(random=RANDOM, asset=ASSET, resolution_scale=5)
    assert caught.value.key == "resolution_scale"
    with pytest.raises(sparksim.Error) as caught:
        sparksim.Frames(scenario=str(SOURCE / "scenarios/approach_120m.yaml"),
                        asset=ASSET, images=False).frame(100000)
    assert caught.value.key == "frame"
    with pytest.raises(sparksim.Error) as caught:
        sparksim.Frames(random=RANDOM, asset="/nonexistent/car.glb")
    assert caught.value.file == "/nonexistent/car.glb"


def test_scene_frame_by_hand_is_the_cli_render(sparksim, tmp_path):
    """A scene with cars placed in track coordinates: dicts or the command line's strings."""
    scene = str(SOURCE / "scenes/yas_marina_straight.yaml")
    camera = str(SOURCE / "assets/cameras/eav24_front_left.yaml")
    cars = [{"s": 115.6, "d": 1.5}, "s=145.6,d=-2,yaw_deg=25,livery=blue"]
    frames = sparksim.Frames(scene=scene, camera=camera, ego={"s": 100, "d": 0.25}, cars=cars,
                             asset=ASSET, resolution_scale=SCALE)
    f = frames.frame(2, seed=5)
    sparksim_cli("render", "--scene", scene, "--camera", camera, "--ego", "s=100,d=0.25",
                 "--car", "s=115.6,d=1.5", "--car", "s=145.6,d=-2,yaw_deg=25,livery=blue",
                 "--frame", 2, "--seed", 5, "--asset", ASSET, "--resolution-scale", SCALE,
                 "--out", tmp_path)
    assert np.array_equal(np.asarray(Image.open(tmp_path / "rgb.png").convert("RGB")), f.rgb)
    # A frame by hand is in no dataset: no split, render's labels.json as it is.
    assert "split" not in f.labels
    assert (tmp_path / "labels.json").read_text() == f.labels_json
    assert [car["id"] for car in f.labels["cars"]] == [1, 2]
    assert abs(f.labels["cars"][1]["heading_deg"] - 25) < 1.0
    with pytest.raises(sparksim.Error) as caught:
        sparksim.Frames(scene=scene, camera=camera, cars=[{"d": 1.0}], asset=ASSET)
    assert caught.value.key == "cars s"
    with pytest.raises(sparksim.Error) as caught:
        sparksim.Frames(scene=scene, camera=camera, cars=["s=120,speed=3"], asset=ASSET)
    assert caught.value.key == "cars speed"
