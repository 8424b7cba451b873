#!/usr/bin/env python3
"""Results pages of issues 35 (multimodal demonstrations) and 36 (real-time chunking): the pre-registered
designs, and the results computed from the job graph `experiments/metaworld_run.py mm`.

    experiments/mm_report.py OUT [--archive experiments/results/mm] [--results docs/results]
        -> OUT/metaworld_mm.{md,json}, OUT/rtc_metaworld.{md,json} (and copies in --results)

Verdicts come from the numbers: the paired hierarchical bootstrap of metaworld_report (seeds per method,
start states per task shared); the interaction is bootstrapped the same way over its four groups.
"""

import argparse
import glob
import json
import os
import shutil
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(os.path.dirname(HERE), "sim"))
import metaworld_report as mr  # noqa: E402
import metaworld_run as driver  # noqa: E402

MM_DESIGN = """## Pre-registered design

Written into this page before the first policy of this study was trained. Nothing is tuned on the evaluation seeds.

- **Why.** The scripted MetaWorld experts are deterministic functions of the state, so p(A | o) is a point and
  LAFM's claim (several valid motor futures, phase-dependent variance) is never tested. These demos have it.
- **Demonstrations** (`metaworld generate --style multimodal`, benchmark seed 0, 20 successful episodes per task):
  K = 3 strategies per decision, drawn uniformly (stratified) and recorded per frame as the int64 column `style`:
  on MT10, approach via-points 10 cm left of / right of / above the straight path to the expert's first target, and
  on pick-place and peg-insert-side a second decision on the carry; on the 4 wall tasks (`reach-wall`, `push-wall`,
  `pick-place-wall`, `button-press-wall`) over the wall vs around its left or right end (push-wall and pick-place-wall
  also decide the approach). Per episode a speed factor (0.6-1.4, narrower where 0.6 would break the 200-step cap)
  and Ornstein-Uhlenbeck noise in free space (none within 5 cm of the object or goal). Measured before training
  (`sim/mm_check.json`): the strategies' chunks from the same start state are 2.5-8.5 x the noise apart; replaying
  the per-step mean of the strategies' actions fails on every wall task (left + right: 0 %, all three: 0-10 %);
  the longest episode is 189 steps, under the 200-step evaluation cap used for every comparison.
- **Arms** (the tiny preset, one 32 px camera, batch 64, `train.prior_lr_scale = 1`, each demo set trained for the
  passes over the data of MT10's 9000-step runs):
  - MT10-MM: `fm`, `lafm_moments` (LAFM with `model.prior_fit = "moments"`, issue 34's primary arm) and `lafm_style`
    (the strategy-label reference: the same LAFM trained on `style` instead of the LAM's codes, C = K = 3), 5 policy
    seeds (0..4); `lafm_paper` (paper-faithful) and `fm_lac`, 3 seeds.
  - The same 10 tasks on deterministic demos (20 per task, as MT10's): `fm` and `lafm_moments`, seeds 10..14.
  - Wall-MM: `fm`, `lafm_moments`, `lafm_style`, 5 seeds.
- **Evaluation**: benchmark seed 2000 (MT10's confirmation seed; Wall-MM: MT50's), variations 0..49 of each task (50
  episodes per task per seed), disjoint from the demos, the same start states for every arm and both demo styles;
  every policy at 1, 2, 4 and 10 Euler steps (`lafm serve --steps`). Rollout strategy metrics (`metaworld eval
  --strategies`: nearest noise-free strategy path, the fraction that follows none, switches); offline mode metrics
  (`lafm eval-offline --modes style`: 64 chunks per held-out decision point, total-variation distance from the
  demos' strategy histogram, fraction outside every strategy).
- **The questions, named in advance**: the **interaction** (LAFM − FM on MT10-MM) − (LAFM − FM on deterministic
  demos), LAFM = `lafm_moments`, with its 95 % interval from a bootstrap that resamples the seeds of each of the four
  groups and the start states per task (shared), per Euler-step count; and **LAFM − FM on Wall-MM** (the paired
  hierarchical bootstrap). Target: LAFM ≥ FM + 3 points on Wall-MM and a positive interaction, significant.
- **Pictures and videos of the strategies** (noise-free, start state 0; `metaworld mm-videos --tasks mt10,wall`): the
  hand paths from above and the side per task, e.g. [reach-wall](metaworld_mm_strategies/reach-wall-v3_paths.png),
  [pick-place-wall](metaworld_mm_strategies/pick-place-wall-v3_paths.png), and one mp4 per strategy in
  [metaworld_mm_strategies/](metaworld_mm_strategies/).
- **Steering**: `lafm_style` seeds 0..2 evaluated with `--code k` for k = 0, 1, 2 (20 episodes per task): the
  confusion table of commanded code vs executed strategy.
- **Amendment: steering through the decoder** (written 2026-12-24, after the steering result below and before any
  of its policies trained; it is not part of the named questions). `lafm_style` cannot be steered: its
  moment-fitted priors are almost one point (*What the codes do*) and LAFM's decoder does not see the code; it also
  trained with the default `model.code_train = "argmax"`, so its training prior was the classifier's pick (42 %
  right), not the recorded strategy. The amendment asks whether the strategy code steers once it reaches the
  decoder: `fm_lac_style_label`, FM+LAC trained on `style` (C = 3) with `model.code_train = "label"` (the decoder is
  conditioned on the recorded strategy in training), MT10-MM, seeds 0..2, the same training length; evaluated with
  `--code k`, k = 0, 1, 2 (20 episodes per task, 10 Euler steps) and unsteered at 10 steps (50 episodes per task,
  descriptive). Its rule: the code steers if, for every k, strategy k is the nearest approach strategy (no distance
  limit; chance 1/3) in more than half of the episodes commanded k; the calibrated-distance table is reported
  beside it. A positive answer is about FM+LAC's conditioning, not LAFM's prior.
"""

RTC_DESIGN = """## Pre-registered design

Written into this page before the first policy it evaluates was trained.

- **Policies**: MT10-MM's `fm` and `lafm_moments`, seeds 0..2 (`docs/results/metaworld_mm.md`), 10 Euler steps.
- **Protocol**: benchmark seed 2000, 50 episodes per task per seed, the MT10-MM start states; latency simulated in
  control steps (deterministic, independent of this machine's speed): each cycle the policy is queried, D actions of
  the old chunk run during "inference", then the new chunk from its index D; S actions per cycle.
  - `sync`: the simulator waits, S = 5 (the upper bound, D = 0).
  - `naive` and `rtc` at D = 2 and D = 4 with S = 5; at D = 4 also `rtc` without the Jacobian (`--rtc-jacobian false`)
    and S = H − D = 6 for `naive` and `rtc`. RTC: `lafm serve --rtc --rtc-beta 5 --rtc-schedule exp`.
- **Per cell**: success rate, and smoothness: mean ‖a_t − a_{t−1}‖ at chunk switches against within chunks.
- **The test, named in advance**: `rtc` vs `naive` at each D > 0, the paired hierarchical bootstrap. Target: at
  D ≥ 2 rtc beats naive beyond noise, stays within noise of sync, and its switch discontinuity is at most half of
  naive's.
- **Added on 2026-12-24, before the first of these evaluations ran**: the test pools both runs' 6 policies (RTC is
  the same sampler for either) and, as both cells of a test run the same policies, each bootstrap draw resamples the
  policies once for both cells (per run in the same way, in brackets); the switch discontinuity is the pooled mean
  ‖a_t − a_{t−1}‖ at switches. The trajectory figure shows the first switch of episode 0 of the first task of seed 0's
  `fm`, naive vs rtc at D = 4 (`metaworld eval --trace 2` in those two cells).
"""


def load(p):
    with open(p) as f:
        return json.load(f)


def files(dirs, pattern):
    found = {}
    for d in reversed([d for d in dirs if d]):
        for f in glob.glob(os.path.join(d, pattern)):
            found[os.path.relpath(f, d)] = f
    return found


def collect(out, archive):
    raw = {"evals": {}, "offline": {}, "rtc": {}, "field": {}}
    for prefix in ("mt10mm", "det", "wallmm"):
        for kind in ("evals", "offline", "rtc"):
            for rel, f in files([out, archive], f"{prefix}/{kind}/*.json").items():
                raw[kind][f"{prefix}/{os.path.basename(f)[:-5]}"] = load(f)
        for rel, f in files([out, archive], f"{prefix}/field/*/field.json").items():
            raw["field"][f"{prefix}/{os.path.basename(os.path.dirname(f))}"] = load(f)[0]
    return raw


def field_table(raw):
    """`lafm analyze field` per run group with codes (mean over seeds): held-out code accuracy, code-swap
    sensitivity and output change, prior separation."""
    L = []
    for study, key, seeds in ARMS + [("det", "lafm_moments", range(10, 15))]:
        fs = [raw["field"][f"{study}/{key}_s{s}"] for s in seeds if f"{study}/{key}_s{s}" in raw.get("field", {})]
        fs = [f for f in fs if f.get("code_swap")]
        if not fs:
            continue
        sep = [f["prior_separation"]["median"] for f in fs if f.get("prior_separation")]
        L.append(f"| {study} | {key} | {len(fs)} | {mr.fmt([f['ce_accuracy_heldout'] for f in fs], 2)} | "
                 f"{mr.fmt([f['code_swap']['sensitivity'] for f in fs], 3)} | {mr.fmt([f['code_swap']['output_change'] for f in fs], 3)} | "
                 f"{mr.fmt(sep, 3) if sep else '–'} |")
    if not L:
        return []
    return ["", "### What the codes do (`lafm analyze field`, 1024 held-out frames per run)", "",
            "Held-out accuracy of the predicted code; code swap: L1 with a wrong code minus with the predicted one "
            "(sensitivity) and how far the sampled chunk moves (output change); prior separation: median ‖μ_j − μ_k‖ / σ "
            "over code pairs (LAFM only). Mean ± sd over seeds.", "",
            "| demos | run | seeds | code accuracy | code-swap sensitivity | output change | prior separation |",
            "|---|---|---|---|---|---|---|"] + L


def nmi(a, b):
    """Normalised mutual information of two label arrays (arithmetic-mean normalisation, as sklearn's default)."""
    a, b = np.asarray(a), np.asarray(b)
    _, ai = np.unique(a, return_inverse=True)
    _, bi = np.unique(b, return_inverse=True)
    joint = np.zeros((ai.max() + 1, bi.max() + 1))
    np.add.at(joint, (ai, bi), 1)
    p = joint / joint.sum()
    pa, pb = p.sum(1), p.sum(0)
    nz = p > 0
    mi = float((p[nz] * np.log(p[nz] / np.outer(pa, pb)[nz])).sum())
    h = lambda q: float(-(q[q > 0] * np.log(q[q > 0])).sum())
    denom = (h(pa) + h(pb)) / 2
    return mi / denom if denom > 0 else 0.0


def lam_nmi(out):
    """Per demo set with strategies: NMI of the LAM's code with `style`, over every frame and over each episode's
    first frame (the decision the observation cannot predict), overall and per task."""
    import pyarrow.parquet as pq
    res = {}
    for study in ("mt10mm", "wallmm"):
        files = sorted(glob.glob(os.path.join(out, study, "labelled", "data", "*", "*.parquet")))
        if not files:
            continue
        t = pq.read_table(files, columns=["latent_action", "style", "task_index", "frame_index"]).to_pydict()
        code, style, task, frame = (np.array(t[k]).reshape(-1) for k in ("latent_action", "style", "task_index", "frame_index"))
        first = frame == 0
        tasks = pq.read_table(os.path.join(out, study, "labelled", "meta", "tasks.parquet")).to_pydict()
        text = next(v for k, v in tasks.items() if k != "task_index")  # the instruction (pandas' index column)
        names = dict(zip(tasks["task_index"], text))
        per_task = {names.get(int(i), str(int(i))): round(nmi(code[task == i], style[task == i]), 3) for i in np.unique(task)}
        res[study] = {"frames": int(len(code)), "all_frames": round(nmi(code, style), 3), "first_frames": round(nmi(code[first], style[first]), 3),
                      "per_task": per_task}
    return res


def steering(raw, run):
    """Run group `run`'s commanded code k -> which approach strategy the rollout's hand followed (the first
    decision's name), summed over tasks and seeds; and how often every decision followed strategy k."""
    import lafm_sim.multimodal as mm
    names = list(mm.OFFSET_NAMES)
    table = {}
    for k in range(3):
        counts, total, every, seeds, success = {n: 0 for n in names + ["none"]}, 0, 0, [], []
        nearest = {n: 0 for n in names}
        for key, ev in raw["evals"].items():
            if not (key.startswith(f"mt10mm/{run}_s") and key.endswith(f"_code{k}")):
                continue
            seeds.append(int(key[len(f"mt10mm/{run}_s"):-len(f"_code{k}")]))
            success.append(ev["mean_success_rate"])
            for task in ev["tasks"].values():
                for label, c in task.get("strategies", {}).get("histogram", {}).items():
                    parts = label.split("/")
                    counts[parts[0] if parts[0] in counts else "none"] += c
                    every += c * all(x == names[k] for x in parts)
                    total += c
                for ep in task.get("episodes", []):
                    if "strategy" in ep:
                        nearest[ep["strategy"].split("/")[0]] += 1
        if total:
            n = sum(nearest.values())
            table[names[k]] = {"episodes": total, "seeds": sorted(seeds), "success": round(float(np.mean(success)), 3), "fractions": {n: round(c / total, 3) for n, c in counts.items()},
                               "every_decision": round(every / total, 3),
                               "nearest": {x: round(c / n, 3) for x, c in nearest.items()} if n else None}
    return table


def target_lines(met):
    """The target, worded from the tests: {steps: [interaction positive, Wall-MM >= +3 points and significant]}
    (None: that test has no result yet)."""
    if not met:
        return []
    both = [k for k, (i, w) in met.items() if i and w]
    part = {what: [k for k, m in met.items() if m[j]] for j, what in enumerate(("the interaction", "Wall-MM"))}
    pending = [k for k in driver.MM_STEPS if k not in met or None in met[k]]
    line = (f"- **Target** (LAFM ≥ FM + 3 points on Wall-MM and a positive interaction, significant): "
            + (f"met at {', '.join(map(str, both))} Euler step(s)" if both else "not met at any step count tested"))
    extra = [f"{what} alone at {', '.join(map(str, ks))}" for what, ks in part.items() if ks and set(ks) - set(both)]
    if extra:
        line += f" ({'; '.join(extra)})"
    if pending:
        line += f"; pending at {', '.join(map(str, pending))} step(s)"
    return ["", line + "."]


def steering_lines(run, table):
    """The commanded-code tables of `run`; the amendment's rule (fixed before its runs) decides its verdict."""
    if not table:
        return []
    amendment = run != "lafm_style"
    L = ["", f"### Steering by code (`{run}` seeds 0..2, `metaworld eval --code k`, 20 episodes per task"
         + (", the amendment)" if amendment else ")"), "",
         "Fraction of episodes whose hand followed each approach strategy (nearest noise-free path; `none`: beyond the "
         "calibrated distance); last column: every decision of the episode took strategy k.", "",
         "| commanded | episodes | left | right | above | none | every decision k |", "|---|---|---|---|---|---|---|"]
    for k, r in table.items():
        f = r["fractions"]
        L.append(f"| {k} | {r['episodes']} | {f['left']:.2f} | {f['right']:.2f} | {f['above']:.2f} | {f['none']:.2f} | {r['every_decision']:.2f} |")
    hits = [r["fractions"][k] for k, r in table.items()]
    L += ["", f"- Commanding code k yields strategy k in {min(hits) * 100:.0f}-{max(hits) * 100:.0f} % of episodes "
          f"({'most' if min(hits) > 0.5 else 'not most'} episodes for every k).",
          "- Success while commanded (mean over seeds): " + ", ".join(f"{k} {r['success']:.3f}" for k, r in table.items()) + "."]
    near = {k: r["nearest"] for k, r in table.items() if r.get("nearest")}
    if near:
        L += ["", ("The amendment's rule" if amendment else "Added after the design, descriptive only (most rollouts follow no "
                   "strategy within the calibrated distance, see *Modes*)") + ": the approach strategy whose noise-free path is "
              "nearest, with no distance limit (chance: 1/3).", "", "| commanded | left | right | above |", "|---|---|---|---|"]
        L += [f"| {k} | {f['left']:.2f} | {f['right']:.2f} | {f['above']:.2f} |" for k, f in near.items()]
        hits = [f[k] for k, f in near.items()]
        L += ["", f"- Nearest to strategy k when commanding code k: {min(hits) * 100:.0f}-{max(hits) * 100:.0f} % of episodes."]
        if amendment:
            complete = len(near) == 3 and all(r["seeds"] == list(driver.MM_FEW) for r in table.values())
            L.append(f"- By the amendment's rule (more than half for every k), the code {'steers' if min(hits) > 0.5 else 'does not steer'} "
                     f"`{run}`{'' if complete else ' (not every code and seed evaluated yet)'}.")
    return L


def group(raw, study, key, seeds, k):
    """{seed: eval} of run group `key` (e.g. lafm_moments) of `study` at k Euler steps."""
    return {s: raw["evals"][f"{study}/{key}_s{s}_k{k}"] for s in seeds if f"{study}/{key}_s{s}_k{k}" in raw["evals"]}


def interaction(a1, b1, a0, b0, iterations=mr.B, seed=0):
    """(a1 − b1) − (a0 − b0) over [seeds, tasks, states] arrays sharing tasks and start states; 95 % interval."""
    A1, B1, A0, B0 = (np.stack(x) for x in (a1, b1, a0, b0))
    rng = np.random.default_rng(seed)
    t, v = A1.shape[1:]
    tasks = np.arange(t)[None, :, None]
    diffs = np.empty(iterations)
    for i in range(iterations):
        cols = rng.integers(0, v, (1, t, v))
        m = [X[rng.integers(0, len(X), len(X))][:, tasks[0], cols[0]].mean() for X in (A1, B1, A0, B0)]
        diffs[i] = (m[0] - m[1]) - (m[2] - m[3])
    d = (A1.mean() - B1.mean()) - (A0.mean() - B0.mean())
    lo, hi = np.quantile(diffs, [mr.ALPHA / 2, 1 - mr.ALPHA / 2])
    return {"diff": float(d), "lo": float(lo), "hi": float(hi)}


def render_mm(raw):
    L = ["# Multimodal demonstrations: LAFM vs FM where averaging fails (issue 35)", "", MM_DESIGN]
    done = len([k for k in raw["evals"] if k.startswith(("mt10mm/", "det/", "wallmm/"))])
    L += ["## Results", "", f"{done} evaluations in."]
    rows = []
    for study, key, seeds in [("mt10mm", "fm", driver.MM_SEEDS), ("mt10mm", "lafm_moments", driver.MM_SEEDS), ("mt10mm", "lafm_style", driver.MM_SEEDS),
                              ("mt10mm", "lafm_paper", driver.MM_FEW), ("mt10mm", "fm_lac", driver.MM_FEW),
                              ("mt10mm", "fm_lac_style_label", driver.MM_FEW), ("det", "fm", range(10, 15)),
                              ("det", "lafm_moments", range(10, 15)), ("wallmm", "fm", driver.MM_SEEDS), ("wallmm", "lafm_moments", driver.MM_SEEDS),
                              ("wallmm", "lafm_style", driver.MM_SEEDS)]:
        cells = []
        for k in driver.MM_STEPS:
            g = group(raw, study, key, seeds, k)
            cells.append(mr.fmt([e["mean_success_rate"] for e in g.values()]) + f" ({len(g)})" if g else "–")
        rows.append(f"| {study} | {key} | " + " | ".join(cells) + " |")
    L += ["", "| demos | run | 1 step | 2 steps | 4 steps | 10 steps |", "|---|---|---|---|---|---|"] + rows + [""]
    met = {}  # Euler steps -> (interaction positive, Wall-MM >= +3 points and significant)
    for k in driver.MM_STEPS:
        parts = [group(raw, "mt10mm", "lafm_moments", driver.MM_SEEDS, k), group(raw, "mt10mm", "fm", driver.MM_SEEDS, k),
                 group(raw, "det", "lafm_moments", range(10, 15), k), group(raw, "det", "fm", range(10, 15), k)]
        if all(len(p) >= mr.MIN_SEEDS for p in parts):
            tasks = list(next(iter(parts[0].values()))["tasks"])
            arrs = [list(mr.successes(p, tasks).values()) for p in parts]
            it = interaction(*arrs)
            word = "positive" if it["lo"] > 0 else "negative" if it["hi"] < 0 else "within noise"
            met[k] = [it["lo"] > 0, None]
            L.append(f"- Interaction at {k} step(s): {it['diff'] * 100:+.1f} points (95 % interval {it['lo'] * 100:+.1f} to {it['hi'] * 100:+.1f}): {word}.")
            for demos, (a, b) in (("MT10-MM", arrs[:2]), ("deterministic demos", arrs[2:])):
                t = mr.paired_bootstrap(a, b)
                L.append(f"  - {demos}: {mr.verdict(t, 'LAFM', 'FM')}: {mr.describe(t)}.")
        a, b = group(raw, "wallmm", "lafm_moments", driver.MM_SEEDS, k), group(raw, "wallmm", "fm", driver.MM_SEEDS, k)
        if len(a) >= mr.MIN_SEEDS and len(b) >= mr.MIN_SEEDS:
            tasks = list(next(iter(a.values()))["tasks"])
            t = mr.paired_bootstrap(list(mr.successes(a, tasks).values()), list(mr.successes(b, tasks).values()))
            L.append(f"- Wall-MM at {k} step(s): {mr.verdict(t, 'LAFM', 'FM')}: {mr.describe(t)}.")
            met.setdefault(k, [None, None])[1] = t["lo"] > 0 and t["diff"] >= 0.03
    L += target_lines(met) + mode_tables(raw) + per_task_table(raw) + field_table(raw)
    for run, table in raw.get("steering", {}).items():
        L += steering_lines(run, table)
    if raw.get("nmi"):
        L += ["", "### The LAM's codes and the strategies", "",
              "Normalised mutual information of the LAM's label with `style` (0: independent; 1: the same partition).", "",
              "| demos | frames | NMI, all frames | NMI, first frames | all frames, per task (min-max) |", "|---|---|---|---|---|"]
        for study, r in raw["nmi"].items():
            per = list(r["per_task"].values())
            L.append(f"| {study} | {r['frames']} | {r['all_frames']:.3f} | {r['first_frames']:.3f} | {min(per):.3f}-{max(per):.3f} |")
    L += compute_lines([j for j in raw.get("jobs", []) if not j["job"].startswith("mt10mm/rtc ")], raw)
    L += ["", "Reproduce: `LAFM=BIN python3 experiments/metaworld_run.py mm --jobs 2 --threads 1`, then "
          "`sim/.venv/bin/python experiments/mm_report.py runs/mm --results docs/results`.", ""]
    return "\n".join(L) + "\n"


ARMS = [("mt10mm", "fm", driver.MM_SEEDS), ("mt10mm", "lafm_moments", driver.MM_SEEDS), ("mt10mm", "lafm_style", driver.MM_SEEDS),
        ("mt10mm", "lafm_paper", driver.MM_FEW), ("mt10mm", "fm_lac", driver.MM_FEW), ("mt10mm", "fm_lac_style_label", driver.MM_FEW),
        ("wallmm", "fm", driver.MM_SEEDS),
        ("wallmm", "lafm_moments", driver.MM_SEEDS), ("wallmm", "lafm_style", driver.MM_SEEDS)]


def mode_tables(raw):
    """Offline mode metrics (TV distance, averaging fraction) at each decision kind and the rollouts' strategy metrics."""
    L = ["", "### Modes", "", "Offline (`lafm eval-offline --modes style`, 64 chunks per held-out decision point): total-variation "
         "distance of the sampled strategies from the demos' and the fraction of chunks outside every strategy (the "
         "held-out demos' own fraction in brackets), at episode start (kind 0) and the first strategy change (kind 1); "
         "rollouts (`metaworld eval --strategies`, the same step count): fraction of episodes following no strategy, mean switches, "
         "and (added after the design, descriptive only) the median over successful episodes of the hand path's distance to its "
         "nearest strategy over the task's threshold (the demos' own 95th percentile: 1).", "",
         "| demos | run | steps | TV, start | outside, start | TV, change | outside, change | rollouts: none | switches | distance / threshold |",
         "|---|---|---|---|---|---|---|---|---|---|"]
    any_row = False
    for study, key, seeds in ARMS:
        for k in driver.MM_STEPS:
            offs = [raw["offline"].get(f"{study}/{key}_s{s}_k{k}") for s in seeds]
            offs = [o for o in offs if o and o.get("modes")]
            evs = list(group(raw, study, key, seeds, k).values())
            if not offs and not evs:
                continue
            any_row = True
            cells = []
            for kind in (0, 1):
                ms = [m for o in offs for m in o["modes"] if m["kind"] == kind]
                cells += [mr.fmt([m["tv_distance"] for m in ms], 2) if ms else "–",
                          (mr.fmt([m["averaging"] for m in ms], 2) + f" [{np.mean([m['averaging_demos'] for m in ms]):.2f}]") if ms else "–"]
            st = [t["strategies"] for e in evs for t in e["tasks"].values() if "strategies" in t]
            cells += [f"{np.mean([x['follows_no_strategy'] for x in st]):.2f}" if st else "–",
                      f"{np.mean([x['mean_switches'] for x in st]):.2f}" if st else "–"]
            ratios = [ep["strategy_distance"] / t["strategies"]["threshold"] for e in evs for t in e["tasks"].values()
                      if t.get("strategies", {}).get("threshold") for ep in t.get("episodes", []) if ep["success"] and "strategy_distance" in ep]
            cells.append(f"{np.median(ratios):.2f}" if ratios else "–")
            L.append(f"| {study} | {key} | {k} | " + " | ".join(cells) + " |")
    return L if any_row else []


def per_task_table(raw):
    """Per task and run, mean over seeds at 1 / 2 / 4 / 10 Euler steps: success, and on multimodal demos the
    rollouts' fraction that follows no strategy."""
    L = []
    steps = " / ".join(str(k) for k in driver.MM_STEPS)
    for study in ("mt10mm", "det", "wallmm"):
        evs = {x: {k: list(group(raw, study, x, range(15), k).values()) for k in driver.MM_STEPS} for x in ("fm", "lafm_moments", "lafm_style")}
        evs = {x: g for x, g in evs.items() if any(g.values())}
        if not evs:
            continue
        tasks = sorted({t for g in evs.values() for es in g.values() for e in es for t in e["tasks"]})

        def cell(x, t, value):
            ms = [[value(e["tasks"][t]) for e in evs[x][k] if t in e["tasks"] and value(e["tasks"][t]) is not None] for k in driver.MM_STEPS]
            return " / ".join(f"{np.mean(m):.2f}" if m else "–" for m in ms)

        metrics = [("success", lambda r: r["success_rate"])]
        if any("strategies" in r for g in evs.values() for es in g.values() for e in es for r in e["tasks"].values()):
            metrics.append(("rollouts following no strategy", lambda r: r.get("strategies", {}).get("follows_no_strategy")))
        for what, value in metrics:
            L += ["", f"### Per task, {study}: {what} at {steps} Euler steps (mean over seeds)", "",
                  "| task | " + " | ".join(evs) + " |", "|---|" + "---|" * len(evs)]
            L += [f"| {t} | " + " | ".join(cell(x, t, value) for x in evs) + " |" for t in tasks]
    return L


RTC_KEYS = ("fm", "lafm_moments")
RTC_TESTS = [("D = 2", "rtc_d2", "naive_d2"), ("D = 4", "rtc_d4", "naive_d4"), ("D = 4, S = 6", "rtc_d4_s6", "naive_d4_s6")]
RTC_FIGURES = "rtc_metaworld_figures"


def rtc_policies(raw, cell, keys=RTC_KEYS):
    """{(run, seed): eval} of one RTC cell."""
    return {(k, s): raw["rtc"][f"mt10mm/{k}_s{s}_{cell}"] for k in keys for s in driver.MM_FEW if f"mt10mm/{k}_s{s}_{cell}" in raw["rtc"]}


def paired_same(a, b, iterations=mr.B, seed=0):
    """a - b over [T, V] 0/1 arrays of the same policies (a[i] and b[i]: one policy in two cells) on the same start
    states: each draw resamples the policies and, per task, the start states, both shared by a and b; 95 % interval."""
    A, Bm = np.stack(a), np.stack(b)
    p, t, v = A.shape
    rng = np.random.default_rng(seed)
    tasks = np.arange(t)[None, None, :, None]
    diffs = []
    for start in range(0, iterations, 250):
        n = min(250, iterations - start)
        pol = rng.integers(0, p, (n, p, 1, 1))
        cols = rng.integers(0, v, (n, 1, t, v))
        diffs.append((A[pol, tasks, cols] - Bm[pol, tasks, cols]).mean(axis=(1, 2, 3)))
    diffs = np.concatenate(diffs)
    lo, hi = np.quantile(diffs, [mr.ALPHA / 2, 1 - mr.ALPHA / 2])
    pv = min(1.0, 2 * min((diffs <= 0).mean(), (diffs >= 0).mean()))
    return {"diff": float(A.mean() - Bm.mean()), "lo": float(lo), "hi": float(hi), "p": float(pv), "seeds_a": p, "seeds_b": p, "tasks": t, "states": v}


def rtc_test(raw, a, b, keys=RTC_KEYS):
    """Cell a vs cell b over the policies evaluated in both (paired_same), or None below mr.MIN_SEEDS policies."""
    pa, pb = rtc_policies(raw, a, keys), rtc_policies(raw, b, keys)
    common = [k for k in pa if k in pb]
    if len(common) < mr.MIN_SEEDS:
        return None
    tasks = list(pa[common[0]]["tasks"])
    for k in common:
        if mr.start_states(pa[k], tasks) != mr.start_states(pb[k], tasks):
            raise ValueError(f"{k[0]} seed {k[1]}: cells {a} and {b} were evaluated from different start states")
    sa, sb = mr.successes(pa, tasks), mr.successes(pb, tasks)
    return paired_same([sa[k] for k in common], [sb[k] for k in common])


def switch_delta(evs):
    """Pooled mean ||a_t - a_(t-1)|| at chunk switches and within chunks over the tasks of several evaluations."""
    from lafm_sim import chunking
    recs = [t["smoothness"] for ev in evs for t in ev["tasks"].values() if "smoothness" in t]
    return chunking.pooled(recs) if recs else None


def discontinuity(raw, a, b, keys=RTC_KEYS):
    """Switch jump of cell a over cell b's: pooled over their common policies, and per policy (min, max)."""
    pa, pb = rtc_policies(raw, a, keys), rtc_policies(raw, b, keys)
    common = [k for k in pa if k in pb]
    ratio = lambda x, y: switch_delta(x)["switch_delta"] / switch_delta(y)["switch_delta"]
    if not common:
        return None
    per = [ratio([pa[k]], [pb[k]]) for k in common]
    return {"pooled": ratio([pa[k] for k in common], [pb[k] for k in common]), "min": min(per), "max": max(per), "policies": len(common)}


def rtc_results(raw):
    """The page's tests: per RTC_TESTS label, rtc vs naive (pooled and per run), vs sync and the switch-jump ratio;
    and the Jacobian vs the identity at D = 4."""
    out = {"tests": {}}
    for label, a, b in RTC_TESTS:
        t = rtc_test(raw, a, b)
        if t is not None:
            out["tests"][label] = {"cells": [a, b], "test": t, "per_run": {k: rtc_test(raw, a, b, (k,)) for k in RTC_KEYS},
                                   "vs_sync": rtc_test(raw, a, "sync"), "jump": discontinuity(raw, a, b)}
    jac = rtc_test(raw, "rtc_d4", "rtcid_d4")
    if jac:
        out["jacobian"] = {"test": jac, "jump": discontinuity(raw, "rtc_d4", "rtcid_d4")}
    return out


def render_rtc(raw, figures=None):
    """The RTC page; `figures`: what rtc_figures() drew ({"folder", "switch_task"}), None for none."""
    L = ["# Real-time chunking in MetaWorld with simulated latency (issue 36)", "", RTC_DESIGN, "## Results", ""]
    planned = len(RTC_KEYS) * len(driver.MM_FEW) * len(driver.RTC_CELLS)
    L += [f"{len(raw['rtc'])} of {planned} evaluations in.", "", "Success rate (mean ± sd over seeds, seeds in brackets):", ""]
    cells = [c[0] for c in driver.RTC_CELLS]
    L += ["| run | " + " | ".join(cells) + " |", "|---|" + "---|" * len(cells)]
    for key in RTC_KEYS:
        vals = [[v["mean_success_rate"] for v in rtc_policies(raw, c, (key,)).values()] for c in cells]
        L.append(f"| {key} | " + " | ".join(mr.fmt(v) + f" ({len(v)})" if v else "–" for v in vals) + " |")
    L += ["", "Smoothness: mean ‖a_t − a_{t−1}‖ of the executed (clipped) actions at chunk switches / within chunks, pooled "
          "over tasks, episodes and seeds:", "", "| run | " + " | ".join(cells) + " |", "|---|" + "---|" * len(cells)]
    for key in RTC_KEYS:
        sm = [switch_delta(list(rtc_policies(raw, c, (key,)).values())) for c in cells]
        L.append(f"| {key} | " + " | ".join(f"{x['switch_delta']:.3f} / {x['within_delta']:.3f}" if x and x["switch_delta"] is not None else "–"
                                           for x in sm) + " |")
    L += ["", "### The test named in advance: rtc vs naive", "",
          "Paired over the same policies (FM and LAFM `moments`, seeds 0..2: 6 policies) and start states; each bootstrap draw "
          "resamples the policies and, per task, the start states, shared by both cells (10000 draws)."]
    res, verdicts = rtc_results(raw), []
    for label, a, b in RTC_TESTS:
        r = res["tests"].get(label)
        if r is None:
            L.append(f"- {label}: not enough policies in both cells yet.")
            continue
        t, sync, d = r["test"], r["vs_sync"], r["jump"]
        L.append(f"- {label}: {mr.verdict(t, a, b)}: {mr.describe(t)}; "
                 + "; ".join(f"{k}: {mr.describe(x)}" for k, x in r["per_run"].items() if x) + ".")
        verdicts.append({"label": label, "beats": t["lo"] > 0, "sync": None if sync is None else sync["hi"] >= 0, "half": d["pooled"] <= 0.5})
        if sync:
            L.append(f"  - {a} vs sync: {mr.verdict(sync, a, 'sync')}: {mr.describe(sync)}.")
        L.append(f"  - Switch jump of {a} over {b}'s: {d['pooled']:.2f} pooled (per policy {d['min']:.2f}-{d['max']:.2f}).")
    if res.get("jacobian"):
        jac, d = res["jacobian"]["test"], res["jacobian"]["jump"]
        L.append(f"- The Jacobian at D = 4: rtc (vector-Jacobian product) vs rtcid (identity, as LeRobot): "
                 f"{mr.verdict(jac, 'rtc_d4', 'rtcid_d4')}: {mr.describe(jac)}; switch jump ratio {d['pooled']:.2f}.")
    if verdicts:
        done = len(verdicts) == len(RTC_TESTS) and all(v["sync"] is not None for v in verdicts)
        met = done and all(v["beats"] and v["sync"] and v["half"] for v in verdicts)
        L += ["", "Target (at every D ≥ 2 rtc beats naive beyond noise, is within noise of sync or better, and its switch jump is at most "
              "half of naive's): " + ("not all cells are in yet" if not done else "met" if met else "not met") + " — "
              + "; ".join(f"{v['label']}: {'beats' if v['beats'] else 'does not beat'} naive, "
                          f"{'unknown vs' if v['sync'] is None else 'within noise of or above' if v['sync'] else 'below'} sync, "
                          f"jump {'at most' if v['half'] else 'more than'} half" for v in verdicts) + "."]
    L += rtc_per_task(raw)
    if figures:
        L += ["", f"![success vs latency]({RTC_FIGURES}/success.png)", "",
              "Success vs the simulated latency D (S = 5; sync: D = 0; markers: the D = 4 variants); mean ± sd over seeds.", ""]
        if figures["switch_task"]:
            L += [f"![a switch, naive vs rtc]({RTC_FIGURES}/switch.png)", "",
                  f"Executed actions around the first chunk switch of episode 0 of the first task ({figures['switch_task']}), `fm` seed 0, "
                  "naive vs rtc at D = 4 (the rule was fixed before the traces existed; vertical lines: switches).", ""]
    L += compute_lines([j for j in raw.get("jobs", []) if j["job"].startswith("mt10mm/rtc ")], raw)
    L += ["", "Reproduce: as docs/results/metaworld_mm.md (the `mt10mm/rtc` jobs of the same graph).", ""]
    return "\n".join(L) + "\n"


def rtc_per_task(raw, cells=("sync", "naive_d2", "rtc_d2", "naive_d4", "rtc_d4")):
    """Per task, over every policy: success per cell and rtc's episode-length change against naive (descriptive)."""
    evs = {c: list(rtc_policies(raw, c).values()) for c in cells}
    if not all(evs.values()):
        return []
    mean = lambda c, t, k: np.mean([e["tasks"][t][k] for e in evs[c]])
    L = ["", "Per task (added after the results, descriptive only): success over the policies of each cell, and how many "
         "steps longer rtc's episodes are than naive's.", "",
         "| task | " + " | ".join(cells) + " | length rtc − naive, D = 2 / 4 |", "|---|" + "---|" * (len(cells) + 1)]
    for t in evs[cells[0]][0]["tasks"]:
        lengths = " / ".join(f"{mean(f'rtc_d{d}', t, 'mean_length') - mean(f'naive_d{d}', t, 'mean_length'):+.1f}" for d in (2, 4))
        L.append(f"| {t} | " + " | ".join(f"{mean(c, t, 'success_rate'):.2f}" for c in cells) + f" | {lengths} |")
    return L


def rtc_figures(raw, folder):
    """success.png (success vs D per mode, per run) and, once traces exist, switch.png (naive vs rtc at D = 4).
    Returns None (no results yet) or {"folder", "switch_task": the switch figure's task or None}."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    if not raw["rtc"]:
        return None
    os.makedirs(folder, exist_ok=True)
    mean_sd = lambda c, k: (lambda v: (np.mean(v), np.std(v, ddof=1) if len(v) > 1 else 0.0) if v else (np.nan, 0.0))(
        [e["mean_success_rate"] for e in rtc_policies(raw, c, (k,)).values()])
    fig, axes = plt.subplots(1, len(RTC_KEYS), figsize=(4.5 * len(RTC_KEYS), 3.4), sharey=True)
    for ax, key in zip(axes, RTC_KEYS):
        m, sd = mean_sd("sync", key)
        ax.axhline(m, color="black", ls="--", lw=1)
        ax.errorbar([0], [m], [sd], color="black", marker="D", capsize=3, label="sync (D = 0), S = 5")
        for mode, color in (("naive", "tab:red"), ("rtc", "tab:blue")):
            ms = [mean_sd(f"{mode}_d{d}", key) for d in (2, 4)]
            ax.errorbar([2, 4], [x[0] for x in ms], [x[1] for x in ms], color=color, marker="o", capsize=3, label=f"{mode}, S = 5")
            m6, sd6 = mean_sd(f"{mode}_d4_s6", key)
            ax.errorbar([4.15], [m6], [sd6], color=color, marker="s", capsize=3, ls="none", label=f"{mode}, S = 6")
        m, sd = mean_sd("rtcid_d4", key)
        ax.errorbar([3.85], [m], [sd], color="tab:green", marker="^", capsize=3, ls="none", label="rtc, identity Jacobian")
        ax.set(title=key, xlabel="latency D (control steps)", xticks=[0, 2, 4], xlim=(-0.5, 4.6))
    axes[0].set_ylabel("success rate")
    axes[-1].legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    fig.savefig(os.path.join(folder, "success.png"), dpi=110)
    plt.close(fig)
    traces = [rtc_policies(raw, c, (RTC_KEYS[0],)).get((RTC_KEYS[0], 0)) for c in ("naive_d4", "rtc_d4")]
    task = next((t for t in traces[0]["tasks"] if all("trace" in tr["tasks"][t]["episodes"][0] for tr in traces)), None) if all(traces) else None
    if task is None:
        return {"folder": folder, "switch_task": None}
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.2), sharey=True)
    for ax, tr, mode in zip(axes, traces, ("naive", "rtc")):
        t = tr["tasks"][task]["episodes"][0]["trace"]
        a, sw = np.array(t["actions"]), [i for i, x in enumerate(t["switch"]) if x and i > 0]
        if not sw:
            continue
        lo, hi = max(0, sw[0] - 8), min(len(a), sw[0] + 12)
        for d, name in enumerate(("x", "y", "z", "gripper")):
            ax.plot(range(lo, hi), a[lo:hi, d], marker=".", label=name)
        for i in sw:
            if lo <= i < hi:
                ax.axvline(i - 0.5, color="grey", lw=0.8)
        ax.set(title=f"{mode}, D = 4, S = 5: {task}", xlabel="control step")
    axes[0].set_ylabel("action")
    axes[1].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(folder, "switch.png"), dpi=110)
    plt.close(fig)
    return {"folder": folder, "switch_task": task}


def compute_lines(jobs, raw):
    """Compute and versions of a page's jobs (from the job log)."""
    L = []
    ok = [j for j in jobs if j.get("rc") == 0]
    if ok:
        busy = sum(j["end"] - j["start"] for j in ok)
        L += ["", f"Compute: {len(ok)} jobs, {busy / 3600:.1f} process-hours (1-thread processes, one or two at a time on this "
              "2-core machine)."]
    v = raw.get("versions", {})
    if v:
        L += ["", f"Versions: report at lafm {v.get('lafm')}; the `lafm` binary of every job built from {raw.get('binary', '?')}; "
              f"MetaWorld {v.get('metaworld')}, MuJoCo {v.get('mujoco')}, Python {v.get('python')}; {v.get('machine')}."]
    return L


def without_episodes(ev):
    """An evaluation without its per-episode records (those stay in the archive's evaluation files)."""
    return ev | {"tasks": {t: {k: v for k, v in r.items() if k != "episodes"} for t, r in ev["tasks"].items()}}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out")
    ap.add_argument("--archive", default=os.path.join(HERE, "results", "mm"))
    ap.add_argument("--results")
    a = ap.parse_args()
    raw = collect(a.out, a.archive)
    raw["nmi"] = lam_nmi(a.out)
    raw["steering"] = {run: steering(raw, run) for run in driver.STEER}
    log = next((f for f in (os.path.join(a.archive, "jobs.jsonl"), os.path.join(a.out, "jobs.jsonl")) if os.path.exists(f)), None)
    raw["jobs"] = [json.loads(line) for line in open(log) if line.strip()] if log else []  # the archive's spans every session
    raw["versions"] = mr.versions()
    plan = os.path.join(a.archive, "plan.json")
    raw["binary"] = load(plan)["binary"] if os.path.exists(plan) else None
    os.makedirs(a.out, exist_ok=True)
    figures = os.path.join(a.out, RTC_FIGURES)
    brief = lambda evs: {k: without_episodes(v) for k, v in evs.items()}
    pages = (("metaworld_mm", render_mm(raw), {k: brief(v) if k == "evals" else v for k, v in raw.items() if k != "rtc"}),
             ("rtc_metaworld", render_rtc(raw, rtc_figures(raw, figures)), {"results": rtc_results(raw), "rtc": brief(raw["rtc"])}))
    for name, md, data in pages:
        base = os.path.join(a.out, name)
        with open(base + ".md", "w") as f:
            f.write(md)
        with open(base + ".json", "w") as f:
            json.dump(data, f, indent=1)
        if a.results:
            os.makedirs(a.results, exist_ok=True)
            for ext in (".md", ".json"):
                shutil.copy(base + ext, a.results)
        print(md)
    if a.results and os.path.isdir(figures):
        shutil.copytree(figures, os.path.join(a.results, RTC_FIGURES), dirs_exist_ok=True)


if __name__ == "__main__":
    main()
