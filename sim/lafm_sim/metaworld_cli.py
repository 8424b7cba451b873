"""`metaworld generate`: scripted-expert demos as a LeRobot v3.0 dataset; `metaworld eval`: success
rates of a policy served by `lafm serve`, driven through the real openpi-client."""

import argparse
import json
import os
import sys
import time

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np  # noqa: E402

MT10 = ["reach-v3", "push-v3", "pick-place-v3", "door-open-v3", "drawer-open-v3", "drawer-close-v3",
        "button-press-topdown-v3", "peg-insert-side-v3", "window-open-v3", "window-close-v3"]

# MetaWorld has no language: one instruction per task, written here (the prompt at train and eval time).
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
}
FPS = 80  # MetaWorld control rate: frame_skip 5 x 2.5 ms.
STATE_NAMES = [f"obs_{i}" for i in range(39)]
ACTION_NAMES = ["dx", "dy", "dz", "gripper"]


def parse_tasks(spec):
    tasks = MT10 if spec == "mt10" else [t.strip() for t in spec.split(",") if t.strip()]
    unknown = [t for t in tasks if t not in INSTRUCTIONS]
    if unknown:
        sys.exit(f"error: no instruction written for task(s) {', '.join(unknown)} (known: {', '.join(INSTRUCTIONS)}, or mt10)")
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

    def reset(self, episode, seed):
        self.env.set_task(self.tasks[episode % len(self.tasks)])
        obs, _ = self.env.reset(seed=seed)
        return obs

    def images(self):
        out = {}
        for c in self.cameras:
            self.renderer.update_scene(self.env.data, camera=c)
            for flag in (self.mujoco.mjtRndFlag.mjRND_SHADOW, self.mujoco.mjtRndFlag.mjRND_REFLECTION):
                self.renderer.scene.flags[flag] = False
            out[c] = np.ascontiguousarray(self.renderer.render()[::-1, ::-1])
        return out

    def close(self):
        self.renderer.close()
        self.env.close()


def benchmark_for(tasks, seed):
    import metaworld

    return metaworld.MT10(seed=seed) if all(t in MT10 for t in tasks) else metaworld.MT50(seed=seed)


def generate(args):
    import metaworld.policies

    from .lerobot import Writer

    tasks = parse_tasks(args.tasks)
    cameras = [c.strip() for c in args.cameras.split(",") if c.strip()]
    writer = Writer(args.out, FPS, cameras, args.size, STATE_NAMES, ACTION_NAMES, "sawyer", args.image_format, args.vcodec)
    bench = benchmark_for(tasks, args.seed)
    kept, dropped, steps, t0 = 0, 0, 0, time.time()
    per_task = {}
    for name in tasks:
        sim = Sim(bench, name, cameras, args.size)
        expert = metaworld.policies.ENV_POLICY_MAP[name]()
        ok = 0
        for ep in range(args.episodes):
            obs = sim.reset(ep, args.seed * 100003 + ep)
            states, actions, frames, success = [], [], {c: [] for c in cameras}, False
            for _ in range(sim.env.max_path_length):
                imgs = sim.images()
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
            if success:
                writer.add_episode(INSTRUCTIONS[name], np.stack(states), np.stack(actions), {c: np.stack(f) for c, f in frames.items()})
                kept, ok = kept + 1, ok + 1
            else:
                dropped += 1
            print(f"[{kept + dropped}/{len(tasks) * args.episodes}] {name} episode {ep}: {'success' if success else 'FAILED (dropped)'} "
                  f"after {len(states)} steps ({steps / (time.time() - t0):.1f} steps/s)", flush=True)
        per_task[name] = ok
        sim.close()
    writer.finish()
    hours = (time.time() - t0) / 3600
    summary = {"out": args.out, "episodes_kept": kept, "episodes_dropped": dropped, "frames": writer.frames, "kept_per_task": per_task,
               "seconds": round(hours * 3600, 1), "episodes_per_hour": round((kept + dropped) / hours, 1), "steps_per_s": round(steps / (hours * 3600), 1)}
    print(json.dumps(summary, indent=2))
    print(f"kept {kept} successful episodes, dropped {dropped} failed ones")


def eval_policy(args):
    from openpi_client import websocket_client_policy

    tasks = parse_tasks(args.tasks)
    if os.path.exists(args.out):
        sys.exit(f"error: {args.out} exists (results are never overwritten)")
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
    if not 1 <= execute <= horizon:
        sys.exit(f"error: --execute {execute} must be in 1..{horizon} (the server's action horizon)")
    bench = benchmark_for(tasks, args.seed)
    results, t0 = {}, time.time()
    for name in tasks:
        sim = Sim(bench, name, cameras, args.size)
        episodes = []
        for ep in range(args.episodes):
            obs = sim.reset(ep, args.seed * 100003 + 7919 + ep)
            success, step, limit = False, 0, args.max_steps or sim.env.max_path_length
            while step < limit and not success:
                request = {k: img for k, img in zip(keys, (sim.images()[c] for c in cameras))}
                request |= {meta["state_key"]: obs.astype(np.float32), meta["prompt_key"]: INSTRUCTIONS[name]}
                chunk = np.asarray(client.infer(request)["actions"])
                for action in chunk[:execute]:
                    obs, _, _, truncated, info = sim.env.step(np.clip(action, -1.0, 1.0))
                    step += 1
                    if info["success"]:
                        success = True
                        break
                    if truncated or step >= limit:
                        break
            episodes.append({"success": success, "length": step})
            print(f"{name} episode {ep}: {'success' if success else 'failure'} after {step} steps", flush=True)
        sim.close()
        results[name] = {"success_rate": float(np.mean([e["success"] for e in episodes])),
                         "mean_length": float(np.mean([e["length"] for e in episodes])), "episodes": episodes}
    report = {"server": args.server, "server_metadata": {k: v for k, v in meta.items() if isinstance(v, (str, int, float, bool, list))},
              "tasks": results, "mean_success_rate": float(np.mean([r["success_rate"] for r in results.values()])),
              "episodes_per_task": args.episodes, "seed": args.seed, "execute": execute, "max_steps": args.max_steps,
              "seconds": round(time.time() - t0, 1)}
    with open(args.out, "w") as f:
        json.dump(report, f, indent=2)
    for name, r in results.items():
        print(f"{name:28s} success {r['success_rate']:.2f}  mean length {r['mean_length']:.1f}")
    print(f"mean success {report['mean_success_rate']:.3f}; wrote {args.out}")


def main(argv=None):
    p = argparse.ArgumentParser(prog="metaworld", description=__doc__)
    sub = p.add_subparsers(dest="command", required=True)
    g = sub.add_parser("generate", help="scripted-expert demos as a LeRobot v3.0 dataset (successful episodes only)")
    g.add_argument("--tasks", default="mt10", help="mt10 or a comma-separated list of task names")
    g.add_argument("--episodes", type=int, default=10, help="episodes per task")
    g.add_argument("--cameras", default="corner2,gripperPOV")
    g.add_argument("--size", type=int, default=128)
    g.add_argument("--out", required=True)
    g.add_argument("--seed", type=int, default=0)
    g.add_argument("--image-format", choices=["mp4", "png"], default="mp4")
    g.add_argument("--vcodec", choices=["h264", "av1"], default="h264")
    e = sub.add_parser("eval", help="success rates of a policy behind `lafm serve`")
    e.add_argument("--server", default="ws://127.0.0.1:8000")
    e.add_argument("--api-key")
    e.add_argument("--tasks", default="mt10")
    e.add_argument("--episodes", type=int, default=10)
    e.add_argument("--seed", type=int, default=0)
    e.add_argument("--size", type=int, default=128, help="rendered image side (the server resizes to its model)")
    e.add_argument("--execute", type=int, help="actions executed per chunk (default: the whole horizon)")
    e.add_argument("--max-steps", type=int, help="step cap per episode (default: MetaWorld's 500)")
    e.add_argument("--out", required=True)
    args = p.parse_args(argv)
    if args.episodes < 1:
        sys.exit("error: --episodes must be >= 1")
    if args.command == "generate":
        if os.path.exists(args.out):
            sys.exit(f"error: {args.out} exists: choose a new --out (datasets are never overwritten)")
        generate(args)
    else:
        eval_policy(args)


if __name__ == "__main__":
    main()
