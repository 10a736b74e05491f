"""The PyTorch example (tools/torch_frames.py): a DataLoader with 2 workers yields exactly the
frames of `sparksim dataset --shard 0/2` and `--shard 1/2`, byte for byte."""

import sys

import numpy as np

from conftest import ASSET, RANDOM, SCALE, SOURCE, sparksim_cli

sys.path.insert(0, str(SOURCE / "tools"))
import torch_frames  # noqa: E402
from torch.utils.data import DataLoader  # noqa: E402

FRAMES, SEED = 5, 21


def test_dataloader_workers_are_the_cli_shards(sparksim, tmp_path):
    out = tmp_path / "dataset"
    for shard in ("0/2", "1/2"):
        sparksim_cli("dataset", "--random", RANDOM, "--frames", FRAMES, "--seed", SEED,
                     "--format", "yolo", "--asset", ASSET, "--resolution-scale", SCALE,
                     "--shard", shard, "--threads", 1, "--out", out)
    data = torch_frames.RandomFrames(RANDOM, FRAMES, seed=SEED, asset=ASSET,
                                     resolution_scale=SCALE)
    loader = DataLoader(data, batch_size=None, num_workers=2)
    by_worker = {0: [], 1: []}
    for item in loader:
        by_worker[item["worker"]].append(item)
    # Worker k made shard k's frames, each once, in order.
    assert [i["frame"] for i in by_worker[0]] == [0, 2, 4]
    assert [i["frame"] for i in by_worker[1]] == [1, 3]
    assert sparksim.shard_frames(FRAMES, 1, 2) == [1, 3]
    for item in by_worker[0] + by_worker[1]:
        name = f"{item['frame']:06d}"
        assert (out / "gt" / f"{name}.json").read_text() == item["labels_json"]
        image = item["image"].permute(1, 2, 0).contiguous().numpy()
        assert image.shape == (270, 480, 3)
        jpg = tmp_path / f"{name}.jpg"
        sparksim.write_image(str(jpg), image, description=item["image_description"])
        split = item["labels"]["split"]
        assert jpg.read_bytes() == (out / "images" / split / f"{name}.jpg").read_bytes()
        assert np.array_equal(item["keypoints"].numpy(),
                              np.array([c["keypoints"] for c in item["labels"]["cars"]]))
    # The batches of the example's collate stack the images.
    batch = torch_frames.collate(by_worker[0][:2])
    assert tuple(batch["image"].shape) == (2, 3, 270, 480) and batch["frame"] == [0, 2]
