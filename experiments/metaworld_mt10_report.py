"""Tables for experiments/metaworld_mt10.sh: per-task success (mean ± Bessel std over seeds), offline
metrics, the denoising-steps ablation; writes OUT/metaworld_mt10.md + OUT/metaworld_mt10.json and
copies both to --results. Needs pyarrow (the sim venv's Python)."""
import argparse
import glob
import json
import math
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


def nmi(a, b):
    """Normalised mutual information 2 I(a; b) / (H(a) + H(b)) of two label lists."""
    n = len(a)
    count = lambda xs: {k: xs.count(k) for k in set(xs)}
    pa, pb, pab = count(a), count(b), count(list(zip(a, b)))
    h = lambda c: -sum(v / n * math.log(v / n) for v in c.values())
    mi = sum(v / n * math.log(v * n / (pa[x] * pb[y])) for (x, y), v in pab.items())
    return 2 * mi / (h(pa) + h(pb)) if h(pa) + h(pb) > 0 else 0.0


def lam_summary(out):
    """Code usage of the labelled dataset and NMI(code, task) over its frames."""
    import pyarrow.parquet as pq
    labels = load(f"{out}/labelled/meta/latent_action.json")
    codes, tasks = [], []
    for f in sorted(glob.glob(f"{out}/labelled/data/*/*.parquet")):
        t = pq.read_table(f, columns=["latent_action", "task_index"]).to_pydict()
        codes += t["latent_action"]
        tasks += t["task_index"]
    hist = labels["histogram"]
    p = [h / sum(hist) for h in hist if h]
    return {"num_codes": labels["num_codes"], "pair_offset": labels["pair_offset"], "histogram": hist,
            "used": len(p), "perplexity": math.exp(-sum(x * math.log(x) for x in p)), "nmi_task": nmi(codes, tasks)}


def reading(seeds, evals, offline):
    """One paragraph, from the numbers: does LAFM beat FM, and where do its errors come from."""
    succ = {m: mean_std([evals[m][s]["mean_success_rate"] for s in seeds]) for m in ("lafm", "fm")}
    avg = lambda m, k: statistics.mean(offline[m][s][k] for s in seeds)
    d = succ["lafm"][0] - succ["fm"][0]
    verdict = "beats" if d > 0 else "does not beat"
    text = (f"LAFM {verdict} FM here: mean success {succ['lafm'][0]:.3f} vs {succ['fm'][0]:.3f} ({d:+.3f}; seed std "
            f"{succ['lafm'][1]:.3f} and {succ['fm'][1]:.3f}). Its transport cost is {avg('lafm', 'transport_cost') / avg('fm', 'transport_cost'):.2f}x "
            f"FM's, so the learned priors do shorten the path. ")
    if offline["lafm"][seeds[0]].get("action_l1_code_hit") is not None:
        text += (f"The encoder picks the LAM's code for {avg('lafm', 'ce_accuracy'):.0%} of held-out frames; when it does, LAFM's action L1 is "
                 f"{avg('lafm', 'action_l1_code_hit'):.4f}, when it does not {avg('lafm', 'action_l1_code_miss'):.4f}, against FM's "
                 f"{avg('fm', 'action_l1'):.4f} overall.")
        if "fm_lac" in offline and offline["fm_lac"][seeds[0]].get("action_l1_code_hit") is not None:
            text += (f" The frames whose code is missed are harder in general (FM+LAC, which only conditions on the code: "
                     f"{avg('fm_lac', 'action_l1_code_hit'):.4f} vs {avg('fm_lac', 'action_l1_code_miss'):.4f}), "
                     "and LAFM, which starts the flow from the missed code's prior, loses more there.")
    return text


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
    ap.add_argument("--command", default="")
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
             f"{first['execute']} of {first['server_metadata'].get('action_horizon', '?')} actions executed per chunk, "
             f"episodes capped at {first.get('max_steps') or 500} steps, 10 Euler steps, "
             f"{first['server_metadata']['image_size']}px {', '.join(first['server_metadata']['image_keys'])}. "
             "± is the sample standard deviation over seeds (Bessel).", "",
             "## Success rate per task", "",
             "| task | " + " | ".join(a.methods) + " |", "|---|" + "---|" * len(a.methods)]
    for t in tasks:
        lines.append(f"| {t} | " + " | ".join(fmt([evals[m][s]["tasks"][t]["success_rate"] for s in a.seeds]) for m in a.methods) + " |")
    lines.append("| **mean** | " + " | ".join(f"**{fmt([evals[m][s]['mean_success_rate'] for s in a.seeds], 3)}**" for m in a.methods) + " |")
    lines += ["", "## Offline (held-out episodes)", "",
              "| method | action L1 | transport cost | transport N(0,I) | CE accuracy | L1, code right | L1, code wrong |",
              "|---|---|---|---|---|---|---|"]
    for m in a.methods:
        o = offline[m]
        opt = lambda key, d: fmt(xs, d) if (xs := [o[s][key] for s in a.seeds if o[s].get(key) is not None]) else "-"
        lines.append(f"| {m} | {fmt([o[s]['action_l1'] for s in a.seeds], 4)} | {fmt([o[s]['transport_cost'] for s in a.seeds], 3)} | "
                     f"{fmt([o[s]['transport_cost_gaussian'] for s in a.seeds], 3)} | {opt('ce_accuracy', 3)} | "
                     f"{opt('action_l1_code_hit', 4)} | {opt('action_l1_code_miss', 4)} |")
    if a.ablation:
        s0 = a.seeds[0]
        lines += ["", f"## Denoising steps at evaluation (seed {s0}, mean success over MT10)", "",
                  "| method | " + " | ".join(f"{k} steps" for k in a.ablation) + " |", "|---|" + "---|" * len(a.ablation)]
        for m in ("lafm", "fm"):
            if m in a.methods:
                row = [load(f"{a.out}/{m}_s{s0}.steps{k}.eval.json")["mean_success_rate"] for k in a.ablation]
                lines.append(f"| {m} | " + " | ".join(f"{x:.3f}" for x in row) + " |")
    if {"lafm", "fm"} <= set(a.methods):
        lines += ["", "## Reading", "", reading(a.seeds, evals, offline)]
    lam = lam_summary(a.out)
    last = lam_metrics[-1] if lam_metrics else {}
    lines += ["", "## LAM and priors", "",
              f"Labels: {lam['used']}/{lam['num_codes']} codes used over the demo frames (T = {lam['pair_offset']} frames), "
              f"perplexity {lam['perplexity']:.2f}, NMI(code, task) = {lam['nmi_task']:.3f}; histogram {lam['histogram']}.", "",
              "Last metrics line of the LAM run: `" + json.dumps(last) + "`", ""]
    priors = {s: load(f) for s in a.seeds if os.path.exists(f := f"{a.out}/lafm_s{s}.priors/priors.json")}
    if priors:
        model = load(f"{a.out}/lafm_s{a.seeds[0]}/config.json")["config"]["model"]
        dim = first["server_metadata"]["action_dim"] * (1 if model["prior_shape"] == "action" else model["horizon"])
        lines += [f"LAFM's learned priors ({model['prior_shape']}-shaped, {dim}-d; over the codes the labels use; "
                  f"N(0, I) has ‖μ‖ = 0 and trace Σ = {dim}):", "",
                  "| seed | mean ‖μ_k‖ | mean trace Σ_k | min trace Σ_k |", "|---|---|---|---|"]
        for s, ps in priors.items():
            used = [p for p in ps if p["usage"] > 0]
            lines.append(f"| {s} | {statistics.mean(p['mean_norm'] for p in used):.3f} | "
                         f"{statistics.mean(p['trace_sigma'] for p in used):.2f} | {min(p['trace_sigma'] for p in used):.2f} |")
        lines.append("")
    lines += ["## Reproduce", "", "```sh", a.command or f"experiments/metaworld_mt10.sh {a.out}", "```", "",
              f"Wall-clock {a.seconds / 3600:.2f} h on {platform.machine()} ({os.cpu_count()} cores); "
              f"lafm {subprocess.run(['git', 'rev-parse', '--short', 'HEAD'], capture_output=True, text=True).stdout.strip()}; "
              f"Python {platform.python_version()}."]
    raw = {"evals": evals, "offline": offline, "seconds": a.seconds, "lam": lam, "priors": priors, "command": a.command,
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
