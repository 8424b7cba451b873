"""Drives `lafm serve --rtc` with the stock openpi-client (PyPI) for tests/serve.rs: real-time chunking
keys, steering by `latent_code`, bad keys answered with an error that keeps the connection, and a client
that drops its connection without a close handshake.

usage: serve_rtc_client.py URL; prints one JSON line of findings, exits non-zero on a failed check.
"""

import json
import socket
import sys

import numpy as np
from openpi_client.websocket_client_policy import WebsocketClientPolicy

url = sys.argv[1]
found = {}


def check(cond, what):
    if not cond:
        print(f"FAILED: {what}", file=sys.stderr)
        sys.exit(1)


client = WebsocketClientPolicy(host=url)
meta = client.get_server_metadata()
check(meta["rtc"] is not None and meta["rtc"]["jacobian"] is True, f"metadata names the RTC settings: {meta.get('rtc')}")
check(set(meta["optional_keys"]) == {"latent_code", "rtc_executed", "rtc_delay"}, f"optional keys: {meta['optional_keys']}")
H = meta["action_horizon"]
rng = np.random.default_rng(0)
obs = {k: rng.integers(0, 256, (32, 32, 3), dtype=np.uint8) for k in meta["image_keys"]}
obs[meta["state_key"]] = rng.normal(size=meta["state_dim"]).astype(np.float32)
obs[meta["prompt_key"]] = meta["tasks"][0]

first = client.infer(obs | {"rtc_executed": 5, "rtc_delay": 2})
check("rtc" not in first, "the first chunk of an episode is plain sampling")
plain = client.infer(obs)  # no keys: plain sampling, as a stock client gets
check("rtc" not in plain, "a request without RTC keys is not guided")
guided = client.infer(obs | {"rtc_executed": 5, "rtc_delay": 2})
check(guided.get("rtc") == {"executed": 5, "delay": 2}, f"guided reply: {guided.get('rtc')}")
found["plain_code"] = int(plain["latent_code"])
steered = client.infer(obs | {"latent_code": 3})
check(int(steered["latent_code"]) == 3, "latent_code fixes the code")

errors = {}
for name, extra in [("negative", {"rtc_executed": -1}), ("too_large", {"rtc_executed": H + 1}), ("wrong_type", {"rtc_delay": "2"}),
                    ("delay_past_end", {"rtc_executed": H - 1, "rtc_delay": 2}), ("code_range", {"latent_code": 99})]:
    try:
        client.infer(obs | extra)
        check(False, f"{name}: an error")
    except RuntimeError as e:
        errors[name] = str(e)
    after = client.infer(obs)  # the same connection carries on
    check(after["actions"].shape == (H, meta["action_dim"]), f"{name}: the connection survives")
found["errors"] = errors

# A client that goes away without a close handshake (openpi's LIBERO example does at exit).
host, port = url.removeprefix("ws://").split(":")
s = socket.create_connection((host, int(port)))
s.sendall(b"GET / HTTP/1.1\r\nHost: x\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
          b"Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n")
s.recv(4096)
s.close()
print(json.dumps(found))
