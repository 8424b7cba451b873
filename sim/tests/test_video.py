"""Rollout videos (lafm_sim.video): decoded back with PyAV, the cameras side by side at 128 px, the
outcome in the file name, an aborted episode leaves nothing. Run: sim/.venv/bin/python -m pytest sim/tests."""

import av
import numpy as np
import pytest

from lafm_sim.video import EpisodeVideo, slug, stale


def frames(n, size, shift):
    y, x = np.mgrid[0:size, 0:size]
    return [np.stack([(x * 2 + 9 * t + shift) % 256, (y * 2) % 256, np.full_like(x, 40 * shift % 256)], -1).astype(np.uint8) for t in range(n)]


def decode(path):
    with av.open(str(path)) as c:
        rate = c.streams.video[0].average_rate
        return [f.to_ndarray(format="rgb24") for f in c.decode(video=0)], rate


def test_cameras_side_by_side_named_by_outcome(tmp_path):
    agent, wrist = frames(30, 256, 0), frames(30, 64, 3)
    v = EpisodeVideo(tmp_path, f"libero_10_t03_{slug('Put the Black Bowl on the plate!')}_trial00", 20, 2)
    for a, w in zip(agent, wrist):
        v.add([a, w])
    path = v.close(success=False)
    assert path == str(tmp_path / "libero_10_t03_put-the-black-bowl-on-the-plate_trial00_failure.mp4")
    out, rate = decode(path)
    assert len(out) == 30 and out[0].shape == (128, 256, 3) and rate == 20
    # Left half is the agent view downscaled, right half the wrist view upscaled (lossy codec: compare loosely).
    left = agent[10][::2, ::2].astype(float)
    assert np.abs(out[10][:, :128].astype(float) - left).mean() < 12
    assert np.abs(out[10][:, 128:].astype(float) - out[10][:, :128].astype(float)).mean() > 20
    assert stale(tmp_path, "libero_10_t03_") == [path] and stale(tmp_path, "libero_10_t04_") == []


def test_wrong_camera_count_and_abort(tmp_path):
    v = EpisodeVideo(tmp_path, "reach-v3_ep00", 80, 1)
    with pytest.raises(ValueError, match="opened for 1 camera"):
        v.add(frames(1, 128, 0) * 2)
    v.abort()
    assert list(tmp_path.iterdir()) == []
