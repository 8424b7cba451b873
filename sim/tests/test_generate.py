"""`metaworld generate` writes 2 real MetaWorld expert episodes as LeRobot v3.0, read back here with
pyarrow and PyAV and by `lafm dataset validate` ($LAFM_BIN, else target/release/lafm or target/debug/lafm).
Run: sim/.venv/bin/python -m pytest sim/tests (about a minute)."""

import json
import os
import subprocess
import sys

import av
import numpy as np
import pyarrow.parquet as pq

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def lafm_bin():
    """$LAFM_BIN, else the workspace's target/release/lafm or target/debug/lafm; none is a failure, not a skip."""
    if os.environ.get("LAFM_BIN"):
        return os.environ["LAFM_BIN"]
    for build in ("release", "debug"):
        path = os.path.join(ROOT, "target", build, "lafm")
        if os.access(path, os.X_OK):
            return path
    raise AssertionError("no lafm binary to validate the dataset with: set LAFM_BIN or build it (cargo build --release)")


def test_generate_two_episodes(tmp_path):
    out = tmp_path / "mw"
    cmd = [sys.executable, "-m", "lafm_sim.metaworld_cli", "generate", "--tasks", "reach-v3", "--episodes", "2",
           "--cameras", "corner2,gripperPOV", "--size", "64", "--out", str(out)]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "kept 2 successful episodes, dropped 0" in r.stdout, r.stdout[-2000:]
    info = json.loads((out / "meta/info.json").read_text())
    assert info["codebase_version"] == "v3.0" and info["total_episodes"] == 2 and info["fps"] == 80
    assert info["features"]["observation.state"]["shape"] == [39] and info["features"]["action"]["shape"] == [4]
    data = pq.read_table(out / "data/chunk-000/file-000.parquet").to_pydict()
    n = info["total_frames"]
    assert len(data["index"]) == n and data["index"] == list(range(n))
    assert sorted(set(data["episode_index"])) == [0, 1]
    actions = np.array(data["action"])
    assert actions.shape == (n, 4) and np.abs(actions).max() <= 1.0 and np.abs(actions).max() > 0
    eps = pq.read_table(out / "meta/episodes/chunk-000/file-000.parquet").to_pydict()
    assert eps["dataset_to_index"][-1] == n and eps["dataset_from_index"][1] == eps["dataset_to_index"][0]
    assert eps["tasks"][0] == ["reach the red goal position with the gripper"]
    tasks = pq.read_table(out / "meta/tasks.parquet").to_pydict()
    assert tasks["__index_level_0__"] == ["reach the red goal position with the gripper"] and tasks["task_index"] == [0]
    for cam in ("corner2", "gripperPOV"):
        key = f"observation.images.{cam}"
        with av.open(str(out / f"videos/{key}/chunk-000/file-000.mp4")) as c:
            frames = [f.to_ndarray(format="rgb24") for f in c.decode(video=0)]
        assert len(frames) == n and frames[0].shape == (64, 64, 3)
        assert frames[0].std() > 5, f"{cam}: blank frames"
        assert eps[f"videos/{key}/to_timestamp"][-1] == n / 80
    stats = json.loads((out / "meta/stats.json").read_text())
    assert np.allclose(stats["action"]["mean"], actions.mean(0), atol=1e-5)
    v = subprocess.run([lafm_bin(), "dataset", "validate", str(out)], capture_output=True, text=True)
    assert v.returncode == 0, v.stdout + v.stderr


def test_refuses_to_overwrite(tmp_path):
    r = subprocess.run([sys.executable, "-m", "lafm_sim.metaworld_cli", "generate", "--tasks", "reach-v3", "--episodes", "1", "--out", str(tmp_path)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode != 0 and "exists" in r.stderr


def test_unknown_task_is_named(tmp_path):
    r = subprocess.run([sys.executable, "-m", "lafm_sim.metaworld_cli", "generate", "--tasks", "reach-v3,fly-v3", "--episodes", "1", "--out", str(tmp_path / "x")],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode != 0 and "fly-v3" in r.stderr
