"""Tables for experiments/metaworld_mt10.sh: per-task success (mean ± Bessel std over seeds), offline
metrics, the denoising-steps ablation; writes OUT/metaworld_mt10.md + OUT/metaworld_mt10.json and
copies both to --results. Standard library only."""
import argparse
import json
import os
import platform
import shutil
import statistics
import subprocess


def mean_std(xs):
    return statistics.mean(xs), (statistics.stdev(xs) if len(xs) > 1 else float("nan"))


def fmt(xs, digits=2):
    m, s = mean_std(xs)
    return f"{m:.{digits}f} ± {s:.{digits}f}" if s == s else f"{m:.{digits}f}"


def load(path):
    with open(path) as f:
        return json.load(f)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--methods", nargs="+", required=True)
    ap.add_argument("--seeds", nargs="+", required=True)
    ap.add_argument("--ablation", nargs="*", default=[])
    ap.add_argument("--seconds", type=int, default=0)
    ap.add_argument("--results")
    a = ap.parse_args()
    evals = {m: {s: load(f"{a.out}/{m}_s{s}.eval.json") for s in a.seeds} for m in a.methods}
    offline = {m: {s: load(f"{a.out}/{m}_s{s}.offline.json") for s in a.seeds} for m in a.methods}
    tasks = list(next(iter(next(iter(evals.values())).values()))["tasks"])
    first = evals[a.methods[0]][a.seeds[0]]
    lam_metrics = [json.loads(l) for l in open(f"{a.out}/lam/metrics.jsonl") if l.strip()]
    demos = load(f"{a.out}/demos/meta/info.json")
    lines = ["# LAFM vs FM vs FM+LAC on MetaWorld MT10", "",
             f"Demos: {demos['total_episodes']} successful scripted-expert episodes ({demos['total_frames']} frames, "
             f"{demos['fps']} fps) over the 10 MT10 tasks. Policies: `tiny` preset, identical architecture, steps and seeds; "
             f"seeds {', '.join(a.seeds)}; {first['episodes_per_task']} rollouts per task per seed, "
             f"{first['execute']} of {first['server_metadata'].get('action_horizon', '?')} actions executed per chunk, 10 Euler steps. "
             "± is the sample standard deviation over seeds (Bessel).", "",
             "## Success rate per task", "",
             "| task | " + " | ".join(a.methods) + " |", "|---|" + "---|" * len(a.methods)]
    for t in tasks:
        lines.append(f"| {t} | " + " | ".join(fmt([evals[m][s]["tasks"][t]["success_rate"] for s in a.seeds]) for m in a.methods) + " |")
    lines.append("| **mean** | " + " | ".join(f"**{fmt([evals[m][s]['mean_success_rate'] for s in a.seeds], 3)}**" for m in a.methods) + " |")
    lines += ["", "## Offline (held-out episodes)", "",
              "| method | action L1 | transport cost | transport N(0,I) | CE accuracy |", "|---|---|---|---|---|"]
    for m in a.methods:
        o = offline[m]
        acc = [o[s]["ce_accuracy"] for s in a.seeds if o[s].get("ce_accuracy") is not None]
        lines.append(f"| {m} | {fmt([o[s]['action_l1'] for s in a.seeds], 4)} | {fmt([o[s]['transport_cost'] for s in a.seeds], 3)} | "
                     f"{fmt([o[s]['transport_cost_gaussian'] for s in a.seeds], 3)} | {fmt(acc, 3) if acc else '-'} |")
    if a.ablation:
        s0 = a.seeds[0]
        lines += ["", f"## Denoising steps at evaluation (seed {s0}, mean success over MT10)", "",
                  "| method | " + " | ".join(f"{k} steps" for k in a.ablation) + " |", "|---|" + "---|" * len(a.ablation)]
        for m in ("lafm", "fm"):
            if m in a.methods:
                row = [load(f"{a.out}/{m}_s{s0}.steps{k}.eval.json")["mean_success_rate"] for k in a.ablation]
                lines.append(f"| {m} | " + " | ".join(f"{x:.3f}" for x in row) + " |")
    last = lam_metrics[-1] if lam_metrics else {}
    lines += ["", "## LAM", "", "Last metrics line of the LAM run: `" + json.dumps(last) + "`", "",
              "## Reproduce", "", "```sh", "experiments/metaworld_mt10.sh " + a.out, "```", "",
              f"Wall-clock {a.seconds / 3600:.2f} h on {platform.machine()} ({os.cpu_count()} cores); "
              f"lafm {subprocess.run(['git', 'rev-parse', '--short', 'HEAD'], capture_output=True, text=True).stdout.strip()}; "
              f"Python {platform.python_version()}."]
    raw = {"evals": evals, "offline": offline, "seconds": a.seconds,
           "ablation": {m: {k: load(f) for k in a.ablation if os.path.exists(f := f"{a.out}/{m}_s{a.seeds[0]}.steps{k}.eval.json")}
                        for m in ("lafm", "fm") if m in a.methods}}
    md, js = f"{a.out}/metaworld_mt10.md", f"{a.out}/metaworld_mt10.json"
    with open(md, "w") as f:
        f.write("\n".join(lines) + "\n")
    with open(js, "w") as f:
        json.dump(raw, f, indent=1)
    if a.results:
        os.makedirs(a.results, exist_ok=True)
        for p in (md, js):
            shutil.copy(p, a.results)
    print("\n".join(lines))


if __name__ == "__main__":
    main()
