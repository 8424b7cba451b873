#!/usr/bin/env python3
"""Results page of issue 34 (priors that cannot collapse, settled on MT50): the design and rules as
pre-registered, the screen, the confirmation, the MT10 screen of kldetached, and the diagnostics of
every run (`lafm analyze field`, the collapse metrics of metrics.jsonl, the priors' statistics).

    experiments/priors_report.py OUT [--archive experiments/results/mt50_priors] [--results docs/results]
        -> OUT/metaworld_mt50_priors.{json,md} (and copies in --results)

Every verdict comes from the numbers: the pre-registered paired hierarchical bootstrap
(metaworld_report.paired_bootstrap) decides; a task-resampling interval is reported beside it.
"""

import argparse
import glob
import json
import os
import shutil
import sys
import tomllib

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import metaworld_report as mr  # noqa: E402
import metaworld_run as driver  # noqa: E402

SCREEN_SEED, CONFIRM_SEED = driver.EVAL_SEED, driver.CONFIRM_EVAL_SEED
# "Clearly above zero": a chunk sampled from another code's source is at least this much further from the data.
SWAP_MIN = 0.05
TRANSPORT_MAX = 0.8  # x FM's transport cost
SIGMA_MIN = 0.5  # median sigma_k / the code's action std at the end of training

DESIGN = f"""## Pre-registered design

Written into this page before the screen's LAFM arms (`moments`, `floor`, `codesample`) were evaluated; the two
references of the screen (`fm` and `paper`, seed 0) had been evaluated when it was committed. Nothing below is
tuned on MT50.

- **Why.** In every LAFM run of issue 20 the learned priors collapsed to near points (trace Σ_k ≈ 0.01; N(0, I): 4):
  with σ_k → 0 the flow loss can read u = A − ε_k off A^τ exactly for every τ > 0, so its gradient on σ_k points
  down whatever the data. Three priors that cannot collapse, each a config value of `lafm train`:
  - `moments` (**the primary arm, named in advance**): `model.prior_fit = "moments"` — μ_k and σ_k are the per-code
    mean and std of the normalised training actions (per action dimension), from one pass over the labelled
    training split before training, never updated (a Gaussian maximum-likelihood fit with a stop-gradient); σ_k ≥ 0.01;
    R_KL is left out of the loss (nothing it regularises is learned).
  - `floor`: `model.sigma_floor = 0.5` — σ_k ≥ 0.5 × the code's per-dimension action std, the priors otherwise
    learned as the paper says.
  - `codesample`: `model.code_train = "sample"` — the training code drawn from the classifier's softmax instead of
    its argmax (the decoder meets the classifier's confusions in training).
  - `kldetached` (MT10 only, cheaper): `model.kl_probs = "detached"`, λ2 = 0.1 — R_KL with the softmax detached.
- **References**, retrained by the same binary: `fm` (plain flow matching) and `paper` (LAFM as the paper specifies).
- **Budget** (issue 20's): the tiny preset, one 32 px camera (corner2), batch 64, 22 273 steps for every MT50 run
  (MT10's 9000-step passes over the data), `train.prior_lr_scale = 1` in every LAFM arm; 50 tasks × 10 successful
  scripted-expert demos from benchmark seed 0, LAM (3000 steps) and labels as in issue 20.
- **Screen**: policy seed 0, evaluation benchmark seed {SCREEN_SEED}, 20 start states per task (disjoint from the demos,
  paired across arms): `moments`, `floor`, `codesample`, `fm`, `paper`. MT10 screen of `kldetached` against `moments`
  (9000 steps, 20 demos per task, benchmark seed {SCREEN_SEED}, 50 episodes per task); `kldetached` joins the MT50 screen
  only if its MT10 success is above `moments`'.
- **Confirmation rule**: `moments` always, plus the challenger (`floor` or `codesample`, and `kldetached` where it
  entered the screen) with the highest screen success, only if that is above `moments`'. Each confirmed arm, `fm` and
  `paper` train 5 new policy seeds (10..14) and are evaluated on benchmark seed {CONFIRM_SEED} (20 start states per task).
  With two confirmed arms, the one with the higher confirmation mean is "the confirmed arm".
- **Test**: the pre-registered paired hierarchical bootstrap (10 000 draws: seeds resampled per method, start states per
  task with the same draw for both) of the confirmed arm − `fm` and − `paper` on the confirmation; a task-resampling
  interval (tasks resampled instead of start states) beside it. "beats" / "loses to" only when the 95 % interval
  excludes 0.
- **Targets**: the confirmed arm is not beaten by FM (the interval of its difference from FM reaches 0 or lies above
  it) while staying LAFM — transport cost ≤ {TRANSPORT_MAX} × FM's and code-swap sensitivity ≥ {SWAP_MIN} (a chunk from
  another code's prior is at least {SWAP_MIN:.0%} further from the data, `lafm analyze field`) in every confirmation
  seed; the collapse is gone: median σ_k / the code's action std ≥ {SIGMA_MIN} at the end of training. Wanted: ≥ FM + 3
  points, significant.
- **Default**: if the confirmed arm beats `paper` on the confirmation, it becomes the default of both presets;
  otherwise the paper's defaults stay.
"""


def load(p):
    with open(p) as f:
        return json.load(f)


def files(dirs, pattern):
    """{relative path: file} for `pattern` in the first of `dirs` (run folder, archive) holding each."""
    found = {}
    for d in reversed([d for d in dirs if d]):
        for f in glob.glob(os.path.join(d, pattern)):
            found[os.path.relpath(f, d)] = f
    return found


def last_metrics(run):
    path = os.path.join(run, "metrics.jsonl")
    if not os.path.exists(path):
        return None
    with open(path) as f:
        lines = [l for l in f if l.strip()]
    return json.loads(lines[-1]) if lines else None


def collect(out, archive):
    dirs = [out, archive]
    raw = {"evals": {}, "offline": {}, "field": {}, "priors": {}, "metrics": {}, "jobs": []}
    for prefix in ("", "mt10/"):
        for kind in ("evals", "offline"):
            for rel, f in files(dirs, f"{prefix}{kind}/*.json").items():
                raw[kind][prefix + os.path.basename(f)[:-5]] = load(f)
        for rel, f in files(dirs, f"{prefix}field/*/field.json").items():
            raw["field"][prefix + os.path.basename(os.path.dirname(f))] = load(f)[0]
        for rel, f in files(dirs, f"{prefix}priors/*/priors.json").items():
            raw["priors"][prefix + os.path.basename(os.path.dirname(f))] = load(f)
        for run in sorted(glob.glob(os.path.join(out, prefix + "runs", "*"))):
            m = last_metrics(run)
            if m:
                raw["metrics"][prefix + os.path.basename(run)] = m
    kept = os.path.join(archive, "metrics_last.json") if archive else None
    if kept and os.path.exists(kept):  # the last metrics line of runs whose folders are gone
        for k, v in load(kept).items():
            raw["metrics"].setdefault(k, v)
    if archive:
        with open(kept, "w") as f:
            json.dump(raw["metrics"], f, indent=1)
        jobs = os.path.join(archive, "jobs.jsonl")
        if os.path.exists(jobs):
            raw["jobs"] = [json.loads(l) for l in open(jobs) if l.strip()]
    return raw


def success(raw, name):
    e = raw["evals"].get(name)
    return e["mean_success_rate"] if e else None


def task_bootstrap(a, b, iterations=mr.B, seed=0):
    """Like paired_bootstrap, with tasks resampled (shared by a and b) instead of start states within tasks."""
    A, Bm = np.stack(a), np.stack(b)
    rng = np.random.default_rng(seed)
    t = A.shape[1]
    diffs = np.empty(iterations)
    for i in range(iterations):
        tasks = rng.integers(0, t, t)
        sa, sb = rng.integers(0, len(A), len(A)), rng.integers(0, len(Bm), len(Bm))
        diffs[i] = A[sa][:, tasks].mean() - Bm[sb][:, tasks].mean()
    lo, hi = np.quantile(diffs, [mr.ALPHA / 2, 1 - mr.ALPHA / 2])
    return {"lo": float(lo), "hi": float(hi)}


def test(raw, a, b, seeds, bench_seed):
    """(paired bootstrap, task bootstrap) of run group a vs b over `seeds`, or None while one is missing."""
    ea = {s: raw["evals"].get(f"{a}_s{s}") for s in seeds}
    eb = {s: raw["evals"].get(f"{b}_s{s}") for s in seeds}
    ea = {s: e for s, e in ea.items() if e and e.get("benchmark_seed") == bench_seed}
    eb = {s: e for s, e in eb.items() if e and e.get("benchmark_seed") == bench_seed}
    if not ea or not eb:
        return None
    tasks = list(next(iter(ea.values()))["tasks"])
    sa, sb = list(mr.successes(ea, tasks).values()), list(mr.successes(eb, tasks).values())
    t = mr.paired_bootstrap(sa, sb)
    t["task_interval"] = task_bootstrap(sa, sb)
    return t


def diag(raw, name):
    """The diagnostics of one run: field.json, offline metrics, collapse metrics."""
    f, o, m = raw["field"].get(name), raw["offline"].get(name), raw["metrics"].get(name) or {}
    d = {"sigma_ratio_median": m.get("sigma_ratio_median"), "mu_norm_mean": m.get("mu_norm_mean")}
    if o:
        d |= {k: o.get(k) for k in ("action_l1", "transport_cost", "transport_cost_gaussian", "ce_accuracy", "action_l1_code_hit",
                                     "action_l1_code_miss")}
    if f:
        d["flow_loss"] = f["flow_loss"]
        d["observation_sensitivity"] = f["observation_sensitivity"]
        d["action_l1_steps"] = f["action_l1"]
        d["ce_train"], d["ce_heldout"] = f["ce_accuracy_train"], f["ce_accuracy_heldout"]
        d["code_swap"] = (f.get("code_swap") or {}).get("sensitivity")
        d["separation"] = (f.get("prior_separation") or {}).get("median")
    return d


def num(v, digits=3):
    return "–" if v is None else f"{v:.{digits}f}"


def render(raw):
    L = ["# MetaWorld MT50: priors that cannot collapse (issue 34)", "", DESIGN]
    mt10 = {a: success(raw, f"mt10/lafm_{a}_s0") for a in ("moments", "kldetached")}
    arms = ["moments", "floor", "codesample", "paper"]
    if success(raw, "lafm_kldetached_s0") is not None:  # it joined the MT50 screen (the rule below)
        arms.insert(3, "kldetached")
    screen = {a: success(raw, f"lafm_{a}_s0") for a in arms} | {"fm": success(raw, "fm_s0")}
    L += ["## Screen (policy seed 0, benchmark seed 1000, 50 tasks × 20 start states)", "",
          "| arm | success | − fm (95 % interval) | σ_k / action std (median) | transport / fm's | code-swap sensitivity | action L1 |",
          "|---|---|---|---|---|---|---|"]
    fm_t = diag(raw, "fm_s0").get("transport_cost")
    for a in ["fm"] + arms:
        name = "fm_s0" if a == "fm" else f"lafm_{a}_s0"
        d = diag(raw, name)
        t = None if a == "fm" else test(raw, f"lafm_{a}", "fm", [0], SCREEN_SEED)
        tr = d.get("transport_cost")
        L.append(f"| {a} | {num(screen[a])} | {mr.describe(t) if t else '–'} | {num(d.get('sigma_ratio_median'))} | "
                 f"{num(tr / fm_t if tr and fm_t else None, 2)} | {num(d.get('code_swap'))} | {num(d.get('action_l1'), 4)} |")
    L += ["", "One seed each: the screen only picks what is confirmed (the rule above); its intervals see start states, not seeds.", ""]
    L += ["## MT10 screen of kldetached (seed 0, 9000 steps)", "",
          f"- moments {num(mt10['moments'])}, kldetached {num(mt10['kldetached'])}."]
    arms_mt50, scr = driver.priors_screen(*[d for d in (raw.get("_out"), raw.get("_archive")) if d])
    if mt10["moments"] is not None and mt10["kldetached"] is not None:
        joined = mt10["kldetached"] > mt10["moments"] + 1e-9
        L.append(f"- By the rule, kldetached {'joins' if joined else 'does not join'} the MT50 screen.")
    L.append("")
    confirm = driver.priors_pick(scr) if scr else None
    L += ["## Confirmation (seeds 10..14, benchmark seed 2000)", ""]
    if not confirm:
        L += ["Not started: the screen is incomplete.", ""]
    else:
        L.append(f"Confirmed by the rule: {', '.join(confirm)}.")
        seeds = list(driver.PRIOR_CONFIRM_SEEDS)
        means = {}
        for a in [f"lafm_{c}" for c in confirm] + ["lafm_paper", "fm"]:
            vals = [success(raw, f"{a}_s{s}") for s in seeds]
            vals = [v for v in vals if v is not None]
            means[a] = (np.mean(vals) if vals else None, len(vals))
        L += ["", "| run | seeds in | success (mean ± std) |", "|---|---|---|"]
        for a, (m, n) in means.items():
            vals = [success(raw, f"{a}_s{s}") for s in seeds if success(raw, f"{a}_s{s}") is not None]
            L.append(f"| {a} | {n}/5 | {mr.fmt(vals)} |")
        complete = all(n == len(seeds) for _, n in means.values())
        best = max(confirm, key=lambda c: means[f"lafm_{c}"][0]) if complete else None
        # The verdict also needs every confirmation seed's diagnostics (transport cost, code swap).
        missing = [] if best is None else [f"{r}_s{s}" for r in (f"lafm_{best}", "fm") for s in seeds
                                           if diag(raw, f"{r}_s{s}").get("transport_cost") is None
                                           or (r != "fm" and diag(raw, f"{r}_s{s}").get("code_swap") is None)]
        L.append("")
        if best is None or missing:
            why = "its evaluations" if best is None else f"the diagnostics of {', '.join(missing)}"
            L += [f"The confirmation is incomplete ({why} missing): no verdict yet.", ""]
        else:
            vs_fm = test(raw, f"lafm_{best}", "fm", seeds, CONFIRM_SEED)
            vs_paper = test(raw, f"lafm_{best}", "lafm_paper", seeds, CONFIRM_SEED)
            diags = [diag(raw, f"lafm_{best}_s{s}") for s in seeds]
            fmd = [diag(raw, f"fm_s{s}") for s in seeds]
            tr_ok = all(d.get("transport_cost") and f.get("transport_cost") and d["transport_cost"] <= TRANSPORT_MAX * f["transport_cost"]
                        for d, f in zip(diags, fmd))
            swap_ok = all((d.get("code_swap") or 0) >= SWAP_MIN for d in diags)
            sig = [d.get("sigma_ratio_median") for d in diags if d.get("sigma_ratio_median") is not None]
            sig_ok = bool(sig) and min(sig) >= SIGMA_MIN
            not_beaten = vs_fm["hi"] >= 0
            L += [f"**The confirmed arm is `{best}`.**", "",
                  f"- {mr.verdict(vs_fm, best, 'FM')}: {mr.describe(vs_fm)}; task-resampling interval "
                  f"{vs_fm['task_interval']['lo'] * 100:+.1f} to {vs_fm['task_interval']['hi'] * 100:+.1f}.",
                  f"- {mr.verdict(vs_paper, best, 'LAFM paper-faithful')}: {mr.describe(vs_paper)}.",
                  f"- Still LAFM: transport cost ≤ {TRANSPORT_MAX} × FM's in every seed: {'yes' if tr_ok else 'no'}; code-swap "
                  f"sensitivity ≥ {SWAP_MIN} in every seed: {'yes' if swap_ok else 'no'}.",
                  f"- Collapse gone (median σ_k / action std ≥ {SIGMA_MIN}): {'yes' if sig_ok else 'no'} (lowest seed {num(min(sig) if sig else None)}).",
                  f"- **Target (not beaten by FM while staying LAFM): {'met' if not_beaten and tr_ok and swap_ok else 'not met'}**; "
                  f"≥ FM + 3 points, significant: {'yes' if vs_fm['lo'] > 0 and vs_fm['diff'] >= 0.03 else 'no'}.",
                  f"- Default of both presets: {'the confirmed arm (it beats the paper arm)' if vs_paper['lo'] > 0 else 'the paper settings stay (the confirmed arm does not beat the paper arm)'}"
                  f"{preset_state(best) if vs_paper['lo'] > 0 else ''}.", ""]
    L += ["## Diagnostics of every run (`lafm analyze field`, held-out frames; metrics.jsonl's last line)", "",
          "| run | flow loss τ<0.05 / 0.05–0.2 / 0.2–0.5 / 0.5–1 | obs. sensitivity τ=0 / 0.1 / 0.5 / 0.9 | L1 at 1 / 2 / 4 / 10 steps | "
          "CE train / held-out | L1 code hit / miss | code swap | μ separation | σ/std |", "|---|---|---|---|---|---|---|---|---|"]
    for name in sorted(raw["field"]):
        d = diag(raw, name)
        fl = " / ".join(num(v, 3) for _, v in d.get("flow_loss", []))
        ob = " / ".join(num(v, 3) for _, v in d.get("observation_sensitivity", []))
        l1 = " / ".join(num(v, 3) for _, v in d.get("action_l1_steps", []))
        L.append(f"| {name} | {fl} | {ob} | {l1} | {num(d.get('ce_train'))} / {num(d.get('ce_heldout'))} | "
                 f"{num(d.get('action_l1_code_hit'))} / {num(d.get('action_l1_code_miss'))} | {num(d.get('code_swap'))} | "
                 f"{num(d.get('separation'), 2)} | {num(d.get('sigma_ratio_median'))} |")
    L += ["", explain(raw), "", "## Reproduce", "",
          "`LAFM=/work/bin/lafm-196785a python3 experiments/metaworld_run.py mt50_priors --jobs 2 --threads 1` (the binary that "
          "trained every run: commit 196785a), then `sim/.venv/bin/python experiments/priors_report.py runs/mt50_priors --results docs/results`. "
          "The archive `experiments/results/mt50_priors/` holds every evaluation, offline metrics, field diagnostics, the priors' "
          "statistics and a copy of each tiny checkpoint (`checkpoints/`), so `lafm analyze field --checkpoint "
          "experiments/results/mt50_priors/checkpoints/RUN` reruns a diagnostic without retraining.", ""]
    hours = sum(j["end"] - j["start"] for j in raw["jobs"]) / 3600 if raw["jobs"] else 0
    L.append(f"Compute so far: {len(raw['jobs'])} jobs, {hours:.1f} process-hours (two 1-thread jobs at a time).")
    return "\n".join(L) + "\n"


def preset_state(arm):
    """Which presets already carry the confirmed arm (moments: `prior_fit = "moments"`)."""
    if arm != "moments":
        return ""
    fits = {}
    for p in ("tiny", "paper"):
        with open(os.path.join(HERE, "..", "crates", "lafm", "configs", "policy", f"{p}.toml"), "rb") as f:
            fits[p] = tomllib.load(f)["model"].get("prior_fit")
    todo = [p for p, v in fits.items() if v != "moments"]
    return "; applied in both presets" if not todo else "; not applied yet in " + " and ".join(
        f"{p} (prior_fit = \"{fits[p]}\")" for p in todo)


def explain(raw):
    """Which effect explains the paper arm's deficit, from the seed-0 diagnostics (both measured, not assumed):
    the point-source effect (L1 on hit codes above FM's) and the wrong-code effect (L1 on missed codes above hit)."""
    p, f = diag(raw, "lafm_paper_s0"), diag(raw, "fm_s0")
    need = [p.get("action_l1_code_hit"), p.get("action_l1_code_miss"), p.get("ce_accuracy"), f.get("action_l1")]
    if None in need:
        return "The paper arm's deficit is not decomposed yet (its seed-0 offline metrics or FM's are missing)."
    hit, miss, acc, fm = need
    point = acc * (hit - fm)
    wrong = (1 - acc) * (miss - fm)
    total = point + wrong
    share = point / total if total else 0.0
    words = ("both" if 0.25 <= share <= 0.75 else "mostly the point-source effect" if share > 0.75 else "mostly the wrong-code effect")
    return (f"**The paper arm's deficit in held-out action L1** (seed 0): {total:+.4f} over FM's {fm:.4f} = {point:+.4f} from the "
            f"frames whose code is right (L1 {hit:.4f} vs FM's: the point-source effect) + {wrong:+.4f} from the {1 - acc:.0%} "
            f"whose code is wrong (L1 {miss:.4f}): {words} ({share:.0%} point-source). L1 is an association with success, "
            "not its cause.")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out")
    ap.add_argument("--archive", default=os.path.join(HERE, "results", "mt50_priors"))
    ap.add_argument("--results", help="also copy the page and its JSON here")
    a = ap.parse_args()
    raw = collect(a.out, a.archive)
    raw["_out"], raw["_archive"] = a.out, a.archive
    md = render(raw)
    base = os.path.join(a.out, "metaworld_mt50_priors")
    with open(base + ".json", "w") as f:
        json.dump({k: v for k, v in raw.items() if not k.startswith("_")}, f, indent=1)
    with open(base + ".md", "w") as f:
        f.write(md)
    if a.results:
        os.makedirs(a.results, exist_ok=True)
        for ext in (".md", ".json"):
            shutil.copy(base + ext, a.results)
    print(md)


if __name__ == "__main__":
    main()
