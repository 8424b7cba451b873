"""Runs `lafm bench train|infer` and its PyTorch counterpart (torch_policy.py) in turn, round after
round, with equal thread counts, and prints per-round and median speed ratios (PyTorch time / lafm
time: > 1 means lafm is faster), and the ratio of the best times over all rounds, which a loaded
machine disturbs least. Started by bench/run.sh; stdlib only, so any Python runs it.
"""

import argparse
import json
import os
import pathlib
import statistics
import subprocess
import sys
import tempfile

HERE = pathlib.Path(__file__).resolve().parent


def run_json(cmd, env):
    p = subprocess.run(cmd, env=env, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"{' '.join(cmd)} failed ({p.returncode}):\n{p.stderr[-4000:]}")
    start = p.stdout.index("{")
    return json.loads(p.stdout[start:])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lafm", required=True, help="lafm binary")
    ap.add_argument("--python", required=True, help="Python with torch")
    ap.add_argument("--what", choices=["train", "infer", "gemm"], required=True)
    ap.add_argument("--preset", default="tiny")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--iterations", type=int, default=5, help="timed iterations per process, after one warm-up")
    ap.add_argument("--batch-size", type=int)
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--set", action="append", default=[], help="lafm `key.path=value` override")
    args = ap.parse_args()

    env = dict(os.environ, RAYON_NUM_THREADS=str(args.threads), OMP_NUM_THREADS=str(args.threads),
               MKL_NUM_THREADS=str(args.threads))
    lafm = [args.lafm, "bench", args.what, "--preset", args.preset, "--json", "--device", args.device,
            "--iterations", str(args.iterations)]
    if args.batch_size and args.what in ("train", "gemm"):
        lafm += ["--batch-size", str(args.batch_size)]
    if args.what in ("train", "infer"):  # torch_policy.py learns its priors, as the paper does (the presets fit them)
        lafm += ["--set", "model.prior_fit=learned"]
    for s in args.set:
        lafm += ["--set", s]
    if args.what == "gemm":  # one process each: the product list, then torch on the same list
        lafm.remove("--device")
        lafm.remove(args.device)
        subprocess.run([args.python, str(HERE / "torch_gemm.py"), "--threads", str(args.threads), "--iterations",
                        str(args.iterations)], input=json.dumps(run_json(lafm, env)), text=True, env=env, check=True)
        return
    ratios, rows = [], []
    with tempfile.TemporaryDirectory() as tmp:
        cfg = pathlib.Path(tmp) / "report.json"
        for r in range(args.rounds):
            ours = run_json(lafm, env)
            if r == 0:
                cfg.write_text(json.dumps(ours))
            theirs = run_json([args.python, str(HERE / "torch_policy.py"), "--what", args.what, "--config", str(cfg),
                               "--threads", str(args.threads), "--iterations", str(args.iterations),
                               "--device", args.device], env)
            ratio = theirs["median_s"] / ours["median_s"]
            ratios.append(ratio)
            phases = ""
            if args.what == "train":
                phases = "  phases fwd/bwd/opt lafm " + "/".join(f"{p:.3f}" for p in ours["phases_s"]) + \
                         " torch " + "/".join(f"{p:.3f}" for p in theirs["phases_s"])
            print(f"round {r + 1}: lafm {ours['median_s'] * 1e3:.1f} ms, torch {theirs['median_s'] * 1e3:.1f} ms, "
                  f"ratio {ratio:.2f}{phases}", flush=True)
            rows.append((ours, theirs))
    o = rows[0][0]
    unit = "step" if args.what == "train" else "chunk (encoder + 10 Euler steps, batch 1)"
    print(f"{args.what} preset={args.preset} batch={o['batch_size']} device={args.device} threads={args.threads} "
          f"torch {rows[0][1]['torch']}: median speed ratio torch/lafm per {unit} = {statistics.median(ratios):.2f} "
          f"(rounds {', '.join(f'{x:.2f}' for x in ratios)}); best-time ratio "
          f"{min(t['min_s'] for _, t in rows) / min(o['min_s'] for o, _ in rows):.2f} "
          f"(lafm best {min(o['min_s'] for o, _ in rows) * 1e3:.1f} ms, torch best {min(t['min_s'] for _, t in rows) * 1e3:.1f} ms)")


if __name__ == "__main__":
    main()
