"""The chunk-execution schedules of `metaworld eval --mode sync|naive|rtc` (lafm_sim/chunking.py) with a fake
policy: which chunk index each executed action comes from, when requests are made, what they carry.
Run: sim/.venv/bin/python -m pytest sim/tests -k chunking (no simulator, no server; a second)."""

import numpy as np
import pytest

from lafm_sim.chunking import check_schedule, pooled, run_chunks, smoothness

H = 10


class FakePolicy:
    """Chunk r's action i is [r, i, 0, 0]; records the step each request is made at and its extra keys."""

    def __init__(self):
        self.requests = []

    def infer(self, steps):
        def infer(extra):
            self.requests.append((len(steps), dict(extra)))
            r = len(self.requests) - 1
            return np.array([[r, i, 0.0, 0.0] for i in range(H)])
        return infer


def run(mode, execute, latency, episode_steps):
    policy, steps = FakePolicy(), []

    def act(a):
        steps.append(tuple(int(x) for x in a[:2]))
        return len(steps) >= episode_steps

    actions, switch = run_chunks(policy.infer(steps), act, execute, latency, mode)
    assert [tuple(int(x) for x in a[:2]) for a in actions] == steps
    return steps, switch, policy.requests


def test_sync_executes_the_first_s_actions_of_each_chunk():
    steps, switch, requests = run("sync", 4, 0, 10)
    assert steps == [(0, 0), (0, 1), (0, 2), (0, 3), (1, 0), (1, 1), (1, 2), (1, 3), (2, 0), (2, 1)]
    assert [s for s, _ in requests] == [0, 4, 8] and all(extra == {} for _, extra in requests)
    assert switch == [True, False, False, False] * 2 + [True, False]


def test_naive_runs_d_old_actions_while_the_new_chunk_is_inferred():
    steps, switch, requests = run("naive", 5, 2, 16)
    assert steps[:5] == [(0, i) for i in range(5)]  # the first cycle waits, as sync
    assert steps[5:10] == [(0, 5), (0, 6), (1, 2), (1, 3), (1, 4)]  # old 5..6 during inference, new 2..4
    assert steps[10:15] == [(1, 5), (1, 6), (2, 2), (2, 3), (2, 4)]
    assert [s for s, _ in requests] == [0, 5, 10, 15]  # every S steps, from the current observation
    assert all(extra == {} for _, extra in requests)
    assert [i for i, f in enumerate(switch) if f] == [0, 7, 12]  # the first action taken from each new chunk


def test_rtc_has_naive_timing_and_sends_executed_and_delay():
    naive, naive_switch, _ = run("naive", 6, 3, 20)
    steps, switch, requests = run("rtc", 6, 3, 20)
    assert steps == naive and switch == naive_switch
    assert requests[0] == (0, {})  # an episode's first chunk has none before it
    assert all(extra == {"rtc_executed": 6, "rtc_delay": 3} for _, extra in requests[1:])


def test_latency_equal_to_execute_runs_only_old_actions():
    steps, _, _ = run("naive", 3, 3, 9)
    assert steps == [(0, 0), (0, 1), (0, 2), (0, 3), (0, 4), (0, 5), (1, 3), (1, 4), (1, 5)]


def test_the_episode_ends_mid_chunk():
    steps, _, requests = run("rtc", 4, 1, 6)
    assert len(steps) == 6 and len(requests) == 2


@pytest.mark.parametrize("execute,latency,ok", [(4, 2, True), (8, 2, True), (9, 2, False), (2, 3, False), (5, 5, True), (6, 5, False)])
def test_naive_and_rtc_need_d_le_s_le_h_minus_d(execute, latency, ok):
    for mode in ("naive", "rtc"):
        err = check_schedule(H, execute, latency, mode)
        assert (err is None) == ok, err
        if not ok:
            assert "D <= S <= H - D" in err
    assert check_schedule(H, execute, latency, "sync") is None  # sync waits for every chunk: any D


def test_schedule_errors_name_the_problem():
    assert "1..10" in check_schedule(H, 11, 0, "sync")
    assert "--latency" in check_schedule(H, 4, -1, "naive")


def test_smoothness_splits_switch_and_within_chunk_steps():
    actions = np.array([[0, 0, 0, 0], [0.1, 0, 0, 0], [0.2, 0, 0, 0], [1.0, 0, 0, 0], [0.9, 0, 0, 0], [3.0, 0, 0, 0]])
    switch = [True, False, False, True, False, True]
    s = smoothness(actions, switch)
    assert s["switch_steps"] == 2 and s["within_steps"] == 3
    assert s["switch_delta"] == pytest.approx((0.8 + 0.1) / 2)  # 0.2 -> 1.0, then 0.9 -> 3.0 executed as 1.0
    assert s["within_delta"] == pytest.approx((0.1 + 0.1 + 0.1) / 3)
    both = pooled([s, smoothness(actions[:2], switch[:2])])
    assert both["within_steps"] == 4 and both["within_delta"] == pytest.approx(0.1)
