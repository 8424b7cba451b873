"""Times torch.matmul on the products `lafm bench gemm --json` lists (read from stdin), same
iterations and thread count, and prints per-product GFLOP/s of both and their ratio (torch time /
lafm time: > 1 means lafm is faster). Run by `bench/run.sh --what gemm`.
"""

import argparse
import json
import statistics
import sys
import time

import torch


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--iterations", type=int, default=5)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    report = json.load(sys.stdin)
    ours_total = theirs_total = flop_total = 0.0
    print(f"gemm preset={report['preset']} batch={report['batch_size']} threads={args.threads} "
          f"torch {torch.__version__}: GFLOP/s lafm | torch | ratio torch/lafm time")
    for p in report["products"]:
        a, b = torch.randn(p["m"], p["k"]), torch.randn(p["k"], p["n"])
        a @ b
        times = []
        for _ in range(args.iterations):
            t0 = time.perf_counter()
            a @ b
            times.append(time.perf_counter() - t0)
        t = statistics.median(times)
        flop = 2.0 * p["m"] * p["k"] * p["n"]
        ours_total += p["median_s"] * p["count"]
        theirs_total += t * p["count"]
        flop_total += flop * p["count"]
        print(f"  {p['name']:<26} {p['m']:>6} x {p['k']:>5} x {p['n']:>5} x{p['count']:<3} "
              f"{flop / p['median_s'] / 1e9:6.1f} | {flop / t / 1e9:6.1f} | {t / p['median_s']:.2f}")
    print(f"  per step: lafm {ours_total:.3f} s ({flop_total / ours_total / 1e9:.1f} GFLOP/s), torch "
          f"{theirs_total:.3f} s ({flop_total / theirs_total / 1e9:.1f} GFLOP/s), ratio {theirs_total / ours_total:.2f}")


if __name__ == "__main__":
    main()
