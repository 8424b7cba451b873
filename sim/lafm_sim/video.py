"""Rollout videos: one H.264 mp4 per episode, the cameras side by side at `size` px each, named
`<stem>_<success|failure>.mp4` once the episode's outcome is known (PyAV, yuv420p)."""

import os
import re
from fractions import Fraction

import av
import numpy as np
from PIL import Image

SIZE = 128  # px per camera: small enough to link from a results page


def slug(text, limit=120):
    """A file-name piece: lower case, runs of other characters as one '-'."""
    return re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-")[:limit].rstrip("-")


def tile(images, size=SIZE):
    """HxWx3 uint8 images, each resized to size x size (bilinear), side by side."""
    out = []
    for im in images:
        if im.shape[:2] != (size, size):
            im = np.asarray(Image.fromarray(im).resize((size, size), Image.BILINEAR))
        out.append(im)
    return np.concatenate(out, axis=1)


class EpisodeVideo:
    """Frames are encoded as they come into a hidden file; `close(success)` gives it its final name."""

    def __init__(self, folder, stem, fps, cameras, size=SIZE):
        os.makedirs(folder, exist_ok=True)
        self.folder, self.stem, self.size, self.frames = folder, stem, size, 0
        self.tmp = os.path.join(folder, f".{stem}.mp4.partial")
        self.container = av.open(self.tmp, "w", format="mp4")
        self.stream = self.container.add_stream("libx264", rate=fps, options={"crf": "28", "preset": "veryfast"})
        self.stream.width, self.stream.height, self.stream.pix_fmt = cameras * size, size, "yuv420p"
        self.stream.time_base = Fraction(1, fps)
        self.fps = fps

    def add(self, images):
        """One step: the cameras' current images (any size, HxWx3 uint8)."""
        frame = tile(images, self.size)
        if frame.shape[1] != self.stream.width:
            raise ValueError(f"{self.stem}: {len(images)} camera images, the video was opened for {self.stream.width // self.size} camera(s)")
        vf = av.VideoFrame.from_ndarray(np.ascontiguousarray(frame), format="rgb24")
        vf.pts, vf.time_base = self.frames, Fraction(1, self.fps)
        for p in self.stream.encode(vf):
            self.container.mux(p)
        self.frames += 1

    def close(self, success):
        """Flushes the encoder; returns the final path (`<stem>_success.mp4` or `<stem>_failure.mp4`)."""
        for p in self.stream.encode():
            self.container.mux(p)
        self.container.close()
        path = os.path.join(self.folder, f"{self.stem}_{'success' if success else 'failure'}.mp4")
        os.replace(self.tmp, path)
        return path

    def abort(self):
        """Drops the unfinished file (an episode that raised)."""
        try:
            self.container.close()
        finally:
            if os.path.exists(self.tmp):
                os.remove(self.tmp)


def stale(folder, prefix):
    """Finished or unfinished videos in `folder` whose stem starts with `prefix` (to clear before re-recording)."""
    if not os.path.isdir(folder):
        return []
    return [os.path.join(folder, f) for f in os.listdir(folder) if f.lstrip(".").startswith(prefix) and ".mp4" in f]
