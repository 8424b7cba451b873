"""The multimodal experts (lafm_sim/multimodal.py): `metaworld generate --style multimodal` on an MT10 task, a
wall task and a two-decision task, checked with pyarrow and `lafm dataset validate` ($LAFM_BIN, else a
workspace build); the reference paths and the nearest-strategy assignment of `metaworld eval --strategies`.
Run: sim/.venv/bin/python -m pytest sim/tests -k multimodal (about 2 minutes, most of it building MT50)."""

import json
import os
import subprocess
import sys

import numpy as np
import pyarrow.parquet as pq

from lafm_sim import multimodal as mm
from test_generate import lafm_bin

os.environ.setdefault("MUJOCO_GL", "egl")


def test_generate_multimodal(tmp_path):
    out = tmp_path / "mm"
    cmd = [sys.executable, "-m", "lafm_sim.metaworld_cli", "generate", "--style", "multimodal", "--tasks", "reach-v3,reach-wall-v3,pick-place-v3",
           "--episodes", "3", "--cameras", "corner2", "--size", "32", "--out", str(out)]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "kept 9 successful episodes, dropped 0" in r.stdout, r.stdout[-2000:]
    info = json.loads((out / "meta/info.json").read_text())
    assert info["features"]["style"] == {"dtype": "int64", "shape": [1], "names": None}
    table = pq.read_table(out / "data/chunk-000/file-000.parquet")
    field = table.schema.field("style")
    assert str(field.type) == "int64" and not field.nullable  # as `lafm lam label` writes latent_action
    data = table.to_pydict()
    actions = np.array(data["action"])
    assert np.abs(actions).max() <= 1.0
    meta = json.loads((out / "meta/metaworld.json").read_text())
    style = meta["style"]
    assert style["params"] == json.loads(json.dumps(mm.PARAMS)) and style["column"] == "style"
    assert [d["strategies"] for d in style["tasks"]["reach-wall-v3"]["decisions"]] == [["over", "left", "right"]]
    assert [d["kind"] for d in style["tasks"]["pick-place-v3"]["decisions"]] == ["approach", "carry"]
    episode, column = np.array(data["episode_index"]), np.array(data["style"])
    seen = {}
    for e in meta["episodes"]:
        s, frames = e["style"], column[episode == e["episode_index"]]
        assert 0.6 <= s["speed"] <= 1.4 and s["label"] == mm.label(e["task"], s["strategies"])
        assert set(frames) <= set(range(3))
        # the strategy of the most recent decision: s1 until the second decision starts, then s2
        steps = s["decision_steps"] + [len(frames)]
        assert steps[0] == 0 and len(s["decision_steps"]) == len(s["strategies"])
        for k, strategy in enumerate(s["strategies"]):
            assert (frames[steps[k]:steps[k + 1]] == strategy).all(), (e["task"], k)
        seen.setdefault(e["task"], set()).add(s["strategies"][0])
    assert seen["reach-v3"] == seen["reach-wall-v3"] == {0, 1, 2}  # stratified draws: every strategy in 3 episodes
    assert style["per_task"]["reach-v3"]["all"]["kept_fraction"] == 1.0
    v = subprocess.run([lafm_bin(), "dataset", "validate", str(out)], capture_output=True, text=True)
    assert v.returncode == 0, v.stdout + v.stderr


def test_deterministic_style_has_no_style_column(tmp_path):
    out = tmp_path / "det"
    cmd = [sys.executable, "-m", "lafm_sim.metaworld_cli", "generate", "--tasks", "reach-v3", "--episodes", "1", "--cameras", "corner2",
           "--size", "32", "--out", str(out)]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-3000:]
    assert "style" not in json.loads((out / "meta/info.json").read_text())["features"]
    assert "style" not in json.loads((out / "meta/metaworld.json").read_text())


def test_reference_paths_differ_and_assignment_recovers_the_strategy():
    import metaworld

    for task in ("reach-wall-v3", "pick-place-v3"):
        sim = mm.Env(metaworld.MT1(task, seed=0), task)
        for variation, seed in ((0, 11), (1, 12)):
            refs = {mm.label(task, c): mm.reference(sim, task, variation, seed, c) for c in mm.combos(task)}
            assert all(ok for _, ok, _ in refs.values()), task
            paths = {k: h for k, (h, _, _) in refs.items()}
            between = min(mm.path_distance(paths[a], paths[b]) for a in paths for b in paths if a < b)
            for k, c in enumerate(mm.combos(task)):
                noisy = mm.expert_episode(sim, task, variation, seed, c, speed=0.7 + 0.1 * k, noise_seed=100 + k)
                assert noisy["success"]
                own = mm.path_distance(noisy["hands"], paths[mm.label(task, c)])
                assert own < between, (task, c, own, between)  # strategies differ by more than the noise
                a = mm.assign(noisy["hands"], paths, threshold=between / 2)
                assert a["strategy"] == mm.label(task, c) and not a["follows_no_strategy"] and a["switches"] == 0
        sim.env.close()


def test_cached_reference_is_the_reference_and_keyed_by_start_state(tmp_path):
    import metaworld

    task = "pick-place-v3"
    sim = mm.Env(metaworld.MT1(task, seed=0), task)
    c = mm.combos(task)[4]
    fresh = np.asarray(mm.reference(sim, task, 0, 11, c)[0])
    first = mm.cached_reference(str(tmp_path), sim, task, 0, 11, c)  # computed and stored
    stored = list((tmp_path / task).iterdir())
    assert len(stored) == 1 and np.array_equal(first, fresh)
    np.save(stored[0], fresh + 1.0)  # a hit reads the file instead of simulating
    assert np.array_equal(mm.cached_reference(str(tmp_path), sim, task, 0, 11, c), fresh + 1.0)
    for other in ((1, 11, c), (0, 12, c), (0, 11, mm.combos(task)[5])):  # another variation, reset seed, strategies
        assert np.array_equal(mm.cached_reference(str(tmp_path), sim, task, *other), np.asarray(mm.reference(sim, task, *other)[0]))
    assert len(list((tmp_path / task).iterdir())) == 4
    assert np.array_equal(mm.cached_reference(None, sim, task, 0, 11, c), fresh)  # no cache: computed
    stored[0].write_bytes(b"damaged")  # an unreadable entry is recomputed and replaced
    assert np.array_equal(mm.cached_reference(str(tmp_path), sim, task, 0, 11, c), fresh)
    assert np.array_equal(np.load(stored[0]), fresh)
    sim.env.close()


def test_assign_counts_switches_but_not_references_that_coincide():
    t = np.linspace(0, 1, 101)[:, None]
    line = np.hstack([t, np.zeros_like(t), np.zeros_like(t)])
    bump = np.sin(np.pi * np.clip(2 * t - 1, 0, 1))  # zero in the first half, a 0.2 m detour in the second
    refs = {"a": line + 0.2 * np.hstack([np.zeros_like(t), np.sin(np.pi * t), np.zeros_like(t)]),
            "b": line - 0.2 * np.hstack([np.zeros_like(t), np.sin(np.pi * t), np.zeros_like(t)])}
    half = np.vstack([refs["a"][:50], refs["b"][50:]])  # starts along a, crosses over to b
    assert mm.assign(refs["a"], refs, 0.02)["switches"] == 0
    assert mm.assign(half, refs, 0.02)["switches"] == 1
    assert mm.assign(np.zeros((20, 3)), refs, 0.02)["follows_no_strategy"]
    # two decisions: c and d share the first half; following d is no switch even though c is nearer there
    two = {"c": line + 0.2 * np.hstack([np.zeros_like(t), bump, np.zeros_like(t)]), "d": line - 0.2 * np.hstack([np.zeros_like(t), bump, np.zeros_like(t)])}
    a = mm.assign(two["d"], two, 0.02)
    assert a["strategy"] == "d" and a["switches"] == 0


def test_mm_videos_writes_one_video_per_strategy_and_the_paths(tmp_path):
    import subprocess
    import sys

    r = subprocess.run([sys.executable, "-m", "lafm_sim.metaworld_cli", "mm-videos", "--tasks", "reach-wall-v3", "--out", str(tmp_path)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == ["reach-wall-v3_left_success.mp4", "reach-wall-v3_over_success.mp4", "reach-wall-v3_paths.png",
                     "reach-wall-v3_right_success.mp4"], names
