"""Writes the small LeRobot fixtures of crates/lafm/tests/fixtures/lerobot/ (v3.0 and v2.1, PNG image
and AV1 / H.264 video features) with the project's Python writer `sim/lafm_sim/lerobot.py` (pyarrow +
PyAV, independent of the Rust reader).

Regenerate (pinned versions in requirements.txt):
    python3 -m venv .venv-datasets && .venv-datasets/bin/pip install -r tools/datasets/requirements.txt
    .venv-datasets/bin/python tools/datasets/make_fixtures.py crates/lafm/tests/fixtures/lerobot

Beside the datasets, source/{camera}.rgb holds the uncompressed source frames (uint8, frames x 64 x
64 x 3 in global frame order) that the Rust tests compare decoded frames against (PSNR).
"""

import os
import shutil
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "sim"))
from lafm_sim.lerobot import Episode, write_dataset  # noqa: E402

FPS = 10
LENGTHS = [12, 9, 15]
TASKS = ["pick up the red cube", "open the top drawer", "pick up the red cube"]
SIZE = 64
# Higher quality than the simulators' defaults: the Rust tests compare decoded frames with the sources (PSNR).
CODEC_OPTIONS = {"h264": {"crf": "18", "preset": "medium"}, "av1": {"preset": "8"}}


def frames(cam: int, episode: int, n: int) -> np.ndarray:
    """Smooth images (video-friendly) with a blob that moves a few pixels per frame."""
    y, x = np.mgrid[0:SIZE, 0:SIZE].astype(np.float64)
    out = []
    for f in range(n):
        cx = 10 + 3.0 * f + 5 * cam
        cy = 20 + 8 * episode + 1.5 * f
        blob = np.exp(-((x - cx) ** 2 + (y - cy) ** 2) / (2 * 6.0**2))
        r = 40 + 150 * blob + 0.8 * x
        g = 60 + 100 * (1 - blob) * (y / SIZE) + 30 * cam
        b = 90 + 120 * blob * (episode + 1) / 3 + 0.5 * y
        out.append(np.clip(np.stack([r, g, b], -1), 0, 255).astype(np.uint8))
    return np.stack(out)


def episodes() -> list:
    eps = []
    for e, n in enumerate(LENGTHS):
        f = np.arange(n, dtype=np.float32)
        state = np.stack([np.full(n, e, np.float32), f / 10, np.sin(f)], -1)
        action = np.stack([e * 100 + f, -0.5 * f], -1).astype(np.float32)
        eps.append(Episode(TASKS[e], {"observation.state": state, "action": action,
                                      "observation.images.top": frames(0, e, n),
                                      "observation.images.wrist": frames(1, e, n)}))
    return eps


# v3.0: episodes 0-1 share data / video file 000, episode 2 is in file 001.
KW = {"episodes_per_file": 2, "codec_options": CODEC_OPTIONS, "robot_type": "fixture"}


def main(out: str) -> None:
    if os.path.exists(out):
        shutil.rmtree(out)
    eps = episodes()
    os.makedirs(os.path.join(out, "source"))
    for cam in ("observation.images.top", "observation.images.wrist"):
        np.concatenate([e.data[cam] for e in eps]).tofile(os.path.join(out, "source", f"{cam}.rgb"))
    vec = {"observation.state": ("float32", (3,)), "action": ("float32", (2,))}
    cams = (SIZE, SIZE, 3)
    for version, tag in (("v3.0", "v30"), ("v2.1", "v21")):
        write_dataset(os.path.join(out, f"{tag}_video"), version, FPS, eps,
                      {**vec, "observation.images.top": ("video", cams), "observation.images.wrist": ("video", cams)},
                      video_codecs={"observation.images.top": "av1", "observation.images.wrist": "h264"}, **KW)
        image_eps = [Episode(e.task, {k: v for k, v in e.data.items() if k != "observation.images.wrist"}) for e in eps]
        write_dataset(os.path.join(out, f"{tag}_image"), version, FPS, image_eps,
                      {**vec, "observation.images.top": ("image", cams)}, **KW)


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "crates/lafm/tests/fixtures/lerobot")
