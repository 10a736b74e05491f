"""Random sparksim frames rendered on the fly for PyTorch (docs/python.md).

`RandomFrames` is an `IterableDataset` over frames 0 .. num_frames - 1 of a random dataset
configuration drawn with one seed. Each DataLoader worker k of N makes exactly the frames of
`sparksim dataset --shard k/N` (`sparksim.shard_frames`), and frame k is the frame the CLI
writes as frame k: every random draw is a hash of (seed, frame, purpose), so the frames depend
on neither the worker, the thread nor the order.

    PYTHONPATH=build/python /usr/bin/python3 tools/torch_frames.py \\
        --random scenarios/random_default.yaml --frames 8 --workers 2 --resolution-scale 0.25
"""

import argparse
import time

import torch
from torch.utils.data import DataLoader, IterableDataset, get_worker_info

import sparksim


class RandomFrames(IterableDataset):
    """Frames of `random` (a random dataset configuration) drawn with `seed`.

    Yields dicts: `frame` (the index), `worker`, `image` (3 x H x W uint8 tensor sharing the
    rendered buffer), `depth` (H x W float32), `ids` (H x W, int32: torch has no uint16),
    `keypoints` (cars x 9 x 3: u, v, visibility), `labels` (the labels.json dict) and
    `labels_json`. `options` are sparksim.Frames' keyword arguments (resolution_scale, spp,
    edge_spp, shadows, images, ...); `threads` the render threads per worker (1 suits a worker
    per core).
    """

    def __init__(self, random, num_frames, seed=0, threads=1, **options):
        super().__init__()
        self.random = random
        self.num_frames = num_frames
        self.seed = seed
        self.threads = threads
        self.options = options

    def shard(self):
        """(k, N): this worker's shard, (0, 1) outside a DataLoader worker."""
        info = get_worker_info()
        return (info.id, info.num_workers) if info is not None else (0, 1)

    def __iter__(self):
        k, n = self.shard()
        # Made in the worker (a loaded source does not cross processes): scenes, asset, camera.
        frames = sparksim.Frames(random=self.random, **self.options)
        for index in sparksim.shard_frames(self.num_frames, k, n):
            f = frames.frame(index, seed=self.seed, threads=self.threads)
            item = {
                "frame": index,
                "worker": k,
                "labels": f.labels,
                "labels_json": f.labels_json,
                "image_description": f.image_description,
                "keypoints": torch.tensor(
                    [car["keypoints"] for car in f.labels["cars"]], dtype=torch.float64
                ).reshape(-1, 9, 3),
            }
            if f.rgb is not None:
                item["image"] = torch.from_numpy(f.rgb).permute(2, 0, 1)
                item["depth"] = torch.from_numpy(f.depth)
                item["ids"] = torch.from_numpy(f.ids.astype("int32"))
            yield item


def collate(items):
    """A batch: images stacked (B x 3 x H x W), everything else as lists (cars per frame vary)."""
    batch = {key: [item[key] for item in items] for key in items[0]}
    if "image" in batch:
        batch["image"] = torch.stack(batch["image"])
    return batch


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--random", default="scenarios/random_default.yaml")
    parser.add_argument("--asset", default="assets/eav24/eav24.glb")
    parser.add_argument("--frames", type=int, default=8)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--batch-size", type=int, default=2)
    parser.add_argument("--resolution-scale", type=float, default=0.25)
    a = parser.parse_args()
    data = RandomFrames(a.random, a.frames, seed=a.seed, asset=a.asset,
                        resolution_scale=a.resolution_scale)
    loader = DataLoader(data, batch_size=a.batch_size, num_workers=a.workers, collate_fn=collate)
    start = time.monotonic()
    for batch in loader:
        cars = sum(len(labels["cars"]) for labels in batch["labels"])
        print(f"frames {batch['frame']} from workers {batch['worker']}: images "
              f"{tuple(batch['image'].shape)}, {cars} cars")
    print(f"{a.frames} frames in {time.monotonic() - start:.1f} s")


if __name__ == "__main__":
    main()
