"""How `metaworld eval` executes action chunks (`--mode`, `--execute S`, `--latency D`), with inference
latency simulated in control steps, so every schedule is deterministic:

- sync: each cycle requests a chunk and executes its first S actions; the simulator waits while the
  policy infers (the upper bound).
- naive: each cycle (every S steps) requests a chunk from the current observation; while it is
  inferred the robot executes D more actions of the old chunk (its indices S .. S+D-1), then the new
  chunk's indices D .. S-1. The first cycle of an episode has no old chunk: it runs as sync.
- rtc: naive's timing; each request but an episode's first also says what the server needs to guide
  the new chunk with the one before (real-time chunking): `rtc_executed` = S (actions run since that
  chunk's observation), `rtc_delay` = D (its actions that run before the new chunk starts).
"""

import numpy as np

MODES = ("sync", "naive", "rtc")


def check_schedule(horizon, execute, latency, mode):
    """The error of a schedule that cannot run, else None: S in 1..H; naive and rtc need D <= S <= H - D
    (the old chunk must hold the D actions that cover the delay)."""
    if mode not in MODES:
        return f"--mode {mode}: use one of {', '.join(MODES)}"
    if not 1 <= execute <= horizon:
        return f"--execute {execute} must be in 1..{horizon} (the server's action horizon)"
    if latency < 0:
        return f"--latency {latency} must be >= 0"
    if mode != "sync" and not latency <= execute <= horizon - latency:
        return (f"--mode {mode} needs D <= S <= H - D: --latency {latency}, --execute {execute}, horizon {horizon} "
                f"(the old chunk runs its actions S .. S+D-1 while the new one is inferred)")
    return None


def run_chunks(infer, act, execute, latency=0, mode="sync"):
    """Runs one episode. `infer(extra)` requests a chunk [H, A] from the current observation, `extra` the
    request's additional keys; `act(action)` executes one action and returns True once the episode is
    over. Returns (the executed actions, per executed action whether it is the first one taken from a new
    chunk)."""
    actions, switch, old = [], [], None
    while True:
        extra = {"rtc_executed": execute, "rtc_delay": latency} if mode == "rtc" and old is not None else {}
        new = np.asarray(infer(extra))
        if mode == "sync" or old is None:
            plan = [(a, i == 0) for i, a in enumerate(new[:execute])]
        else:
            plan = [(a, False) for a in old[execute:execute + latency]] + [(a, i == 0) for i, a in enumerate(new[latency:execute])]
        old = new
        for a, first in plan:
            actions.append(a)
            switch.append(first)
            if act(a):
                return actions, switch


def smoothness(actions, switch):
    """Mean ||a_t - a_(t-1)|| of the executed (clipped) actions over the steps that switch to a new chunk
    and over the steps within a chunk (the episode's first action has no predecessor)."""
    a = np.clip(np.asarray(actions, dtype=np.float64).reshape(len(actions), -1), -1.0, 1.0)
    d = np.linalg.norm(np.diff(a, axis=0), axis=1)
    sw = np.asarray(switch[1:], dtype=bool)

    def mean(x):
        return round(float(x.mean()), 5) if len(x) else None

    return {"switch_delta": mean(d[sw]), "within_delta": mean(d[~sw]), "switch_steps": int(sw.sum()), "within_steps": int((~sw).sum())}


def pooled(records):
    """smoothness() of many episodes pooled over their steps."""
    out = {}
    for kind in ("switch", "within"):
        n = sum(r[f"{kind}_steps"] for r in records)
        total = sum(r[f"{kind}_delta"] * r[f"{kind}_steps"] for r in records if r[f"{kind}_steps"])
        out[f"{kind}_delta"], out[f"{kind}_steps"] = (round(total / n, 5) if n else None), n
    return out
