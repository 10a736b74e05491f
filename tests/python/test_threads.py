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
    """(ratio, one thread s, two threads s): `work(0)` and `work(1)` on two threads against
    one after the other."""
    start = time.perf_counter()
    work(0)
    work(1)
    serial_s = time.perf_counter() - start
    threads = [threading.Thread(target=work, args=(i,)) for i in (0, 1)]
    start = time.perf_counter()
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    parallel_s = time.perf_counter() - start
    return parallel_s / serial_s, serial_s, parallel_s


def test_two_threads_render_faster_than_one(sparksim):
    frames = sparksim.Frames(random=RANDOM, asset=ASSET, resolution_scale=0.5)
    for k in FRAMES:  # every scene's stage built
        frames.frame(k, seed=9, threads=1)
    made = {}

    def render(i):  # thread i: frames i and i + 2, each on one TBB thread
        for k in FRAMES[i::2]:
            made[k] = frames.frame(k, seed=9, threads=1)

    # Each round next to a reference that releases the GIL (hashlib over 64 MB on two threads
    # against one): near 0.5 when the machine gives this process two cores, near 1 when other
    # work holds them; only rounds with two cores free count (the machine may be shared).
    data = b"\x5a" * (64 << 20)
    rounds = []
    for _ in range(5):
        reference, _, _ = two_threads_ratio(lambda i: hashlib.sha256(data).digest())
        rounds.append((reference, *two_threads_ratio(render)))
    free = [r for r in rounds if r[0] < 0.7]
    if not free:
        pytest.skip("no second core free in any round: hashlib on two threads took "
                    + ", ".join(f"{r[0]:.2f}" for r in rounds) + " of one thread's time")
    reference, ratio, serial_s, parallel_s = min(free, key=lambda r: r[1])
    print(f"4 frames of 960 x 540: one thread {serial_s:.2f} s, two threads {parallel_s:.2f} s, "
          f"ratio {ratio:.2f} (hashlib's {reference:.2f}; {len(free)} of 5 rounds with two "
          f"cores free)")
    for k in FRAMES:  # the frames made side by side are the frames made alone
        alone = frames.frame(k, seed=9, threads=1)
        assert made[k].labels_json == alone.labels_json and np.array_equal(made[k].rgb, alone.rgb)
    assert ratio < 0.8
