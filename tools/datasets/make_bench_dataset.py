"""A larger synthetic LeRobot v3.0 dataset for `lafm bench data` (not committed): two cameras (AV1, H.264 or PNG).

    .venv-datasets/bin/python tools/datasets/make_bench_dataset.py OUT [--size 128] [--episodes 10] [--frames 100] [--codec av1|h264|png]
"""

import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "sim"))
from lafm_sim.lerobot import Episode, write_dataset  # noqa: E402


def frames(cam: int, episode: int, n: int, size: int) -> np.ndarray:
    y, x = np.mgrid[0:size, 0:size].astype(np.float64)
    out = []
    for f in range(n):
        cx = (10 + 1.5 * f + 5 * cam) % size
        cy = (20 + 8 * episode + 0.7 * f) % size
        blob = np.exp(-((x - cx) ** 2 + (y - cy) ** 2) / (2 * (size / 10) ** 2))
        rgb = np.stack([40 + 150 * blob + 0.4 * x, 60 + 100 * (1 - blob) * (y / size) + 30 * cam, 90 + 120 * blob + 0.3 * y], -1)
        out.append(np.clip(rgb, 0, 255).astype(np.uint8))
    return np.stack(out)


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("out")
    p.add_argument("--size", type=int, default=128)
    p.add_argument("--episodes", type=int, default=10)
    p.add_argument("--frames", type=int, default=100)
    p.add_argument("--codec", default="av1", choices=["av1", "h264", "png"])
    a = p.parse_args()
    rng = np.random.default_rng(0)
    eps = []
    for e in range(a.episodes):
        n = a.frames
        eps.append(Episode(f"task {e % 3}", {
            "observation.state": rng.normal(size=(n, 8)).astype(np.float32),
            "action": rng.normal(size=(n, 7)).astype(np.float32),
            "observation.images.image": frames(0, e, n, a.size),
            "observation.images.wrist_image": frames(1, e, n, a.size),
        }))
    cams = (a.size, a.size, 3)
    kind = "image" if a.codec == "png" else "video"
    write_dataset(a.out, "v3.0", 10, eps,
                  {"observation.state": ("float32", (8,)), "action": ("float32", (7,)),
                   "observation.images.image": (kind, cams), "observation.images.wrist_image": (kind, cams)},
                  video_codecs={} if kind == "image" else {"observation.images.image": a.codec, "observation.images.wrist_image": a.codec},
                  episodes_per_file=5)


if __name__ == "__main__":
    main()
