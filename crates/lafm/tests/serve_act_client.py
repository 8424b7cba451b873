"""Drives `lafm serve` of an ACT checkpoint with the real openpi-client (PyPI) for tests/serve.rs.

usage: serve_act_client.py URL ENSEMBLE_URL; URL serves chunks, ENSEMBLE_URL the same checkpoint with
temporal ensembling. Prints one JSON line of what it got; exits non-zero on a failed check.
"""

import json
import sys

import numpy as np
import websockets.sync.client
from openpi_client import msgpack_numpy
from openpi_client.websocket_client_policy import WebsocketClientPolicy

url, ens_url = sys.argv[1], sys.argv[2]


def check(cond, what):
    if not cond:
        print(f"FAILED: {what}", file=sys.stderr)
        sys.exit(1)


client = WebsocketClientPolicy(host=url)
meta = client.get_server_metadata()
rng = np.random.default_rng(0)
obs = {k: rng.integers(0, 256, (64, 64, 3), dtype=np.uint8) for k in meta["image_keys"]}
obs[meta["state_key"]] = rng.normal(size=meta["state_dim"])
obs[meta["prompt_key"]] = "ACT ignores the prompt"
chunk = client.infer(obs)["actions"]
check(chunk.shape == (meta["action_horizon"], meta["action_dim"]), f"a chunk [H, A], got {chunk.shape}")
check(np.array_equal(client.infer(obs)["actions"], chunk), "ACT's chunk (z = 0) is deterministic")

# Temporal ensembling: one action per request, over an episode bracketed by control messages.
packer = msgpack_numpy.Packer()
with websockets.sync.client.connect(ens_url, compression=None, max_size=None) as ws:
    ens_meta = msgpack_numpy.unpackb(ws.recv())

    def send(msg):
        ws.send(packer.pack(msg))
        return msgpack_numpy.unpackb(ws.recv())

    check(send({"__ctrl__": "episode_start", "__episode_id__": 0}) == {"__ack__": "episode_start"}, "episode_start acknowledged")
    first = [send(obs)["actions"] for _ in range(3)]
    check(send({"__ctrl__": "episode_end", "__success__": False}) == {"__ack__": "episode_end"}, "episode_end acknowledged")
    after_reset = send(obs)["actions"]

print(json.dumps({
    "metadata": meta,
    "ensemble_metadata": ens_meta,
    "chunk": chunk.tolist(),
    "ensembled": [a.tolist() for a in first],
    "after_reset": after_reset.tolist(),
}))
