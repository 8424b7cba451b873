"""Multimodal scripted experts for MetaWorld (`metaworld generate --style multimodal`, `metaworld mm-check`,
`metaworld eval --strategies`): per episode a few valid strategies, so p(action | observation) has several modes.

A task's episode makes one or two *decisions*; each picks one of K = 3 strategies, a short list of
via-points the hand visits (`move(hand, via, p)`, the gripper as the expert commands it; while a grasped
object is carried, as the expert commanded it at the grasp) before MetaWorld's scripted expert takes
over again (`TASKS` says which, per task):
- approach (frame 0) and carry (once the object is grasped): a via-point 10 cm left of, right of or above
  the midpoint of the straight path from the hand to the expert's next target, then that target;
- wall (the 4 wall tasks): over the wall, around its left end or around its right end.
On top, a per-episode speed factor scales the xyz action and Ornstein-Uhlenbeck noise perturbs it, both in
free space only (near the object, the goal or a precise via-point the expert's own speed and little noise).
Everything that shapes an episode is in `PARAMS` and the per-episode draw (`draw`); `generate` records
both in the dataset's meta/metaworld.json."""

import hashlib
import json
import os
import zlib

import numpy as np

WALL = ["reach-wall-v3", "push-wall-v3", "pick-place-wall-v3", "button-press-wall-v3"]
OFFSET_NAMES = ("left", "right", "above")
WALL_NAMES = ("over", "left", "right")

PARAMS = {
    "offset": 0.10,          # via-point distance from the straight path's midpoint (m)
    "wall_clearance": 0.08,  # routes around a wall pass this far beyond its end (m)
    "via_p": 25.0,           # move() gain toward a via-point (as most MetaWorld experts; full speed until 4 cm)
    "via_tolerance": 0.03,   # a via-point counts as reached within this distance (m) ...
    "final_tolerance": 0.01,  # ... a precise one (where the expert's next test is tight) within this
    "speed": [0.6, 1.4],     # per-episode factor on the xyz action in free space (then clipped to [-1, 1]), uniform
    # narrower ranges where the slowest strategy at 0.6 needs more than 200 steps (mm-check's cap check)
    "speed_by_task": {"peg-insert-side-v3": [0.85, 1.4], "push-wall-v3": [0.7, 1.4], "pick-place-wall-v3": [0.7, 1.4]},
    "ou_theta": 0.15,        # OU mean reversion per step (correlation time ~ 1 / theta steps)
    "noise_free": 0.15,      # stationary std of the xyz noise in free space (action units)
    "noise_near": 0.01,      # ... within near[0] of the object or the goal, linear in between
    "near": [0.05, 0.15],    # m
    # reach/push/pick-place-wall's wall (body 'wall'); routes pass it from y = front to y = behind
    "wall": {"x": [-0.02, 0.22], "y": 0.75, "top": 0.12, "front": 0.64, "behind": 0.82},
    "button_wall": {"x": [0.0, 0.2], "y": 0.6, "top": 0.15},  # button-press-wall's wall
}


def _side(hand, target):
    """Unit vectors (left, right, above) around the straight path hand -> target: left is the path's xy
    direction turned 90 degrees counter-clockwise (the robot faces +y, so left is -x for a path along +y)."""
    d = (target - hand)[:2]
    n = np.linalg.norm(d)
    u = d / n if n > 0.03 else np.array([0.0, 1.0])  # a near-vertical path: as if it went along +y
    left = np.array([-u[1], u[0], 0.0])
    return {"left": left, "right": -left, "above": np.array([0.0, 0.0, 1.0])}


def _via(points, tolerance=None):
    """Via-points as (xyz, tolerance) pairs (default tolerance PARAMS['via_tolerance'])."""
    return [(np.asarray(p, dtype=np.float64), tolerance or PARAMS["via_tolerance"]) for p in points]


def offset_plan(target, tolerance=None):
    """A decision whose strategies go through a via-point beside the straight path from the hand to
    `target(expert, o)` and then to that target (within `tolerance`), where the expert takes over."""
    def plan(expert, o, name):
        hand, tgt = o["hand"], np.asarray(target(expert, o), dtype=np.float64)
        return _via([(hand + tgt) / 2 + PARAMS["offset"] * _side(hand, tgt)[name]]) + _via([tgt], tolerance)
    return plan


def _wall_x(name, wall):
    """x of the route around the wall's left or right end, PARAMS['wall_clearance'] beyond it."""
    return wall["x"][0] - PARAMS["wall_clearance"] if name == "left" else wall["x"][1] + PARAMS["wall_clearance"]


def _wall_routes(z_low, z_over, z_end=None):
    """The wall of reach/push/pick-place-wall (PARAMS['wall'], at y = 0.75) from in front of it (front:
    the open claws reach 5 cm beyond the hand) to behind it (behind), then to the goal's xy at z_end
    (default: the goal's height): over it at z_over, or around either end at z_low. Success usually ends
    the episode on the way to the goal; the experts' own wall-zone and re-grasp rules misfire on a puck
    that slipped a little in the grasp during a long carry, so they take over only if it does not. The
    arm cannot reach below z ~ 0.08 at y >= 0.82 beyond the wall's right end: z_low >= 0.07."""
    def plan(expert, o, name):
        hand, goal, w = o["hand"], o["goal"], PARAMS["wall"]
        end = (goal[0], goal[1], goal[2] if z_end is None else z_end)
        if name == "over":
            return _via([(hand[0], w["front"], z_over), (goal[0], w["behind"], z_over), end])
        x = _wall_x(name, w)
        return _via([(x, w["front"], z_low), (x, w["behind"], z_low), end])
    return plan


def _button_wall(expert, o, name):
    """button-press-wall (PARAMS['button_wall']: y = 0.6, x in [0, 0.2], z <= 0.15, between the hand and
    the button, whose front is 5-9 cm behind the wall): over the wall at z = 0.3 (the expert's own height)
    and down into the gap in front of the button, or around an end at the pressing height into the gap;
    both end in the gap in front of the button within PARAMS['final_tolerance'] (the expert's alignment
    test is 2 cm), where the expert presses. In the gap the hand is 3.5 cm in front of the button and at
    least 2.6 cm behind the wall (the claws reach 1.5 cm behind the hand and 4 cm below it)."""
    b = o["obj"] + np.array([0.0, 0.0, 0.04])  # where the expert presses
    gap = (b[0], max(b[1] - 0.035, PARAMS["button_wall"]["y"] + 0.026), b[2])
    if name == "over":
        return _via([(b[0], 0.5, 0.3), (gap[0], gap[1], 0.3)]) + _via([gap], PARAMS["final_tolerance"])
    x = _wall_x(name, PARAMS["button_wall"])
    return _via([(x, 0.5, b[2]), (x, gap[1], b[2])]) + _via([gap], PARAMS["final_tolerance"])


def _grasped(xy, z, pad=(-0.005, 0.0, 0.0), closed=0.73):
    """The expert is past its approach and descent (hand within `xy` / `z` of the object, as its own
    branches test) and the gripper has closed (obs[3] below `closed`, as pick-place's expert waits for)."""
    def test(expert, o):
        obj = o["obj"] + np.asarray(pad)
        return np.linalg.norm(o["hand"][:2] - obj[:2]) <= xy and abs(o["hand"][2] - obj[2]) <= z and o["grip"] < closed
    return test


def _grasp_approach(grasp_dz, pad=(-0.005, 0.0, 0.0)):
    """The approach of push, push-wall and pick-place-wall, whose experts start closing the gripper on a
    clock once within 2 / 1.5 cm of the puck in xy and 10 cm above it, and grip air (or grip the puck off
    centre, to lose it later in the push) unless they then descend fast and straight, as from their own
    start (noise on their descent misses too): beside the path to 15 cm above the puck (+ `pad`, where
    the expert aims), then straight down to `grasp_dz` above it, both within PARAMS['final_tolerance']."""
    def plan(expert, o, name):
        obj = o["obj"] + np.asarray(pad)
        above = offset_plan(lambda e, o: obj + np.array([0.0, 0.0, 0.15]), PARAMS["final_tolerance"])(expert, o, name)
        return above + _via([obj + np.array([0.0, 0.0, grasp_dz])], PARAMS["final_tolerance"])
    return plan


def _peg_carry(expert, o, name):
    """peg-insert-side's carry: beside the path to the expert's alignment point in front of the hole
    (within final_tolerance), then in along -x as the expert inserts (its re-grasp test, hand within
    2.5 cm of the peg in z, misfires once the held peg sagged a little on a detour)."""
    hole = np.array([-0.35, o["goal"][1], 0.16])  # the expert's hole target
    align = offset_plan(lambda e, o: hole + np.array([0.4, 0.0, 0.0]), PARAMS["final_tolerance"])(expert, o, name)
    return align + _via([hole])


def _first_target(expert, o):
    """The expert's own target now (its `_desired_pos` of the parsed observation)."""
    return expert._desired_pos(o)


# task -> decisions; each (kind, names, start, plan): start None is frame 0, else start(expert, o) says when
# the decision begins; plan(expert, o, name) -> via-points; o is the expert's parsed observation plus
# hand = obs[:3], grip = obs[3], obj = obs[4:7], goal = obs[-3:].
TASKS = {
    "reach-v3": [("approach", OFFSET_NAMES, None, offset_plan(lambda e, o: o["goal"]))],
    "push-v3": [("approach", OFFSET_NAMES, None, _grasp_approach(0.035))],
    "pick-place-v3": [("approach", OFFSET_NAMES, None, offset_plan(_first_target)),
                      ("carry", OFFSET_NAMES, _grasped(0.02, 0.05), offset_plan(lambda e, o: o["goal"]))],
    "door-open-v3": [("approach", OFFSET_NAMES, None, offset_plan(_first_target))],
    # drawer-open's expert descends onto the handle with a weak gain (p = 4) from where it aligned (6 cm in
    # xy): from 28 cm up, noise drifts it onto the cabinet; the approach ends 8 cm above the handle.
    "drawer-open-v3": [("approach", OFFSET_NAMES, None,
                        offset_plan(lambda e, o: o["obj"] + np.array([0.0, 0.0, 0.08]), PARAMS["final_tolerance"]))],
    # drawer-close's expert first rises straight up (no side to offset to): the path aims at its next target.
    "drawer-close-v3": [("approach", OFFSET_NAMES, None, offset_plan(lambda e, o: o["obj"] + np.array([0.0, -0.075, 0.21])))],
    "button-press-topdown-v3": [("approach", OFFSET_NAMES, None, offset_plan(_first_target))],
    # peg-insert-side's expert hovers 30 cm above the peg, a slow and noisy start of its descent: 20 cm.
    "peg-insert-side-v3": [("approach", OFFSET_NAMES, None,
                            offset_plan(lambda e, o: o["obj"] + np.array([0.0, 0.0, 0.2]), PARAMS["final_tolerance"])),
                           ("carry", OFFSET_NAMES, _grasped(0.04, 0.025, pad=(0.0, 0.0, 0.0)), _peg_carry)],
    "window-open-v3": [("approach", OFFSET_NAMES, None, offset_plan(_first_target))],
    "window-close-v3": [("approach", OFFSET_NAMES, None, offset_plan(_first_target))],
    "reach-wall-v3": [("wall", WALL_NAMES, None, _wall_routes(0.07, 0.25))],
    "push-wall-v3": [("approach", OFFSET_NAMES, None, _grasp_approach(0.035)),
                     ("wall", WALL_NAMES, _grasped(0.02, 0.04), _wall_routes(0.07, 0.22, 0.07))],
    "pick-place-wall-v3": [("approach", OFFSET_NAMES, None, _grasp_approach(0.04)),
                           ("wall", WALL_NAMES, _grasped(0.015, 0.04), _wall_routes(0.08, 0.28))],
    "button-press-wall-v3": [("wall", WALL_NAMES, None, _button_wall)],
}


def decisions(task):
    """The task's decisions (see TASKS); an error naming the tasks that have some."""
    if task not in TASKS:
        raise SystemExit(f"error: {task} has no multimodal expert (tasks with one: {', '.join(TASKS)})")
    return TASKS[task]


def combos(task):
    """Every strategy tuple (one strategy index per decision) of `task`, in order."""
    out = [()]
    for _, names, _, _ in decisions(task):
        out = [c + (s,) for c in out for s in range(len(names))]
    return out


def speed_range(task):
    """The task's range of the per-episode speed factor."""
    return PARAMS["speed_by_task"].get(task, PARAMS["speed"])


def draw(task, seed, attempt):
    """The per-episode draw of attempt `attempt`: strategies (stratified: each block of len(combos) attempts
    holds every strategy tuple once, in a seeded order, so every tuple is equally likely and all appear),
    the speed factor (uniform in the task's speed range) and the noise seed."""
    cs = combos(task)
    block, pos = divmod(attempt, len(cs))
    order = np.random.default_rng([seed, zlib.crc32(task.encode()), block]).permutation(len(cs))
    return {"strategies": list(cs[order[pos]])} | episode_noise(task, seed, 1_000_003 + attempt)


def episode_noise(task, seed, key):
    """The speed factor (uniform in the task's speed range) and noise seed of episode `key`."""
    rng = np.random.default_rng([seed, zlib.crc32(task.encode()), key])
    lo, hi = speed_range(task)
    return {"speed": float(rng.uniform(lo, hi)), "noise_seed": int(rng.integers(2**31))}


def label(task, strategies):
    """A strategy tuple by name: 'left', or one name per decision joined by '/' ('left/over')."""
    return "/".join(d[1][k] for d, k in zip(decisions(task), strategies))


def describe(tasks):
    """What meta/metaworld.json records of the style: the parameters and each task's decisions."""
    return {"style": "multimodal", "column": "style", "column_meaning": "per frame: the strategy index of the most recent decision",
            "params": PARAMS, "tasks": {t: {"decisions": [{"kind": k, "strategies": list(n)} for k, n, _, _ in decisions(t)],
                                            "speed": speed_range(t)} for t in tasks}}


def length_summary(lengths):
    """{label: [length, or None for a failure]} -> per label and overall: attempts, kept fraction and the
    kept episodes' mean / max length."""
    def summ(xs):
        ok = [x for x in xs if x is not None]
        return {"attempts": len(xs), "kept": len(ok), "kept_fraction": round(len(ok) / max(len(xs), 1), 3),
                "length_mean": round(float(np.mean(ok)), 1) if ok else None, "length_max": max(ok) if ok else None}
    return {"all": summ([x for xs in lengths.values() for x in xs])} | {k: summ(v) for k, v in sorted(lengths.items())}


class Expert:
    """MetaWorld's scripted expert for `task` steered through the via-points of `strategies` (one index per
    decision), its xyz action scaled by `speed` and, with a `noise_seed`, perturbed by OU noise."""

    def __init__(self, task, strategies, speed=1.0, noise_seed=None):
        import metaworld.policies

        self.expert = metaworld.policies.ENV_POLICY_MAP[task]()
        self.decisions, self.strategies, self.speed = decisions(task), list(strategies), speed
        if len(self.strategies) != len(self.decisions):
            raise ValueError(f"{task}: {len(self.decisions)} decision(s), got strategies {self.strategies}")
        self.rng = None if noise_seed is None else np.random.default_rng(noise_seed)
        self.ou = np.zeros(3)
        self.current, self.via = -1, []  # index of the decision in force; its via-points still to visit
        self.grip = None  # during a carry: the gripper command the expert gave at the grasp
        self.started = []  # the step each decision started at

    @property
    def style(self):
        """The strategy of the most recent decision (what the dataset's `style` column records)."""
        return self.strategies[max(self.current, 0)]

    def observe(self, obs):
        obs = np.array(obs, dtype=np.float64)
        o = self.expert._parse_obs(obs.copy())  # a copy: some experts edit their parsed observation in place
        return o | {"hand": obs[:3], "grip": obs[3], "obj": obs[4:7], "goal": obs[-3:]}

    def act(self, obs, step):
        o = self.observe(obs)
        a = np.clip(self.expert.get_action(np.array(obs, dtype=np.float64)), -1.0, 1.0).astype(np.float64)
        nxt = self.current + 1
        if nxt < len(self.decisions):
            _, names, start, plan = self.decisions[nxt]
            if start is None or start(self.expert, o):
                self.current, self.via = nxt, plan(self.expert, o, names[self.strategies[nxt]])
                self.started.append(step)
                # A decision taken at a grasp carries the object: its via-points hold the expert's grasp
                # command (the expert lets go once the object shifts 1.5 cm in the grasp).
                self.grip = None if start is None else a[3]
        while self.via:
            point, tolerance = self.via[0]
            if np.linalg.norm(o["hand"] - point) > tolerance:
                a[:3] = np.clip(PARAMS["via_p"] * (point - o["hand"]), -1.0, 1.0)
                if self.grip is not None:
                    a[3] = self.grip
                break
            self.via.pop(0)
        free = self.freedom(o)
        xyz = (1.0 + free * (self.speed - 1.0)) * a[:3]
        if self.rng is not None:
            th = PARAMS["ou_theta"]
            self.ou += -th * self.ou + np.sqrt(2 * th - th**2) * self.rng.standard_normal(3)  # unit stationary std
            xyz += (PARAMS["noise_near"] + free * (PARAMS["noise_free"] - PARAMS["noise_near"])) * self.ou
        return np.concatenate([np.clip(xyz, -1.0, 1.0), a[3:]]).astype(np.float32)

    def freedom(self, o):
        """How far the hand is in free space: 0 within near[0] of the goal, of the object (only until a
        decision that starts at a grasp has started: then it is in the hand) or of a via-point it must
        reach within PARAMS['final_tolerance'], 1 beyond near[1], linear in between. The speed factor and
        the free-space noise apply in proportion: near the object the expert keeps its own speed (its
        gripper closes on a clock, a slower descent would miss the grasp) and the noise is noise_near."""
        d = np.linalg.norm(o["hand"] - o["goal"])
        if self.current < 0 or self.decisions[self.current][2] is None:
            d = min(d, np.linalg.norm(o["hand"] - o["obj"]))
        if self.via and self.via[0][1] <= PARAMS["final_tolerance"]:
            d = min(d, np.linalg.norm(o["hand"] - self.via[0][0]))
        lo, hi = PARAMS["near"]
        return float(np.clip((d - lo) / (hi - lo), 0.0, 1.0))


def wall_geoms(env):
    """Geom ids of the body named 'wall' and its children (the obstacle of the wall tasks); empty elsewhere."""
    m = env.model

    def in_wall(b):
        while b > 0 and m.body(b).name != "wall":
            b = m.body_parentid[b]
        return b > 0

    return {i for i in range(m.ngeom) if in_wall(m.geom_bodyid[i])}


def touches(env, geoms):
    d = env.data
    return any(d.contact[i].geom1 in geoms or d.contact[i].geom2 in geoms for i in range(d.ncon))


def rollout(env, obs, policy, limit, wall=frozenset()):
    """Steps `env` from `obs` with `policy(obs, step) -> action` until success or `limit` steps. Returns
    {success, length, actions [T, 4], hands [T + 1, 3] (obs[:3] before each step and after the last),
    wall_contact: whether anything touched a geom of `wall`}."""
    actions, hands, success, contact = [], [np.array(obs[:3], dtype=np.float64)], False, False
    for t in range(limit):
        a = policy(obs, t)
        obs, _, _, truncated, info = env.step(a)
        actions.append(a)
        hands.append(np.array(obs[:3], dtype=np.float64))
        contact = contact or (bool(wall) and touches(env, wall))
        if info["success"]:
            success = True
            break
        if truncated:
            break
    return {"success": success, "length": len(actions), "actions": np.array(actions, dtype=np.float32).reshape(-1, 4),
            "hands": np.stack(hands), "wall_contact": contact}


def reference(sim, task, variation, reset_seed, strategies):
    """The deterministic reference path of a strategy tuple: the noise-free multimodal expert's hand path
    (obs[:3] before each step and after the last, speed factor 1) from start state (variation, reset_seed)
    of `sim` (a `Sim` or an `Env`); also whether it succeeded and its length."""
    r = expert_episode(sim, task, variation, reset_seed, strategies)
    return r["hands"], r["success"], r["length"]


def cached_reference(cache, sim, task, variation, reset_seed, strategies):
    """reference()'s hand path, kept in folder `cache` (None: computed every time): keyed by the multimodal
    parameters, the simulator's versions, the task, its variation's data, the reset seed and the strategy tuple,
    so every evaluation from the same start states reuses it (a deterministic function of those)."""
    if cache is None:
        return reference(sim, task, variation, reset_seed, strategies)[0]
    import importlib.metadata

    import mujoco

    h = hashlib.sha256(json.dumps([PARAMS, importlib.metadata.version("metaworld"), mujoco.__version__, task, reset_seed,
                                   list(strategies)], sort_keys=True).encode())
    h.update(sim.tasks[variation].data)
    path = os.path.join(cache, task, h.hexdigest()[:32] + ".npy")
    if os.path.exists(path):
        try:
            return np.load(path)
        except (OSError, ValueError):  # unreadable: a cache entry is recomputed
            pass
    hands = np.asarray(reference(sim, task, variation, reset_seed, strategies)[0], dtype=np.float64)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    tmp = f"{path}.{os.getpid()}.tmp"
    with open(tmp, "wb") as f:
        np.save(f, hands)
    os.replace(tmp, path)
    return hands


def resample(path, n=50):
    """`path` [T, 3] resampled to n points equally spaced in arc length (a still path: n copies of its start)."""
    path = np.asarray(path, dtype=np.float64)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(path, axis=0), axis=1))])
    if s[-1] < 1e-9:
        return np.repeat(path[:1], n, axis=0)
    q = np.linspace(0.0, s[-1], n)
    return np.stack([np.interp(q, s, path[:, k]) for k in range(3)], axis=1)


def path_distance(a, b, n=50):
    """Mean Euclidean distance (m) between two hand paths resampled by arc length to n points: tolerates
    different speeds along the same route."""
    return float(np.linalg.norm(resample(a, n) - resample(b, n), axis=1).mean())


def assign(path, refs, threshold, n=50, windows=5):
    """Which reference path (dict label -> [T, 3]) `path` follows. Returns {strategy: the nearest label,
    distance, follows_no_strategy: distance > threshold, switches}. Switches: the resampled path is cut
    into `windows` segments; in each, the references within `threshold` of the path's nearest one (in
    distance to the path) are the candidates it follows there; a switch is counted whenever a segment's
    candidates share none with those consistent with the segments before it, so references that coincide
    in a segment (a second decision not yet taken) never count as one."""
    labels = list(refs)
    p = resample(path, n)
    r = {k: resample(v, n) for k, v in refs.items()}
    dist = {k: float(np.linalg.norm(p - r[k], axis=1).mean()) for k in labels}
    best = min(labels, key=dist.get)
    consistent, switches = set(labels), 0
    for w in np.array_split(np.arange(n), windows):
        d = {k: float(np.linalg.norm(p[w] - r[k][w], axis=1).mean()) for k in labels}
        cands = {k for k in labels if d[k] <= min(d.values()) + threshold}
        if consistent & cands:
            consistent &= cands
        else:
            switches, consistent = switches + 1, cands
    return {"strategy": best, "distance": dist[best], "follows_no_strategy": bool(dist[best] > threshold), "switches": switches}


class Env:
    """One task's environment and benchmark variations without rendering (mm-check); resets as `Sim` does."""

    def __init__(self, benchmark, task):
        self.env = benchmark.train_classes[task]()
        self.tasks = [t for t in benchmark.train_tasks if t.env_name == task]

    def reset(self, variation, seed):
        self.env.set_task(self.tasks[variation])
        return self.env.reset(seed=seed)[0]


def expert_episode(sim, task, variation, reset_seed, strategies, speed=1.0, noise_seed=None, wall=frozenset()):
    """One multimodal-expert episode from a start state: rollout()'s record plus the decisions' start steps."""
    expert = Expert(task, strategies, speed, noise_seed)
    r = rollout(sim.env, sim.reset(variation, reset_seed), expert.act, sim.env.max_path_length, wall)
    return r | {"started": expert.started}


def replay_mean(sim, variation, reset_seed, sequences, wall):
    """Replays the per-step mean of action `sequences` (a sequence that has ended counts as xyz 0 with its
    last gripper command) from a start state: {success, wall_contact}."""
    n = max(len(a) for a in sequences)
    padded = np.zeros((len(sequences), n, 4), dtype=np.float32)
    for k, a in enumerate(sequences):
        padded[k, :len(a)] = a
        padded[k, len(a):, 3] = a[-1, 3]
    mean = padded.mean(0)
    r = rollout(sim.env, sim.reset(variation, reset_seed), lambda obs, t: mean[t], n, wall)
    return {"success": r["success"], "wall_contact": r["wall_contact"]}


def check_task(benchmark, task, episodes, seed, horizon=10, points=50):
    """`metaworld mm-check` for one task: per strategy tuple, `episodes` start states (variations
    0..episodes-1), each run noise-free at speed 1 (the reference), with the generate noise (speed and
    noise drawn as `generate` draws them) and with noise at the slowest speed; see `metaworld mm-check`."""
    sim, cs = Env(benchmark, task), combos(task)
    wall = wall_geoms(sim.env)
    runs = {c: {"clean": [], "noisy": [], "slowest": []} for c in cs}
    own, nearest_ok, ref_pairs, averaged = [], 0, [], {}
    wall_k = next((k for k, d in enumerate(decisions(task)) if d[0] == "wall"), None)
    for i in range(episodes):
        v, rs = i % len(sim.tasks), seed * 100003 + i
        for c in cs:
            runs[c]["clean"].append(expert_episode(sim, task, v, rs, c, wall=wall))
        refs = {c: runs[c]["clean"][-1]["hands"] for c in cs}
        ref_pairs.append([path_distance(refs[a], refs[b], points) for x, a in enumerate(cs) for b in cs[x + 1:]])
        for k, c in enumerate(cs):
            noise = episode_noise(task, seed, i * len(cs) + k)
            r = expert_episode(sim, task, v, rs, c, noise["speed"], noise["noise_seed"], wall)
            runs[c]["noisy"].append(r)
            own.append(path_distance(r["hands"], refs[c], points))
            nearest_ok += assign(r["hands"], refs, np.inf, points)["strategy"] == c
            runs[c]["slowest"].append(expert_episode(sim, task, v, rs, c, speed_range(task)[0], noise["noise_seed"], wall))
        if wall_k is not None:  # the wall decision's strategies (the other decision at its strategy 0), averaged
            names = decisions(task)[wall_k][1]
            seqs = {s: runs[tuple(s if k == wall_k else 0 for k in range(len(cs[0])))]["clean"][-1]["actions"] for s in range(len(names))}
            subsets = [(s,) for s in seqs] + [(a, b) for a in seqs for b in seqs if a < b] + [tuple(seqs)]
            for sub in subsets:
                key = "+".join(names[s] for s in sub)
                averaged.setdefault(key, []).append(replay_mean(sim, v, rs, [seqs[s] for s in sub], wall))
    sim.env.close()

    def summ(rs):
        ok = [r["length"] for r in rs if r["success"]]
        return {"success": round(float(np.mean([r["success"] for r in rs])), 3), "length_mean": round(float(np.mean(ok)), 1) if ok else None,
                "length_max": max(ok) if ok else None, "wall_contact": round(float(np.mean([r["wall_contact"] for r in rs])), 3)}

    out = {"decisions": [{"kind": k, "strategies": list(n)} for k, n, _, _ in decisions(task)], "speed_range": speed_range(task),
           "strategies": {label(task, c): {cond: summ(rs) for cond, rs in runs[c].items()} for c in cs}}
    noisy = [r for c in cs for r in runs[c]["noisy"]]
    out["kept_fraction"] = round(float(np.mean([r["success"] for r in noisy])), 3)
    longest = {cond: max((r["length"] for c in cs for r in runs[c][cond] if r["success"]), default=None) for cond in ("noisy", "slowest")}
    out["cap_200"] = {"noisy_max": longest["noisy"], "slowest_max": longest["slowest"],
                      "ok": all(x is not None and x <= 200 for x in longest.values())}
    out["chunks"] = [chunk_stats(task, k, runs, horizon) for k in range(len(cs[0]))]
    out["calibration"] = {"points": points, "threshold": round(float(np.percentile(own, 95)), 4), "median": round(float(np.median(own)), 4),
                          "max": round(float(np.max(own)), 4), "nearest_reference_is_own": round(nearest_ok / len(own), 3)}
    pairs = np.array(ref_pairs)
    out["reference_distance"] = {"min_pair_mean_over_starts": round(float(pairs.min(1).mean()), 4), "mean": round(float(pairs.mean()), 4)}
    if averaged:
        out["averaged"] = {"decision": wall_k, "others_at_strategy": 0,
                           "replays": {k: {"success": round(float(np.mean([r["success"] for r in v])), 3),
                                           "wall_contact": round(float(np.mean([r["wall_contact"] for r in v])), 3)} for k, v in averaged.items()}}
    return out


def _chunk(r, k, horizon):
    """Episode r's actions for `horizon` steps from the step decision k started (None if it ends sooner)."""
    if len(r["started"]) <= k or r["started"][k] + horizon > len(r["actions"]):
        return None
    return r["actions"][r["started"][k]:r["started"][k] + horizon]


def chunk_stats(task, k, runs, horizon):
    """Decision k's action chunks (`horizon` steps from the step it started), by its strategy.
    marginal: over the noisy episodes of all start states, per strategy the mean chunk and the spread
    (mean Frobenius distance of a chunk to its strategy's mean), the distances between the strategies'
    means, and the smallest of those over the mean spread. conditional (p(action | observation)): per
    start state, with the other decision at strategy 0, the distance between two strategies' noise-free
    chunks and the spread of a noisy chunk around the noise-free one of its strategy, averaged over start
    states; again the smallest distance over the mean spread."""
    names = decisions(task)[k][1]
    groups = {}
    for c, rs in runs.items():
        for r in rs["noisy"]:
            x = _chunk(r, k, horizon)
            if x is not None:
                groups.setdefault(c[k], []).append(x)
    means = {s: np.mean(g, 0) for s, g in groups.items()}
    spread = {s: float(np.mean([np.linalg.norm(x - means[s]) for x in g])) for s, g in groups.items()}
    sep = {f"{names[a]}-{names[b]}": round(float(np.linalg.norm(means[a] - means[b])), 4) for a in means for b in means if a < b}
    mean_spread = float(np.mean(list(spread.values())))
    marginal = {"strategies": {names[s]: {"n": len(groups[s]), "spread": round(spread[s], 4), "mean_chunk": np.round(means[s], 3).tolist()}
                               for s in sorted(groups)},
                "separation": sep, "min_separation_over_spread": round(min(sep.values()) / mean_spread, 2) if sep and mean_spread > 0 else None}
    one = {s: next(c for c in runs if c[k] == s and all(x == 0 for j, x in enumerate(c) if j != k)) for s in range(len(names))}
    dist, noise = {}, []
    for i in range(len(runs[one[0]]["clean"])):
        clean = {s: _chunk(runs[one[s]]["clean"][i], k, horizon) for s in one}
        for s in one:
            noisy = _chunk(runs[one[s]]["noisy"][i], k, horizon)
            if clean[s] is not None and noisy is not None:
                noise.append(float(np.linalg.norm(noisy - clean[s])))
        for a in one:
            for b in one:
                if a < b and clean[a] is not None and clean[b] is not None:
                    dist.setdefault(f"{names[a]}-{names[b]}", []).append(float(np.linalg.norm(clean[a] - clean[b])))
    dist = {key: round(float(np.mean(v)), 4) for key, v in dist.items()}
    conditional = {"distance": dist, "noise_spread": round(float(np.mean(noise)), 4) if noise else None,
                   "min_distance_over_spread": round(min(dist.values()) / np.mean(noise), 2) if dist and noise else None}
    return {"decision": k, "horizon": horizon, "marginal": marginal, "conditional": conditional}
