"""`metaworld generate`: scripted-expert demos as a LeRobot v3.0 dataset (`--style multimodal`: several
strategies per episode); `metaworld eval`: success rates of a policy served by `lafm serve`, driven
through the real openpi-client (with chunk-execution modes and strategy metrics); `metaworld mm-check`:
the multimodal experts measured."""

import argparse
import json
import os
import pickle
import sys
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402

from .multimodal import WALL  # noqa: E402

MT10 = ["reach-v3", "push-v3", "pick-place-v3", "door-open-v3", "drawer-open-v3", "drawer-close-v3",
        "button-press-topdown-v3", "peg-insert-side-v3", "window-open-v3", "window-close-v3"]
MT50 = ["assembly-v3", "basketball-v3", "bin-picking-v3", "box-close-v3", "button-press-topdown-v3",
        "button-press-topdown-wall-v3", "button-press-v3", "button-press-wall-v3", "coffee-button-v3", "coffee-pull-v3",
        "coffee-push-v3", "dial-turn-v3", "disassemble-v3", "door-close-v3", "door-lock-v3", "door-open-v3",
        "door-unlock-v3", "hand-insert-v3", "drawer-close-v3", "drawer-open-v3", "faucet-open-v3", "faucet-close-v3",
        "hammer-v3", "handle-press-side-v3", "handle-press-v3", "handle-pull-side-v3", "handle-pull-v3", "lever-pull-v3",
        "pick-place-wall-v3", "pick-out-of-hole-v3", "pick-place-v3", "plate-slide-v3", "plate-slide-side-v3",
        "plate-slide-back-v3", "plate-slide-back-side-v3", "peg-insert-side-v3", "peg-unplug-side-v3", "soccer-v3",
        "stick-push-v3", "stick-pull-v3", "push-v3", "push-wall-v3", "push-back-v3", "reach-v3", "reach-wall-v3",
        "shelf-place-v3", "sweep-into-v3", "sweep-v3", "window-open-v3", "window-close-v3"]
# Difficulty groups as LeRobot's MetaWorld documentation groups the MT50 tasks (28 / 11 / 6 / 5).
GROUPS = {
    "easy": ["button-press-v3", "button-press-topdown-v3", "button-press-topdown-wall-v3", "button-press-wall-v3",
             "coffee-button-v3", "dial-turn-v3", "door-close-v3", "door-lock-v3", "door-open-v3", "door-unlock-v3",
             "drawer-close-v3", "drawer-open-v3", "faucet-close-v3", "faucet-open-v3", "handle-press-v3",
             "handle-press-side-v3", "handle-pull-v3", "handle-pull-side-v3", "lever-pull-v3", "plate-slide-v3",
             "plate-slide-back-v3", "plate-slide-back-side-v3", "plate-slide-side-v3", "reach-v3", "reach-wall-v3",
             "window-close-v3", "window-open-v3", "peg-unplug-side-v3"],
    "medium": ["basketball-v3", "bin-picking-v3", "box-close-v3", "coffee-pull-v3", "coffee-push-v3", "hammer-v3",
               "peg-insert-side-v3", "push-wall-v3", "soccer-v3", "sweep-v3", "sweep-into-v3"],
    "hard": ["assembly-v3", "hand-insert-v3", "pick-out-of-hole-v3", "pick-place-v3", "push-v3", "push-back-v3"],
    "very_hard": ["shelf-place-v3", "disassemble-v3", "stick-pull-v3", "stick-push-v3", "pick-place-wall-v3"],
}

# MetaWorld has no language: one instruction per task, written here (the prompt at train and eval time).
# Every instruction is distinct: with one camera it is the policy's only certain cue of the task.
INSTRUCTIONS = {
    "reach-v3": "reach the red goal position with the gripper",
    "push-v3": "push the puck to the goal position",
    "pick-place-v3": "pick up the puck and place it at the goal position",
    "door-open-v3": "open the door by pulling its handle",
    "drawer-open-v3": "open the drawer",
    "drawer-close-v3": "close the drawer",
    "button-press-topdown-v3": "press the button down from above",
    "peg-insert-side-v3": "insert the peg into the hole from the side",
    "window-open-v3": "slide the window open",
    "window-close-v3": "slide the window closed",
    "assembly-v3": "pick up the ring nut and put it over the peg",
    "basketball-v3": "pick up the ball and drop it into the basket",
    "bin-picking-v3": "move the puck from the left bin into the right bin",
    "box-close-v3": "pick up the lid and close the box with it",
    "button-press-topdown-wall-v3": "reach over the wall and press the button down from above",
    "button-press-v3": "press the button on the front of the box",
    "button-press-wall-v3": "reach past the wall and press the button on the front of the box",
    "coffee-button-v3": "press the button on the coffee machine",
    "coffee-pull-v3": "pull the mug out from under the coffee machine",
    "coffee-push-v3": "push the mug under the coffee machine",
    "dial-turn-v3": "turn the dial half a circle",
    "disassemble-v3": "lift the ring nut off the peg",
    "door-close-v3": "push the door closed",
    "door-lock-v3": "turn the door lock down to lock it",
    "door-unlock-v3": "turn the door lock up to unlock it",
    "hand-insert-v3": "put the gripper into the hole in the table",
    "faucet-open-v3": "turn the faucet handle to open it",
    "faucet-close-v3": "turn the faucet handle to close it",
    "hammer-v3": "pick up the hammer and hit the nail into the wall",
    "handle-press-side-v3": "press the handle down from the side",
    "handle-press-v3": "press the handle down",
    "handle-pull-side-v3": "pull the handle up from the side",
    "handle-pull-v3": "pull the handle up",
    "lever-pull-v3": "pull the lever up a quarter turn",
    "pick-place-wall-v3": "pick up the puck, lift it over the wall and place it at the goal",
    "pick-out-of-hole-v3": "pick the puck up out of the hole",
    "plate-slide-v3": "slide the plate into the cabinet",
    "plate-slide-side-v3": "slide the plate sideways into the cabinet",
    "plate-slide-back-v3": "slide the plate back out of the cabinet",
    "plate-slide-back-side-v3": "slide the plate sideways back out of the cabinet",
    "peg-unplug-side-v3": "pull the peg out of the hole to the side",
    "soccer-v3": "push the ball into the goal",
    "stick-push-v3": "grab the stick and use it to push the bottle to the goal",
    "stick-pull-v3": "grab the stick and use it to pull the bottle to the goal",
    "push-wall-v3": "push the puck around the wall to the goal",
    "push-back-v3": "pull the puck back toward the robot to the goal",
    "reach-wall-v3": "reach over the wall to the red goal position",
    "shelf-place-v3": "pick up the puck and place it on the shelf",
    "sweep-into-v3": "sweep the puck into the hole",
    "sweep-v3": "sweep the puck off the edge of the table",
}
assert sorted(INSTRUCTIONS) == sorted(MT50) and len(set(INSTRUCTIONS.values())) == 50
TASK_SETS = {"mt10": MT10, "mt50": MT50, "mt50-rest": [t for t in MT50 if t not in MT10], "wall": WALL} | GROUPS
FPS = 80  # MetaWorld control rate: frame_skip 5 x 2.5 ms.
STATE_NAMES = [f"obs_{i}" for i in range(39)]
ACTION_NAMES = ["dx", "dy", "dz", "gripper"]


def parse_tasks(spec):
    """A comma list of task names and task set names (mt10, mt50, mt50-rest: the 40 MT50 tasks outside MT10,
    wall, or a difficulty group), in order, each task once."""
    tasks = []
    for item in (x.strip() for x in spec.split(",")):
        tasks += [t for t in TASK_SETS.get(item, [item] if item else []) if t not in tasks]
    unknown = [t for t in tasks if t not in INSTRUCTIONS]
    if unknown:
        sys.exit(f"error: unknown task(s) {', '.join(unknown)} (known: {', '.join(MT50)}, or one of {', '.join(TASK_SETS)})")
    return tasks


class Sim:
    """One MetaWorld task with fast offscreen rendering (SPEC §5): shadows, reflections and
    offscreen multisampling off; images flipped on both axes (MuJoCo renders them upside down)."""

    def __init__(self, benchmark, name, cameras, size):
        import mujoco

        self.mujoco = mujoco
        self.env = benchmark.train_classes[name]()
        self.tasks = [t for t in benchmark.train_tasks if t.env_name == name]
        self.cameras, self.size = cameras, size
        names = {self.env.model.camera(i).name for i in range(self.env.model.ncam)}
        missing = [c for c in cameras if c not in names]
        if missing:
            sys.exit(f"error: camera(s) {', '.join(missing)} not in {name} (has: {', '.join(sorted(names))})")
        self.env.model.vis.quality.offsamples = 0
        self.renderer = mujoco.Renderer(self.env.model, size, size)
        self.video_renderer = None

    def rand_vec(self, variation):
        """The frozen object/goal positions of one of the benchmark's variations of this task."""
        return np.asarray(pickle.loads(self.tasks[variation].data)["rand_vec"], dtype=np.float64)

    def reset(self, variation, seed):
        self.env.set_task(self.tasks[variation])
        obs, _ = self.env.reset(seed=seed)
        return obs

    def current_rand_vec(self):
        """The object/goal positions the environment was actually reset to (what the records report)."""
        return np.asarray(self.env._last_rand_vec, dtype=np.float64).tolist()

    def images(self, renderer=None):
        renderer = renderer or self.renderer
        out = {}
        for c in self.cameras:
            renderer.update_scene(self.env.data, camera=c)
            for flag in (self.mujoco.mjtRndFlag.mjRND_SHADOW, self.mujoco.mjtRndFlag.mjRND_REFLECTION):
                renderer.scene.flags[flag] = False
            out[c] = np.ascontiguousarray(renderer.render()[::-1, ::-1])
        return out

    def video_frame(self):
        """The cameras at the rollout videos' size (their own renderer, made on first use)."""
        from .video import SIZE

        if self.video_renderer is None:
            self.video_renderer = self.renderer if self.size == SIZE else self.mujoco.Renderer(self.env.model, SIZE, SIZE)
        return list(self.images(self.video_renderer).values())

    def close(self):
        if self.video_renderer not in (None, self.renderer):
            self.video_renderer.close()
        self.renderer.close()
        self.env.close()


def benchmark_name(tasks, name=None):
    """MT10 when every task is an MT10 task (unless `name` says otherwise), else MT50."""
    name = name or ("mt10" if all(t in MT10 for t in tasks) else "mt50")
    if name == "mt10" and any(t not in MT10 for t in tasks):
        sys.exit(f"error: --benchmark mt10 has no task(s) {', '.join(t for t in tasks if t not in MT10)}")
    return name


def make_benchmark(name, seed):
    import metaworld

    return {"mt10": metaworld.MT10, "mt50": metaworld.MT50}[name](seed=seed)


def generate(args):
    import metaworld.policies

    from . import multimodal
    from .lerobot import Writer

    tasks = parse_tasks(args.tasks)
    styled = args.style == "multimodal"
    if styled:
        for name in tasks:
            multimodal.decisions(name)  # every task needs a multimodal expert
    cameras = [c.strip() for c in args.cameras.split(",") if c.strip()]
    keys = {c: f"observation.images.{c}" for c in cameras}
    kind = "video" if args.image_format == "mp4" else "image"
    features = {"observation.state": ("float32", (39,), STATE_NAMES), "action": ("float32", (4,), ACTION_NAMES)}
    features |= {k: (kind, (args.size, args.size, 3)) for k in keys.values()}
    if styled:
        features["style"] = ("int64", (1,))  # the strategy of the most recent decision, per frame
    writer = Writer(args.out, FPS, features, video_codecs={k: args.vcodec for k in keys.values()} if kind == "video" else None, robot_type="sawyer")
    bench_name = benchmark_name(tasks, args.benchmark)
    bench = make_benchmark(bench_name, args.seed)
    attempts = args.max_attempts or 3 * args.episodes
    kept, dropped, steps, t0 = 0, 0, 0, time.time()
    per_task, variations, style_summary = {}, [], {}
    for name in tasks:
        sim = Sim(bench, name, cameras, args.size)
        expert = metaworld.policies.ENV_POLICY_MAP[name]()
        ok, lengths = 0, {}
        for attempt in range(attempts):
            if ok == args.episodes:
                break
            variation, reset_seed = attempt % len(sim.tasks), args.seed * 100003 + attempt
            obs = sim.reset(variation, reset_seed)
            start = sim.current_rand_vec()
            if styled:
                draw = multimodal.draw(name, args.seed, attempt)
                steered = multimodal.Expert(name, draw["strategies"], draw["speed"], draw["noise_seed"])
            states, actions, styles, frames, success = [], [], [], {c: [] for c in cameras}, False
            for t in range(sim.env.max_path_length):
                imgs = sim.images()
                if styled:
                    action = steered.act(obs, t)
                    styles.append(steered.style)
                else:
                    action = np.clip(expert.get_action(obs), -1.0, 1.0).astype(np.float32)
                states.append(obs.astype(np.float32))
                actions.append(action)
                for c in cameras:
                    frames[c].append(imgs[c])
                obs, _, _, truncated, info = sim.env.step(action)
                if info["success"]:
                    success = True
                    break
                if truncated:
                    break
            steps += len(states)
            if styled:
                label = multimodal.label(name, draw["strategies"])
                lengths.setdefault(label, []).append(len(states) if success else None)
            if success:
                data = {"observation.state": np.stack(states), "action": np.stack(actions)} | {keys[c]: np.stack(f) for c, f in frames.items()}
                record = {"episode_index": kept, "task": name, "variation": variation, "reset_seed": reset_seed, "rand_vec": start}
                if styled:
                    data["style"] = np.array(styles, dtype=np.int64)
                    record["style"] = draw | {"label": label, "decision_steps": steered.started}
                writer.add_episode(INSTRUCTIONS[name], data)
                variations.append(record)
                kept, ok = kept + 1, ok + 1
            else:
                dropped += 1
            print(f"[{kept} kept, {dropped} dropped] {name} attempt {attempt} (variation {variation}): "
                  f"{'success' if success else 'FAILED (dropped)'} after {len(states)} steps ({steps / (time.time() - t0):.1f} steps/s)", flush=True)
        if ok < args.episodes:
            print(f"warning: {name}: only {ok} of {args.episodes} episodes succeeded in {attempts} attempts", file=sys.stderr)
        per_task[name] = ok
        if styled:
            style_summary[name] = multimodal.length_summary(lengths)
        sim.close()
    meta = {"benchmark": bench_name, "benchmark_seed": args.seed, "episodes": variations}
    if styled:
        meta["style"] = multimodal.describe(tasks) | {"per_task": style_summary}
    writer.finish({"metaworld.json": meta})
    hours = (time.time() - t0) / 3600
    summary = {"out": args.out, "episodes_kept": kept, "episodes_dropped": dropped, "frames": writer.frames, "kept_per_task": per_task,
               "seconds": round(hours * 3600, 1), "episodes_per_hour": round((kept + dropped) / hours, 1), "steps_per_s": round(steps / (hours * 3600), 1)}
    if styled:
        summary["style_per_task"] = style_summary
    print(json.dumps(summary, indent=2))
    print(f"kept {kept} successful episodes, dropped {dropped} failed ones")


def demo_rand_vecs(dataset):
    """{task: [rand_vec, ...]} of the demonstrations in `dataset` (meta/metaworld.json, written by `generate`)."""
    path = os.path.join(dataset, "meta", "metaworld.json")
    if not os.path.exists(path):
        sys.exit(f"error: --disjoint-from {dataset}: no {path} (datasets from `metaworld generate` record their start states there)")
    with open(path) as f:
        meta = json.load(f)
    out = {}
    for e in meta["episodes"]:
        out.setdefault(e["task"], []).append(np.asarray(e["rand_vec"], dtype=np.float64))
    return meta, out


def claim_videos(folder, tasks, resuming):
    """Before an evaluation records videos of `tasks` into `folder`: videos already there are an unfinished
    earlier attempt of the same evaluation (resuming: removed, they are recorded again) or another run's (an error)."""
    from .video import stale

    for name in tasks:
        old = stale(folder, f"{name}_ep")
        if old and not resuming:
            sys.exit(f"error: --video {folder} already holds videos of {name} ({os.path.basename(old[0])}, ...): choose an empty folder")
        for f in old:
            os.remove(f)


# Settings the results of earlier versions lack: a .partial they wrote resumes as if they had these.
EVAL_DEFAULTS = {"latent_code": None, "mode": "sync", "latency": 0, "strategies": False, "strategy_calibration": None, "trace": 0}
REFERENCE_CACHE = os.path.join(os.environ.get("XDG_CACHE_HOME") or os.path.expanduser("~/.cache"), "lafm_sim", "references")
CALIBRATION = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "mm_check.json")


def strategy_thresholds(path, tasks):
    """{task: distance threshold} from `metaworld mm-check`'s JSON (its calibration: the 95th percentile of
    noisy expert episodes' distances to their own reference), made with the current multimodal parameters."""
    from . import multimodal

    if not os.path.exists(path):
        sys.exit(f"error: --strategies: no calibration {path} (write it with `metaworld mm-check --out {path}`)")
    with open(path) as f:
        calib = json.load(f)
    if calib["params"] != json.loads(json.dumps(multimodal.PARAMS)):
        sys.exit(f"error: --strategies: {path} was measured with other multimodal parameters: rerun `metaworld mm-check`")
    missing = [t for t in tasks if t not in calib["tasks"]]
    if missing:
        sys.exit(f"error: --strategies: {path} has no calibration of {', '.join(missing)}")
    return {t: calib["tasks"][t]["calibration"]["threshold"] for t in tasks}


def strategy_summary(episodes, threshold):
    """Per task: how many episodes followed each strategy (the nearest reference; 'none' beyond threshold)."""
    labels = ["none" if e["follows_no_strategy"] else e["strategy"] for e in episodes]
    hist = {k: labels.count(k) for k in sorted(set(labels))}
    return {"threshold": threshold, "histogram": hist, "fractions": {k: round(v / len(labels), 3) for k, v in hist.items()},
            "follows_no_strategy": round(labels.count("none") / len(labels), 3),
            "mean_switches": round(float(np.mean([e["strategy_switches"] for e in episodes])), 3)}


def eval_policy(args):
    from openpi_client import websocket_client_policy

    from . import chunking, multimodal
    from .video import EpisodeVideo

    tasks = parse_tasks(args.tasks)
    if os.path.exists(args.out):
        sys.exit(f"error: {args.out} exists (results are never overwritten)")
    if args.code is not None and args.code < 0:
        sys.exit(f"error: --code {args.code} must be >= 0")
    if not 0 <= args.trace <= args.episodes:
        sys.exit(f"error: --trace {args.trace} must be in 0..--episodes ({args.episodes})")
    thresholds = None
    if args.strategies:
        for name in tasks:
            multimodal.decisions(name)  # every task needs a multimodal expert
        thresholds = strategy_thresholds(args.strategy_calibration, tasks)
    bench_name = benchmark_name(tasks, args.benchmark)
    demos = None
    if args.disjoint_from:
        demo_meta, demos = demo_rand_vecs(args.disjoint_from)
        if demo_meta["benchmark"] == bench_name and demo_meta["benchmark_seed"] == args.benchmark_seed:
            sys.exit(f"error: --benchmark-seed {args.benchmark_seed} is the seed the demonstrations in {args.disjoint_from} were "
                     "drawn from: evaluation start states would repeat theirs; reserve another seed for evaluation")
    client = websocket_client_policy.WebsocketClientPolicy(host=args.server, api_key=args.api_key)
    meta = client.get_server_metadata()
    keys = list(meta["image_keys"])
    prefix = "observation.images."
    bad = [k for k in keys if not k.startswith(prefix)]
    if bad:
        sys.exit(f"error: server image keys {bad} are not MetaWorld dataset cameras ({prefix}<camera>, as `metaworld generate` writes)")
    cameras = [k[len(prefix):] for k in keys]
    horizon = int(meta["action_horizon"])
    execute = args.execute or horizon
    problem = chunking.check_schedule(horizon, execute, args.latency, args.mode)
    if problem:
        sys.exit(f"error: {problem}")
    settings = {"tasks": tasks, "benchmark": bench_name, "benchmark_seed": args.benchmark_seed, "episodes_per_task": args.episodes,
                "execute": execute, "max_steps": args.max_steps, "disjoint_from": args.disjoint_from,
                "latent_code": args.code, "mode": args.mode, "latency": args.latency, "strategies": args.strategies,
                "strategy_calibration": args.strategy_calibration if args.strategies else None, "trace": args.trace}
    partial, results = args.out + ".partial", {}
    if os.path.exists(partial):  # resume: tasks already finished under the same settings are kept
        with open(partial) as f:
            saved = json.load(f)
        if EVAL_DEFAULTS | saved["settings"] != settings:
            sys.exit(f"error: {partial} was written with other settings ({saved['settings']}); remove it or use them")
        results = saved["tasks"]
        print(f"resuming {args.out}: {len(results)} of {len(tasks)} tasks done", flush=True)
    if args.video:
        claim_videos(args.video, [t for t in tasks if t not in results], resuming=os.path.exists(partial))
    bench = make_benchmark(bench_name, args.benchmark_seed)
    cache = None if args.reference_cache == "off" else args.reference_cache
    fixed = {"latent_code": args.code} if args.code is not None else {}
    t0 = time.time()
    for name in tasks:
        if name in results:
            continue
        sim = Sim(bench, name, cameras, args.size)
        if args.episodes > len(sim.tasks):
            sys.exit(f"error: --episodes {args.episodes}: a benchmark holds {len(sim.tasks)} start states per task")
        min_dist = None
        if demos is not None:
            mine = np.stack([sim.rand_vec(v) for v in range(args.episodes)])
            theirs = np.stack(demos.get(name, [np.full(mine.shape[1], np.inf)]))
            d = np.linalg.norm(mine[:, None] - theirs[None], axis=-1)
            min_dist = float(d.min())
            if min_dist < 1e-9:
                v = int(np.argmin(d.min(1)))
                sys.exit(f"error: {name}: evaluation variation {v} starts where a demonstration in {args.disjoint_from} started")
        episodes = []
        for ep in range(args.episodes):
            reset_seed = args.benchmark_seed * 100003 + 7919 + ep
            # The multimodal expert's hand paths from this start state, one per strategy (before the rollout's reset).
            refs = {multimodal.label(name, c): multimodal.cached_reference(cache, sim, name, ep, reset_seed, c)
                    for c in multimodal.combos(name)} if args.strategies else None
            obs = sim.reset(ep, reset_seed)
            start = sim.current_rand_vec()
            video = EpisodeVideo(args.video, f"{name}_ep{ep:02d}", FPS, len(cameras)) if args.video and ep < args.video_episodes else None
            limit = args.max_steps or sim.env.max_path_length
            run = {"obs": obs, "step": 0, "success": False, "hands": [obs[:3].copy()], "requests": 0, "codes": {}, "guided": 0}

            def infer(extra):
                request = {k: img for k, img in zip(keys, (sim.images()[c] for c in cameras))}
                request |= {meta["state_key"]: run["obs"].astype(np.float32), meta["prompt_key"]: INSTRUCTIONS[name]} | fixed | extra
                reply = client.infer(request)
                run["requests"] += 1
                if "latent_code" in reply:
                    run["codes"][str(reply["latent_code"])] = run["codes"].get(str(reply["latent_code"]), 0) + 1
                run["guided"] += "rtc" in reply
                return reply["actions"]

            def act(action):
                run["obs"], _, _, truncated, info = sim.env.step(np.clip(action, -1.0, 1.0))
                run["step"] += 1
                run["hands"].append(run["obs"][:3].copy())
                if video:
                    video.add(sim.video_frame())
                run["success"] = bool(info["success"])
                return run["success"] or truncated or run["step"] >= limit

            try:
                if video:
                    video.add(sim.video_frame())
                if args.mode == "rtc":  # openpi's episode boundary: the server forgets the last episode's chunk
                    client.infer({"__ctrl__": "episode_start"})
                executed, switch = chunking.run_chunks(infer, act, execute, args.latency, args.mode)
            except BaseException:
                if video:
                    video.abort()
                raise
            success, step = run["success"], run["step"]
            episodes.append({"success": success, "length": step, "variation": ep, "reset_seed": reset_seed,
                             "rand_vec": start})
            if video:
                episodes[-1]["video"] = os.path.basename(video.close(success))
            e = episodes[-1]
            e["requests"] = run["requests"]
            e["smoothness"] = chunking.smoothness(executed, switch)
            if ep < args.trace:
                e["trace"] = {"actions": np.round(np.clip(np.asarray(executed, dtype=np.float64), -1.0, 1.0), 4).tolist(),
                              "switch": [int(x) for x in switch]}
            if run["codes"]:
                e["latent_codes"] = run["codes"]
            if args.mode == "rtc":
                e["rtc_guided"] = run["guided"]
            if refs:
                a = multimodal.assign(np.stack(run["hands"]), refs, thresholds[name])
                e |= {"strategy": a["strategy"], "strategy_distance": round(a["distance"], 4),
                      "follows_no_strategy": a["follows_no_strategy"], "strategy_switches": a["switches"]}
            print(f"{name} episode {ep}: {'success' if success else 'failure'} after {step} steps"
                  + (f", strategy {e['strategy']} ({e['strategy_distance']:.3f} m)" if refs else ""), flush=True)
        sim.close()
        results[name] = {"success_rate": float(np.mean([e["success"] for e in episodes])),
                         "mean_length": float(np.mean([e["length"] for e in episodes])),
                         "min_rand_vec_distance_to_demos": min_dist, "episodes": episodes,
                         "smoothness": chunking.pooled([e["smoothness"] for e in episodes])}
        if args.strategies:
            results[name]["strategies"] = strategy_summary(episodes, thresholds[name])
        with open(partial + ".tmp", "w") as f:
            json.dump({"settings": settings, "tasks": results}, f)
        os.replace(partial + ".tmp", partial)
    report = {"server": args.server, "server_metadata": {k: v for k, v in meta.items() if isinstance(v, (str, int, float, bool, list))},
              **settings, "tasks": {n: results[n] for n in tasks}, "mean_success_rate": float(np.mean([results[n]["success_rate"] for n in tasks])),
              "seconds": round(time.time() - t0, 1)}
    with open(args.out + ".tmp", "w") as f:
        json.dump(report, f, indent=2)
    os.replace(args.out + ".tmp", args.out)
    os.remove(partial)
    for name in tasks:
        r = results[name]
        print(f"{name:28s} success {r['success_rate']:.2f}  mean length {r['mean_length']:.1f}")
    print(f"mean success {report['mean_success_rate']:.3f}; wrote {args.out}")


def mm_videos(args):
    """`metaworld mm-videos`: per task, one rollout video per strategy (noise-free, speed 1, start state 0 of
    benchmark seed --seed) and `<task>_paths.png`, the strategies' hand paths seen from above (x, y) and from the side (x, z)."""
    from PIL import Image, ImageDraw

    from . import multimodal
    from .video import EpisodeVideo, slug

    tasks = parse_tasks(args.tasks)
    colours = [(220, 60, 40), (40, 120, 220), (40, 170, 80), (160, 80, 200), (230, 160, 30), (0, 0, 0), (140, 90, 40), (0, 170, 170), (240, 100, 180)]
    for name in tasks:
        bench = make_benchmark(args.benchmark or ("mt10" if name in MT10 else "mt50"), args.seed)
        sim = Sim(bench, name, ["corner2"], 128)
        paths = {}
        for combo in multimodal.combos(name)[: args.max_per_task]:
            expert = multimodal.Expert(name, combo)
            obs = sim.reset(0, args.seed * 100003)
            label = multimodal.label(name, combo)
            video = EpisodeVideo(args.out, f"{name}_{slug(label)}", FPS, 1)
            video.add(sim.video_frame())
            hands, success = [obs[:3].copy()], False
            for t in range(sim.env.max_path_length):
                obs, _, _, truncated, info = sim.env.step(expert.act(obs, t))
                hands.append(obs[:3].copy())
                video.add(sim.video_frame())
                if info["success"] or truncated:
                    success = bool(info["success"])
                    break
            video.close(success)
            paths[label] = np.array(hands)
            print(f"{name} {label}: {'success' if success else 'failure'} after {len(hands) - 1} steps", flush=True)
        sim.close()
        allp = np.concatenate(list(paths.values()))
        lo, hi = allp.min(0) - 0.02, allp.max(0) + 0.02
        img = Image.new("RGB", (820, 440), "white")
        d = ImageDraw.Draw(img)
        for panel, (i, j, title) in enumerate([(0, 1, "top view (x, y)"), (0, 2, "side view (x, z)")]):
            x0 = 20 + panel * 400
            d.rectangle([x0, 30, x0 + 380, 410], outline=(0, 0, 0))
            d.text((x0 + 5, 10), f"{name}: {title}", fill=(0, 0, 0))
            px = lambda p: (x0 + 10 + 360 * (p[i] - lo[i]) / (hi[i] - lo[i]), 400 - 360 * (p[j] - lo[j]) / (hi[j] - lo[j]))
            for k, (label, path) in enumerate(paths.items()):
                c = colours[k % len(colours)]
                d.line([px(p) for p in path], fill=c, width=2)
                d.text((x0 + 10, 40 + 14 * k), label, fill=c)
        img.save(os.path.join(args.out, f"{name}_paths.png"))


def mm_check(args):
    """`metaworld mm-check`: the multimodal experts measured (multimodal.check_task), one JSON."""
    from . import multimodal

    tasks = parse_tasks(args.tasks)
    for name in tasks:
        multimodal.decisions(name)
    if os.path.exists(args.out):
        sys.exit(f"error: {args.out} exists (results are never overwritten)")
    out = {"params": multimodal.PARAMS, "seed": args.seed, "episodes_per_strategy": args.episodes, "tasks": {}}
    benches, t0 = {}, time.time()
    for name in tasks:
        bench_name = args.benchmark or ("mt10" if name in MT10 else "mt50")
        if bench_name not in benches:
            benches[bench_name] = make_benchmark(bench_name, args.seed)
        t = time.time()
        r = {"benchmark": bench_name} | multimodal.check_task(benches[bench_name], name, args.episodes, args.seed)
        out["tasks"][name] = r | {"seconds": round(time.time() - t, 1)}
        chunk = r["chunks"][0]["conditional"]["min_distance_over_spread"]
        print(f"{name:24s} kept {r['kept_fraction']:.2f}  clean success {min(v['clean']['success'] for v in r['strategies'].values()):.2f} (worst strategy)"
              f"  cap ok {r['cap_200']['ok']}  frame-0 chunks: distance / noise {chunk}  threshold {r['calibration']['threshold']:.3f} m"
              + (f"  averaged (all) {r['averaged']['replays'][max(r['averaged']['replays'], key=len)]['success']:.2f}" if "averaged" in r else ""), flush=True)
    out["seconds"] = round(time.time() - t0, 1)
    with open(args.out + ".tmp", "w") as f:
        json.dump(out, f, indent=1)
    os.replace(args.out + ".tmp", args.out)
    print(f"wrote {args.out}")


def main(argv=None):
    p = argparse.ArgumentParser(prog="metaworld", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)
    sets = ", ".join(TASK_SETS)
    g = sub.add_parser("generate", help="scripted-expert demos as a LeRobot v3.0 dataset (successful episodes only)")
    g.add_argument("--tasks", default="mt10", help=f"one of {sets}, or a comma-separated list of task names")
    g.add_argument("--episodes", type=int, default=10, help="successful episodes per task")
    g.add_argument("--max-attempts", type=int, help="attempts per task (default 3 x --episodes)")
    g.add_argument("--cameras", default="corner2,gripperPOV")
    g.add_argument("--size", type=int, default=128)
    g.add_argument("--out", required=True)
    g.add_argument("--benchmark", choices=["mt10", "mt50"], help="whose task variations (default: mt10 if every task is in it)")
    g.add_argument("--seed", type=int, default=0, help="benchmark seed the start states are drawn from")
    g.add_argument("--image-format", choices=["mp4", "png"], default="mp4")
    g.add_argument("--vcodec", choices=["h264", "av1"], default="h264")
    g.add_argument("--style", choices=["deterministic", "multimodal"], default="deterministic",
                   help="deterministic: MetaWorld's scripted experts; multimodal: K strategies per decision (lafm_sim/multimodal.py), "
                        "a per-frame int64 column `style`, a speed factor and OU noise, all recorded in meta/metaworld.json")
    e = sub.add_parser("eval", help="success rates of a policy behind `lafm serve`")
    e.add_argument("--server", default="ws://127.0.0.1:8000")
    e.add_argument("--api-key")
    e.add_argument("--tasks", default="mt10", help=f"one of {sets}, or a comma-separated list")
    e.add_argument("--episodes", type=int, default=10, help="episodes per task: variations 0..N-1 of the evaluation benchmark")
    e.add_argument("--benchmark", choices=["mt10", "mt50"], help="whose task variations (default: mt10 if every task is in it)")
    e.add_argument("--benchmark-seed", type=int, default=1000,
                   help="benchmark seed of the evaluation start states (default 1000; keep it apart from the demos' seed)")
    e.add_argument("--disjoint-from", metavar="DATASET", help="demo dataset whose start states the evaluation must not repeat (checked)")
    e.add_argument("--size", type=int, default=128, help="rendered image side (the server resizes to its model)")
    e.add_argument("--execute", type=int, help="actions executed per chunk (default: the whole horizon)")
    e.add_argument("--max-steps", type=int, help="step cap per episode (default: MetaWorld's 500)")
    e.add_argument("--video", metavar="DIR", help="write one mp4 per episode (the cameras side by side, 128 px each)")
    e.add_argument("--video-episodes", type=int, default=1, help="with --video: the first N episodes of each task")
    e.add_argument("--out", required=True, help="results JSON; progress is kept in OUT.partial and a rerun resumes from it")
    e.add_argument("--code", type=int, metavar="K", help="send latent_code = K with every request: the server fixes the latent action to K")
    e.add_argument("--mode", choices=["sync", "naive", "rtc"], default="sync",
                   help="chunk execution (lafm_sim/chunking.py): sync waits for each chunk; naive and rtc run --latency D actions of the "
                        "old chunk while the new one is inferred, rtc also sends rtc_executed / rtc_delay so the server guides it")
    e.add_argument("--latency", type=int, default=0, metavar="D", help="simulated inference latency in control steps (naive, rtc)")
    e.add_argument("--strategies", action="store_true",
                   help="multimodal tasks: which strategy of the multimodal expert each episode's hand path follows, and switches")
    e.add_argument("--reference-cache", default=REFERENCE_CACHE, metavar="DIR",
                   help="--strategies: keep the noise-free strategy paths per start state in DIR and reuse them (off: recompute)")
    e.add_argument("--trace", type=int, default=0, metavar="N",
                   help="keep the first N episodes' executed (clipped) actions and chunk-switch flags per task in the results")
    e.add_argument("--strategy-calibration", default=CALIBRATION, metavar="FILE",
                   help="`metaworld mm-check` JSON with the distance thresholds of --strategies (default: sim/mm_check.json)")
    c = sub.add_parser("mm-check", help="measure the multimodal experts: success, lengths, chunk separation, averaged-path replays")
    c.add_argument("--tasks", default="mt10,wall", help=f"task set names ({sets}) and task names, comma-separated")
    c.add_argument("--episodes", type=int, default=10, help="start states per strategy (tuple) and task")
    c.add_argument("--seed", type=int, default=0, help="benchmark seed of the start states")
    c.add_argument("--benchmark", choices=["mt10", "mt50"], help="whose task variations (default: mt10 for MT10 tasks, else mt50)")
    c.add_argument("--out", required=True, help="results JSON (e.g. sim/mm_check.json, which `eval --strategies` reads)")
    v = sub.add_parser("mm-videos", help="one video per strategy and a picture of the strategies' hand paths, per task")
    v.add_argument("--tasks", default="mt10,wall", help=f"task set names ({sets}) and task names, comma-separated")
    v.add_argument("--seed", type=int, default=0, help="benchmark seed of the start state (variation 0)")
    v.add_argument("--benchmark", choices=["mt10", "mt50"])
    v.add_argument("--max-per-task", type=int, default=9, help="strategy tuples per task")
    v.add_argument("--out", required=True, help="folder for the mp4s and PNGs")
    args = p.parse_args(argv)
    if getattr(args, "episodes", 1) < 1:
        sys.exit("error: --episodes must be >= 1")
    if args.command == "generate":
        if os.path.exists(args.out):
            sys.exit(f"error: {args.out} exists: choose a new --out (datasets are never overwritten)")
        generate(args)
    elif args.command == "mm-check":
        mm_check(args)
    elif args.command == "mm-videos":
        mm_videos(args)
    else:
        eval_policy(args)


if __name__ == "__main__":
    main()
