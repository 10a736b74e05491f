"""Rendering releases the GIL: Python runs while a frame renders, and two Python threads
render side by side. CTest runs this file alone (RUN_SERIAL), so that it has the 2-core
machine's cores to itself."""

import hashlib
import threading
import time

import numpy as np
import pytest

from conftest import ASSET, RANDOM

FRAMES = [0, 1, 2, 3]


def test_python_runs_while_a_frame_renders(sparksim):
    """While another thread renders a frame, this one keeps running Python: no pause comes
    near the render's length (a render holding the GIL would stop this thread throughout)."""
    frames = sparksim.Frames(random=RANDOM, asset=ASSET)
    frames.frame(0, seed=9, threads=1)  # the stages built
    worker = threading.Thread(target=frames.frame, args=(1,), kwargs={"seed": 9, "threads": 1})
    start = last = time.perf_counter()
    longest, loops = 0.0, 0
    worker.start()
    while worker.is_alive():
        now = time.perf_counter()
        longest = max(longest, now - last)
        last = now
        loops += 1
    render_s = time.perf_counter() - start
    print(f"a 1920 x 1080 frame in {render_s:.2f} s; the longest pause of this thread "
          f"{1e3 * longest:.1f} ms over {loops} loops")
    assert render_s > 0.2 and loops > 1000
    assert longest < 0.25 * render_s


def two_threads_ratio(work):
    """Time of `work(0)` and `work(1)` on two threads over their time one after the other,
    the better of two rounds."""
    serial_s, parallel_s = [], []
    for _ in range(2):
        start = time.perf_counter()
        work(0)
        work(1)
        serial_s.append(time.perf_counter() - start)
        threads = [threading.Thread(target=work, args=(i,)) for i in (0, 1)]
        start = time.perf_counter()
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        parallel_s.append(time.perf_counter() - start)
    return min(parallel_s) / min(serial_s), min(serial_s), min(parallel_s)


def test_two_threads_render_faster_than_one(sparksim):
    # What the machine gives this process now: two threads of a work that releases the GIL
    # (hashlib over 64 MB) against one. Near 0.5 on two free cores; near 1 when other work
    # holds them, and then no render can show a speed-up.
    data = b"\x5a" * (64 << 20)
    reference, _, _ = two_threads_ratio(lambda i: hashlib.sha256(data).digest())
    if reference > 0.7:
        pytest.skip(f"two threads of hashlib take {reference:.2f} of one thread's time here: "
                    f"the machine has no second core free now")
    frames = sparksim.Frames(random=RANDOM, asset=ASSET, resolution_scale=0.5)
    for k in FRAMES:  # every scene's stage built
        frames.frame(k, seed=9, threads=1)
    made = {}

    def render(i):  # thread i: frames i and i + 2, each on one TBB thread
        for k in FRAMES[i::2]:
            made[k] = frames.frame(k, seed=9, threads=1)

    ratio, serial_s, parallel_s = two_threads_ratio(render)
    print(f"4 frames of 960 x 540: one thread {serial_s:.2f} s, two threads {parallel_s:.2f} s, "
          f"ratio {ratio:.2f} (hashlib's {reference:.2f})")
    for k in FRAMES:  # the frames made side by side are the frames made alone
        alone = frames.frame(k, seed=9, threads=1)
        assert made[k].labels_json == alone.labels_json and np.array_equal(made[k].rgb, alone.rgb)
    assert ratio < 0.8
