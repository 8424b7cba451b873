"""Drives `lafm serve` with the real openpi-client (PyPI) for tests/serve.rs.

usage: serve_client.py URL KEYED_URL API_KEY MAX_BYTES; prints one JSON line of findings, exits non-zero on a failed check.
"""

import json
import sys
import threading
import urllib.request

import numpy as np
import websockets.sync.client
from openpi_client import msgpack_numpy
from openpi_client.websocket_client_policy import WebsocketClientPolicy

url, keyed_url, api_key, max_bytes = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
found = {}


def check(cond, what):
    if not cond:
        print(f"FAILED: {what}", file=sys.stderr)
        sys.exit(1)


def observation(meta, rng, h=32, w=32, prompt=None):
    obs = {k: rng.integers(0, 256, (h, w, 3), dtype=np.uint8) for k in meta["image_keys"]}
    obs[meta["state_key"]] = rng.normal(size=meta["state_dim"])  # float64, as LIBERO clients send
    obs[meta["prompt_key"]] = prompt or meta["tasks"][0]
    return obs


def raw_error(payload, binary=True):
    """Sends one frame on a plain connection; returns (error text, close code)."""
    with websockets.sync.client.connect(url, compression=None, max_size=None) as ws:
        msgpack_numpy.unpackb(ws.recv())
        ws.send(payload if binary else payload.decode())
        text = ws.recv()
        check(isinstance(text, str), f"error reply is a text frame, got {type(text)}")
        try:
            ws.recv()
            check(False, "connection closed after the error")
        except websockets.exceptions.ConnectionClosed as e:
            return text, e.rcvd.code if e.rcvd else None


def control_messages():
    """Current openpi clients (examples/libero/main.py: episode_start / episode_end) send these between
    observations; openpi's server acknowledges each and the connection carries on."""
    with websockets.sync.client.connect(url, compression=None, max_size=None) as ws:
        meta = msgpack_numpy.unpackb(ws.recv())
        packer = msgpack_numpy.Packer()
        for msg, ack in [({"__ctrl__": "episode_start", "__experiment__": "libero_spatial", "__task__": "t", "__episode_id__": 0}, "episode_start"),
                         ({"__ctrl__": "episode_end", "__success__": False}, "episode_end"), ({"__ctrl__": "something_new"}, "ignored")]:
            ws.send(packer.pack(msg))
            reply = msgpack_numpy.unpackb(ws.recv())
            check(reply == {"__ack__": ack}, f"{msg['__ctrl__']} acknowledged with {ack}, got {reply}")
        ws.send(packer.pack(observation(meta, np.random.default_rng(1))))
        reply = msgpack_numpy.unpackb(ws.recv())
        check(reply["actions"].shape == (meta["action_horizon"], meta["action_dim"]), "an observation after the control messages")
    return True


host = url.removeprefix("ws://")
with urllib.request.urlopen(f"http://{host}/healthz") as r:
    check(r.status == 200, "GET /healthz is 200")

client = WebsocketClientPolicy(host=url)
meta = client.get_server_metadata()
H, A = meta["action_horizon"], meta["action_dim"]
found["metadata"] = meta
rng = np.random.default_rng(0)
timings = []
for i, (h, w) in enumerate([(32, 32), (96, 64), (17, 200)]):
    r = client.infer(observation(meta, rng, h, w))
    a = r["actions"]
    check(isinstance(a, np.ndarray) and a.shape == (H, A) and a.dtype == np.float32, f"actions [H, A] float32, got {getattr(a, 'shape', a)}")
    check(np.isfinite(a).all(), "finite actions")
    check("infer_ms" in r["server_timing"], "server_timing.infer_ms")
    check(("prev_total_ms" in r["server_timing"]) == (i > 0), "prev_total_ms from the second request on")
    timings.append(r["server_timing"]["infer_ms"])
r = client.infer(observation(meta, rng, prompt="a prompt the policy never saw"))
check(r["actions"].shape == (H, A), "unseen prompt is embedded and answered")
found["requests"] = len(timings) + 1

obs = observation(meta, rng)
del obs[meta["prompt_key"]]
try:
    client.infer(obs)
    check(False, "missing prompt is an error")
except RuntimeError as e:
    found["missing_key"] = str(e)

bad = observation(meta, rng)
k = meta["image_keys"][0]
found["wrong_image_shape"] = raw_error(msgpack_numpy.packb(bad | {k: np.zeros((32, 32), np.uint8)}))
found["wrong_image_dtype"] = raw_error(msgpack_numpy.packb(bad | {k: np.zeros((32, 32, 3), np.float32)}))
found["wrong_state_shape"] = raw_error(msgpack_numpy.packb(bad | {meta["state_key"]: np.zeros(meta["state_dim"] - 1)}))
found["not_msgpack"] = raw_error(b"\x85\xa3abc")  # a 5-entry map cut short
found["not_a_map"] = raw_error(msgpack_numpy.packb([1, 2, 3]))
found["text_frame"] = raw_error(b"hello", binary=False)
found["oversized"] = raw_error(msgpack_numpy.packb(bad | {"padding": np.zeros(max_bytes + 1024, np.uint8)}))

# The server still serves, and 16 clients at once each get their own answers.
errors, answers = [], []


def worker(i):
    try:
        c = WebsocketClientPolicy(host=url)
        g = np.random.default_rng(100 + i)
        for _ in range(3):
            a = c.infer(observation(meta, g))["actions"]
            assert a.shape == (H, A) and np.isfinite(a).all()
        answers.append(i)
    except Exception as e:  # noqa: BLE001
        errors.append(f"client {i}: {e!r}")


threads = [threading.Thread(target=worker, args=(i,)) for i in range(16)]
for t in threads:
    t.start()
for t in threads:
    t.join(120)
check(not errors, f"concurrent clients: {errors}")
check(len(answers) == 16, f"16 concurrent clients answered, got {len(answers)}")
found["concurrent_clients"] = len(answers)
check(WebsocketClientPolicy(host=url).infer(observation(meta, rng))["actions"].shape == (H, A), "a new client after all the errors")

try:
    WebsocketClientPolicy(host=keyed_url)
    check(False, "connection without the API key is refused")
except Exception as e:  # noqa: BLE001
    found["no_api_key"] = repr(e)
keyed = WebsocketClientPolicy(host=keyed_url, api_key=api_key)
check(keyed.infer(observation(meta, rng))["actions"].shape == (H, A), "with the API key")
found["control_messages"] = control_messages()
print(json.dumps(found))
