"""Shared fixtures of the Python module's tests: the source tree, the sparksim binary (both
from CTest's environment), and the CLI run on small frames (a quarter of the camera's size)."""

import json
import os
import subprocess
from pathlib import Path

import pytest

SOURCE = Path(os.environ.get("SPARKSIM_SOURCE_DIR", Path(__file__).resolve().parents[2]))
BINARY = os.environ.get("SPARKSIM_BINARY", str(SOURCE / "build/sim/sparksim"))
ASSET = str(SOURCE / "assets/eav24/eav24.glb")
RANDOM = str(SOURCE / "scenarios/random_default.yaml")
SCALE = 0.25  # 480 x 270


def sparksim_cli(*args):
    """Runs the sparksim binary; fails the test with its output unless it exits 0."""
    run = subprocess.run([BINARY, *map(str, args)], capture_output=True, text=True)
    assert run.returncode == 0, f"sparksim {' '.join(map(str, args))}: {run.stderr}"
    return run


def without_split(labels_json):
    """A dataset frame's labels.json text as `sparksim render` writes it (no split)."""
    labels = json.loads(labels_json)
    assert labels["split"] in ("train", "val", "test")
    split = f',\n "split": "{labels["split"]}"'
    assert labels_json.count(split) == 1
    return labels_json.replace(split, "")


@pytest.fixture(scope="session")
def sparksim():
    import sparksim as module

    return module


@pytest.fixture(scope="session")
def random_frames(sparksim):
    """random_default.yaml's frames at a quarter of the size."""
    return sparksim.Frames(random=RANDOM, asset=ASSET, resolution_scale=SCALE)
