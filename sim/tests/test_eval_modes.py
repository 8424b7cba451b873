"""`metaworld eval` against a fake openpi server (websockets + openpi-client's msgpack_numpy, in a thread):
the request keys it sends (--code, --mode rtc), openpi's episode_start control message, the new result
fields (--strategies, smoothness), the schedule check, and resuming a .partial of an earlier version.
Run: sim/.venv/bin/python -m pytest sim/tests -k eval_modes (about a minute: MetaWorld MT10 is built 4 times)."""

import json
import socket
import subprocess
import sys
import threading

import numpy as np
import pytest
from openpi_client import msgpack_numpy
from websockets.sync.server import serve

from lafm_sim import multimodal as mm

H = 10
META = {"image_keys": ["observation.images.corner2"], "state_key": "observation.state", "prompt_key": "task", "action_horizon": H}


@pytest.fixture
def server():
    """A fake `lafm serve`: every chunk moves the hand +x; logs control messages and the optional keys."""
    log = []

    def handler(ws):
        packer = msgpack_numpy.Packer()
        ws.send(packer.pack(META))
        for msg in ws:
            req = msgpack_numpy.unpackb(msg)
            if "__ctrl__" in req:
                log.append(("ctrl", req["__ctrl__"]))
                ws.send(packer.pack({"__ack__": req["__ctrl__"]}))
                continue
            assert req["observation.images.corner2"].shape == (32, 32, 3) and req["observation.state"].shape == (39,)
            extra = {k: req[k] for k in ("latent_code", "rtc_executed", "rtc_delay") if k in req}
            log.append(("request", extra))
            reply = {"actions": np.tile(np.array([0.5, 0.0, 0.0, 0.0], np.float32), (H, 1)), "latent_code": 1}
            if "rtc_executed" in req:
                reply["rtc"] = {"executed": req["rtc_executed"], "delay": req["rtc_delay"]}
            ws.send(packer.pack(reply))

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    srv = serve(handler, "127.0.0.1", port, compression=None, max_size=None)
    threading.Thread(target=srv.serve_forever, daemon=True).start()
    yield f"ws://127.0.0.1:{port}", log
    srv.shutdown()


def evaluate(url, out, *flags):
    cmd = [sys.executable, "-m", "lafm_sim.metaworld_cli", "eval", "--server", url, "--tasks", "reach-v3", "--size", "32", "--out", str(out), *flags]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=600)


def test_rtc_code_and_strategies(server, tmp_path):
    url, log = server
    calib = tmp_path / "calib.json"
    calib.write_text(json.dumps({"params": mm.PARAMS, "tasks": {"reach-v3": {"calibration": {"threshold": 0.02}}}}))
    out = tmp_path / "r.json"
    r = evaluate(url, out, "--episodes", "2", "--max-steps", "20", "--execute", "6", "--latency", "2", "--mode", "rtc", "--code", "1",
                 "--strategies", "--strategy-calibration", str(calib), "--trace", "1", "--reference-cache", str(tmp_path / "refs"))
    assert r.returncode == 0, r.stderr[-3000:]
    # per episode: episode_start, then a request every 6 steps (0, 6, 12, 18); all but the first guided
    first = [("request", {"latent_code": 1})]
    rest = [("request", {"latent_code": 1, "rtc_executed": 6, "rtc_delay": 2})] * 3
    assert log == ([("ctrl", "episode_start")] + first + rest) * 2
    res = json.loads(out.read_text())
    assert (res["mode"], res["latency"], res["execute"], res["latent_code"], res["strategies"]) == ("rtc", 2, 6, 1, True)
    task = res["tasks"]["reach-v3"]
    for key in ("success_rate", "mean_length", "min_rand_vec_distance_to_demos", "episodes", "smoothness", "strategies"):
        assert key in task
    labels = {mm.label("reach-v3", c) for c in mm.combos("reach-v3")}
    for e in task["episodes"]:
        assert {"success", "length", "variation", "reset_seed", "rand_vec"} <= set(e)
        assert e["length"] == 20 and e["requests"] == 4 and e["latent_codes"] == {"1": 4} and e["rtc_guided"] == 3
        assert e["strategy"] in labels and e["follows_no_strategy"] and e["strategy_switches"] >= 0  # +x only: no strategy
        s = e["smoothness"]
        assert s["switch_steps"] == 2 and s["within_steps"] == 17  # new chunks start at steps 8 and 14; 18, 19 are old
    first, second = task["episodes"]
    assert "trace" not in second and first["trace"]["actions"] == [[0.5, 0.0, 0.0, 0.0]] * 20
    assert [i for i, x in enumerate(first["trace"]["switch"]) if x] == [0, 8, 14]
    assert task["strategies"]["histogram"] == {"none": 2} and task["strategies"]["threshold"] == 0.02
    assert len(list((tmp_path / "refs" / "reach-v3").iterdir())) == 2 * len(mm.combos("reach-v3"))  # kept for the next evaluation


def test_schedule_error(server, tmp_path):
    url, _ = server
    r = evaluate(url, tmp_path / "r.json", "--episodes", "1", "--mode", "naive", "--latency", "2")
    assert r.returncode != 0 and "D <= S <= H - D" in r.stderr
    r = evaluate(url, tmp_path / "r.json", "--episodes", "1", "--trace", "2")
    assert r.returncode != 0 and "--trace 2 must be in 0..--episodes (1)" in r.stderr


def test_resume_of_an_earlier_version_and_refusal_of_other_settings(server, tmp_path):
    url, _ = server
    out = tmp_path / "r.json"
    old = {"tasks": ["reach-v3"], "benchmark": "mt10", "benchmark_seed": 1000, "episodes_per_task": 1, "execute": H, "max_steps": 12,
           "disjoint_from": None}
    done = {"success_rate": 0.0, "mean_length": 12.0, "min_rand_vec_distance_to_demos": None, "episodes": []}
    partial = tmp_path / "r.json.partial"
    partial.write_text(json.dumps({"settings": old | {"mode": "naive"}, "tasks": {"reach-v3": done}}))
    r = evaluate(url, out, "--episodes", "1", "--max-steps", "12")
    assert r.returncode != 0 and "other settings" in r.stderr
    partial.write_text(json.dumps({"settings": old, "tasks": {"reach-v3": done}}))  # no new settings: the defaults
    r = evaluate(url, out, "--episodes", "1", "--max-steps", "12")
    assert r.returncode == 0 and "resuming" in r.stdout, r.stderr[-2000:]
    assert json.loads(out.read_text())["tasks"]["reach-v3"] == done
