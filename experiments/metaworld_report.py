#!/usr/bin/env python3
"""Results pages of experiments/metaworld_run.py (issues 19, 20).

    experiments/metaworld_report.py collect mt10|mt50 OUT [--archive DIR] -> OUT/metaworld_<plan>.json
    experiments/metaworld_report.py render OUT/metaworld_mt10.json [--results docs/results]

`collect` gathers what the runs wrote (missing runs are missing, not errors); `render` writes the
Markdown page from that JSON alone, its wording computed from the numbers. The pre-registered
test is `paired_bootstrap`: a hierarchical bootstrap that resamples policy seeds (each method on
its own) and, within each task, start states (the same draw for both methods, which were evaluated
on the same start states). "beats" / "loses to" only when the 95 % interval of the difference
excludes 0, "within noise" otherwise. Needs numpy (and pyarrow for `collect`).
"""

import argparse
import glob
import json
import math
import os
import platform
import shutil
import statistics
import subprocess
import sys

import numpy as np

B, ALPHA = 10000, 0.05
GROUPS_NOTE = "as LeRobot's MetaWorld documentation groups the tasks"


# --- statistics --------------------------------------------------------------------------------

def successes(evals, tasks):
    """{seed: [T, V] 0/1 array} from {seed: eval JSON}, tasks in `tasks` order."""
    return {s: np.array([[float(e["success"]) for e in ev["tasks"][t]["episodes"]] for t in tasks]) for s, ev in evals.items()}


def start_states(ev, tasks):
    return [[tuple(e.get("rand_vec") or ()) for e in ev["tasks"][t]["episodes"]] for t in tasks]


def paired_bootstrap(a, b, iterations=B, seed=0):
    """Difference of mean success a - b with its 95 % interval and a two-sided bootstrap p-value.

    `a`, `b`: lists of [T, V] 0/1 arrays (one per policy seed) over the same T tasks x V start states.
    Each iteration resamples the seeds of a and of b (with replacement, separately) and, per task,
    V start states (with replacement, the same for a and b)."""
    A, Bm = np.stack(a), np.stack(b)
    assert A.shape[1:] == Bm.shape[1:], (A.shape, Bm.shape)
    _, t, v = A.shape
    rng = np.random.default_rng(seed)
    tasks = np.arange(t)[None, None, :, None]
    diffs = []
    for start in range(0, iterations, 250):  # vectorised in blocks of draws
        n = min(250, iterations - start)
        cols = rng.integers(0, v, (n, 1, t, v))  # start states per task, shared by a and b
        sa = rng.integers(0, len(A), (n, len(A), 1, 1))
        sb = rng.integers(0, len(Bm), (n, len(Bm), 1, 1))
        diffs.append(A[sa, tasks, cols].mean(axis=(1, 2, 3)) - Bm[sb, tasks, cols].mean(axis=(1, 2, 3)))
    diffs = np.concatenate(diffs)
    d = float(A.mean() - Bm.mean())
    lo, hi = np.quantile(diffs, [ALPHA / 2, 1 - ALPHA / 2])
    p = min(1.0, 2 * min((diffs <= 0).mean(), (diffs >= 0).mean()))
    return {"diff": d, "lo": float(lo), "hi": float(hi), "p": float(p), "seeds_a": len(A), "seeds_b": len(Bm), "tasks": t, "states": v}


MIN_SEEDS = 3  # fewer policy seeds on either side: the bootstrap cannot see seed-to-seed variation


def verdict(test, a="LAFM", b="FM"):
    if min(test["seeds_a"], test["seeds_b"]) < MIN_SEEDS:
        return f"{a} vs {b}: no verdict with fewer than {MIN_SEEDS} seeds each ({test['seeds_a']} vs {test['seeds_b']})"
    if test["lo"] > 0:
        return f"{a} beats {b}"
    if test["hi"] < 0:
        return f"{a} loses to {b}"
    return f"{a} is within noise of {b}"


def describe(test):
    return f"{test['diff'] * 100:+.1f} points (95 % interval {test['lo'] * 100:+.1f} to {test['hi'] * 100:+.1f}, p = {test['p']:.3f})"


def mean_std(xs):
    xs = [x for x in xs if x is not None]
    if not xs:
        return None, None
    return statistics.mean(xs), (statistics.stdev(xs) if len(xs) > 1 else None)


def fmt(xs, digits=3):
    m, s = mean_std(xs)
    if m is None:
        return "missing"
    return f"{m:.{digits}f} ± {s:.{digits}f}" if s is not None else f"{m:.{digits}f}"


# --- collect -----------------------------------------------------------------------------------

def load(path):
    with open(path) as f:
        return json.load(f)


def split_name(name):
    """`lafm_chunk_s3` -> ("lafm_chunk", "3")."""
    key, _, seed = name.rpartition("_s")
    return key, seed


def nmi(a, b):
    n = len(a)
    if n == 0:
        return None
    count = lambda xs: {k: xs.count(k) for k in set(xs)}
    pa, pb, pab = count(a), count(b), count(list(zip(a, b)))
    h = lambda c: -sum(v / n * math.log(v / n) for v in c.values())
    mi = sum(v / n * math.log(v * n / (pa[x] * pb[y])) for (x, y), v in pab.items())
    return 2 * mi / (h(pa) + h(pb)) if h(pa) + h(pb) > 0 else 0.0


def lam_summary(labelled):
    import pyarrow.parquet as pq

    meta = load(f"{labelled}/meta/latent_action.json")
    codes, tasks = [], []
    for f in sorted(glob.glob(f"{labelled}/data/*/*.parquet")):
        t = pq.read_table(f, columns=["latent_action", "task_index"]).to_pydict()
        codes += t["latent_action"]
        tasks += t["task_index"]
    hist = meta["histogram"]
    p = [h / sum(hist) for h in hist if h]
    return {"num_codes": meta["num_codes"], "pair_offset": meta["pair_offset"], "histogram": hist, "used": len(p),
            "perplexity": math.exp(-sum(x * math.log(x) for x in p)), "nmi_task": nmi(codes, tasks)}


MAIN_METHODS = ("lafm", "fm", "fm_lac", "act")
NAMES = {"lafm": "LAFM", "fm": "FM", "fm_lac": "FM+LAC", "act": "ACT", "lafm_paper": "LAFM paper-faithful"}


def kept_lam(labelled, here, was):
    """The LAM summary to report: the archive's (`was`) where the labels in `labelled` (`here`) have another
    code histogram, as after a rebuilt binary relabels the demos: the archived runs trained on the archive's."""
    if here and was and here["histogram"] != was["histogram"]:
        print(f"warning: {labelled}: code histogram {here['histogram']} differs from the archive's {was['histogram']} "
              "(relabelled by another lafm build?); keeping the archive's, which its runs trained on", file=sys.stderr)
        return was
    return here or was


def collect(plan, out, archive=None):
    """What the runs in `out` wrote; the LAM and demo summaries, which need the (uncommitted) datasets,
    are also kept in `archive/summaries.json` and read from there when the datasets are gone. MT50's
    main table is the configuration chosen on MT10, which the driver records in `archive/plan.json`."""
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import metaworld_run as driver  # noqa: E402

    raw = {"plan": plan, "evals": {}, "offline": {}, "priors": {}, "lam": {}, "arms": [], "jobs": [], "videos": {}}
    kept = load(f"{archive}/summaries.json") if archive and os.path.exists(f"{archive}/summaries.json") else {}
    recorded = load(f"{archive}/plan.json") if archive and os.path.exists(f"{archive}/plan.json") else {}
    chosen = recorded.get("chosen")
    raw["binaries"] = recorded.get("binaries", {})  # {lafm commit built: which runs it trained and served}

    def files(pattern):  # out's file, else the archive's copy
        found = {os.path.relpath(f, d): f for d in ([archive] if archive else []) + [out] for f in glob.glob(f"{d}/{pattern}")}
        return [found[k] for k in sorted(found)]

    for f in files("evals/*.json"):
        key, seed = split_name(os.path.basename(f)[:-5])
        raw["evals"].setdefault(key, {})[seed] = load(f)
    for f in files("offline/*.json"):
        key, seed = split_name(os.path.basename(f)[:-5])
        raw["offline"].setdefault(key, {})[seed] = load(f)
    for f in files("priors/*/priors.json"):
        key, seed = split_name(os.path.basename(os.path.dirname(f)))
        rows = [r for r in load(f) if r["usage"] > 0]
        raw["priors"].setdefault(key, {})[seed] = {
            "mean_norm": statistics.mean(r["mean_norm"] for r in rows), "trace_sigma": statistics.mean(r["trace_sigma"] for r in rows),
            "min_trace_sigma": min(r["trace_sigma"] for r in rows), "codes_used": len(rows)} if rows else None
    for labels in driver.LAMS:
        here = lam_summary(f"{out}/{labels}") if os.path.exists(f"{out}/{labels}/meta/latent_action.json") else None
        summary = kept_lam(f"{out}/{labels}", here, kept.get("lam", {}).get(labels))
        if summary:
            raw["lam"][labels] = summary
    from lafm_sim.metaworld_cli import GROUPS, MT10  # the sim venv's package

    raw["groups"] = {"MT10 tasks": MT10, "the other 40": [t for g in GROUPS.values() for t in g if t not in MT10]} | GROUPS
    plan_jobs = driver.mt10_plan(out, []) if plan == "mt10" else driver.mt50_plan(out, chosen)
    raw["planned_evals"] = [j.name[len("eval "):] for j in plan_jobs if j.kind == "eval"]
    raw["steps"] = {j.name[len("train "):]: j.args["steps"] for j in plan_jobs if j.kind == "train"}
    if plan == "mt10":
        raw["arms"] = [{"name": a.name, "methods": list(a.methods), "sets": list(a.sets), "labels": a.labels, "steps": a.steps,
                        "code_infer": a.code_infer, "note": a.note} for a in driver.ARMS]
    else:  # no ablation on MT50: its main table is the chosen arm's runs, plus the paper-faithful LAFM
        arm = next((a for a in driver.ARMS if a.name == chosen), None)
        raw["chosen"] = chosen
        raw["main_keys"] = {m: f"{m}_{chosen}" if arm and m in arm.methods else m for m in MAIN_METHODS} | {"lafm_paper": "lafm_paper"}
        mt10 = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "docs", "results", "metaworld_mt10_ablation.json")
        if os.path.exists(mt10):  # the MT10 ablation's findings, for the page's explanation
            ab = load(mt10)
            raw["mt10_ablation"] = {"confirmation": next((r for r in ab["confirmation"] if r["arm"] == chosen), None),
                                    "associations": ab["associations"]}
    for d in ("demos", "demos_ood"):
        if os.path.exists(f"{out}/{d}/meta/info.json"):
            info = load(f"{out}/{d}/meta/info.json")
            raw[d] = {"episodes": info["total_episodes"], "frames": info["total_frames"], "fps": info["fps"]}
        elif d in kept:
            raw[d] = kept[d]
    if archive:
        os.makedirs(archive, exist_ok=True)
        with open(f"{archive}/summaries.json", "w") as f:
            json.dump({"lam": raw["lam"]} | {d: raw[d] for d in ("demos", "demos_ood") if d in raw}, f, indent=1)
    for f in files("videos/*.json"):  # rollout videos (`video` jobs): where they are and what happened
        name = os.path.basename(f)[:-5]
        ev = load(f)
        raw["videos"][name] = [{"task": t, "episode": i, "success": e["success"], "length": e["length"], "file": f"{os.path.dirname(f)}/{name}/{e['video']}"}
                               for t, r in ev["tasks"].items() for i, e in enumerate(r["episodes"]) if e.get("video")]
    log = next((f for f in (f"{archive}/jobs.jsonl" if archive else None, f"{out}/jobs.jsonl") if f and os.path.exists(f)), None)
    if log:  # the archive's log spans every session; out's only this clone's
        raw["jobs"] = [json.loads(l) for l in open(log) if l.strip()]
    raw["versions"] = versions()
    return raw


def versions():
    """This checkout's commit, the simulator's versions and the machine."""
    import metaworld_run as driver  # noqa: E402

    run = lambda *c: subprocess.run(c, capture_output=True, text=True).stdout.strip()
    mw = f"{driver.SIM}/python"
    return {"lafm": run("git", "-C", driver.ROOT, "rev-parse", "--short", "HEAD"), "python": platform.python_version(),
            "metaworld": run(mw, "-c", "import metaworld, importlib.metadata as m; print(m.version('metaworld'))"),
            "mujoco": run(mw, "-c", "import mujoco; print(mujoco.__version__)"), "machine": f"{platform.machine()}, {os.cpu_count()} cores"}


# --- render ------------------------------------------------------------------------------------

def task_list(raw):
    for runs in raw["evals"].values():
        for ev in runs.values():
            return list(ev["tasks"])
    return []


def evals_at(raw, key, benchmark_seed):
    """{seed: eval} of `key` evaluated on `benchmark_seed` start states."""
    return {s: e for s, e in raw["evals"].get(key, {}).items() if e.get("benchmark_seed") == benchmark_seed}


def compare(raw, a_key, b_key, benchmark_seed, tasks):
    """The pre-registered test of a_key vs b_key on their common start states, or None when either is missing."""
    ea, eb = evals_at(raw, a_key, benchmark_seed), evals_at(raw, b_key, benchmark_seed)
    if not ea or not eb:
        return None
    states = {start_states(e, tasks).__repr__() for e in list(ea.values()) + list(eb.values())}
    if len(states) != 1:
        raise SystemExit(f"{a_key} and {b_key} were not evaluated on the same start states (benchmark seed {benchmark_seed})")
    sa, sb = successes(ea, tasks), successes(eb, tasks)
    return paired_bootstrap(list(sa.values()), list(sb.values()))


def offline_row(raw, key, seeds):
    o = raw["offline"].get(key, {})
    p = raw["priors"].get(key, {})
    col = lambda k, d=4: fmt([o[s].get(k) for s in seeds if s in o], d)
    pcol = lambda k, d=3: fmt([(p.get(s) or {}).get(k) for s in seeds if s in p], d)
    return [col("action_l1"), col("transport_cost", 2), col("ce_accuracy", 3), col("action_l1_code_hit"), col("action_l1_code_miss"),
            pcol("trace_sigma", 2), pcol("mean_norm", 3)]


OFFLINE_HEAD = "action L1 | transport cost | CE accuracy | L1, code hit | L1, code missed | trace Σ_k | ‖μ_k‖"


def videos_folder(raw):
    """Where `render --results` puts the videos, relative to the page."""
    return f"metaworld_{raw['plan']}_videos"


MAIN_SEED, CONFIRM_SEED = 1000, 2000


def protocol():
    return ["## Protocol (fixed before the numbers below were looked at)", "",
            "- Demonstrations: successful scripted-expert episodes drawn from benchmark seed 0 (`metaworld generate --seed 0`).",
            f"- Evaluation start states: benchmark seed {MAIN_SEED} (confirmation runs: {CONFIRM_SEED}), variations 0..N-1 of each task; "
            "every evaluation checks that none of its object/goal vectors (`rand_vec`) equals a demonstration's (`--disjoint-from`), "
            "and records the variation, reset seed and `rand_vec` of each episode.",
            "- Paired: every method is evaluated on the same start states. The policy seed (initialisation, data order, serving noise) "
            "is separate from the benchmark seed.",
            "- Main table: 5 policy seeds per method, 50 episodes per task per seed (MT50: at least 20).",
            "- Test, named in advance: a paired hierarchical bootstrap of the difference in mean success (10 000 draws; policy seeds "
            "resampled per method, start states resampled per task with the same draw for both methods). \"beats\" or \"loses to\" "
            "only when its 95 % interval excludes zero; \"within noise\" otherwise.", ""]


def render(raw):
    """The main page: per-task success, the test of each method against FM, offline metrics."""
    plan, tasks = raw["plan"], task_list(raw)
    main_seed = MAIN_SEED
    lines = [f"# LAFM vs FM on MetaWorld {plan.upper()}", ""]
    if plan == "mt50":
        lines += ["Follow-up: the learned priors collapse here; priors that cannot collapse are studied under the same protocol in "
                  "[metaworld_mt50_priors.md](metaworld_mt50_priors.md) (issue 34).", ""]
    lines += protocol()
    planned = raw.get("planned_evals", [])
    if planned:
        have = {f"{k}_s{seed}" for k, runs in raw["evals"].items() for seed in runs}
        missing = [n for n in planned if n not in have]
        if missing:
            lines += [f"**Partial result: {len(planned) - len(missing)} of the {len(planned)} planned evaluations are in** "
                      f"(missing: {', '.join(missing[:12])}{', ...' if len(missing) > 12 else ''}); rerunning the driver continues it.", ""]
    keys = raw.get("main_keys") or {m: m for m in MAIN_METHODS}
    methods = [m for m in keys if evals_at(raw, keys[m], main_seed)]
    main = {m: evals_at(raw, keys[m], main_seed) for m in methods}
    steps = sorted({raw.get("steps", {}).get(f"{keys[m]}_s{s}") for m in methods for s in main[m]} - {None})
    d = raw.get("demos")
    lines += [(f"Demos: {d['episodes']} episodes, {d['frames']} frames at {d['fps']} fps. " if d else "") +
              "Policies: `tiny` preset at 32 px (corner2 camera), " + (f"{' / '.join(map(str, steps))} training steps, " if steps else "") +
              "10 Euler steps, whole chunk executed, episodes capped at 200 steps.", ""]
    if raw.get("chosen"):
        lines += [f"Configuration chosen on MT10 (issue 19's confirmation): `{raw['chosen']}`, for every method it applies to; "
                  "LAFM paper-faithful (`paper` arm) beside it. Nothing was tuned on MT50.", ""]
    smoke = plan == "mt50" and min(len(main.get("lafm", {})), len(main.get("fm", {}))) < 5
    if smoke:
        lines += ["**Smoke test**: fewer than the budget's 5 policy seeds of FM and of LAFM are in "
                  f"(LAFM {len(main.get('lafm', {}))}, FM {len(main.get('fm', {}))}); this page is not the issue's result.", ""]
    lines += ["## Success rate per task (mean ± std over seeds)", "", "| task | " + " | ".join(methods) + " |", "|---|" + "---|" * len(methods)]
    for t in tasks:
        lines.append(f"| {t} | " + " | ".join(fmt([e["tasks"][t]["success_rate"] for e in main[m].values() if t in e["tasks"]], 2) for m in methods) + " |")
    lines.append("| **mean** | " + " | ".join(f"**{fmt([e['mean_success_rate'] for e in main[m].values()])}**" for m in methods) + " |")
    lines.append("| seeds × episodes | " + " | ".join(f"{len(main[m])} × {sum(len(x['episodes']) for x in next(iter(main[m].values()))['tasks'].values())}"
                                                       for m in methods) + " |")
    tests = {}
    for m in methods:
        if m != "fm":
            tests[m] = compare(raw, keys[m], keys["fm"], main_seed, tasks)
    lines += ["", "## The test", ""]
    reading = []
    for m, t in tests.items():
        if t is None:
            lines.append(f"- {m} vs fm: missing.")
            continue
        name = NAMES[m]
        lines.append(f"- {name} − FM: {describe(t)}, {t['seeds_a']} vs {t['seeds_b']} seeds, {t['tasks']} tasks × {t['states']} start states. "
                     f"**{verdict(t, name)}.**")
        reading.append(f"{verdict(t, name)} ({describe(t)})")
    if "fm" not in main:
        lines.append("- FM: missing.")
    groups = {k: [t for t in v if t in tasks] for k, v in raw.get("groups", {}).items()} if plan == "mt50" else {}
    if groups and "fm" in main:
        lines += ["", "## Task groups", "",
                  f"The 10 MT10 tasks, the other 40, and the difficulty groups {GROUPS_NOTE}. A difference is tested only on groups of more than 6 tasks; smaller "
                  "groups are description only.", "",
                  "| group | tasks | " + " | ".join(methods) + " | LAFM − FM |", "|---|---|" + "---|" * (len(methods) + 1)]
        for g, ts in groups.items():
            if not ts:
                continue
            idx = [tasks.index(t) for t in ts]
            cells = [fmt([statistics.mean(e["tasks"][t]["success_rate"] for t in ts) for e in main[m].values()]) for m in methods]
            if len(ts) > 6 and "lafm" in main:
                sub = lambda ev: [x[idx] for x in successes(ev, tasks).values()]
                t = paired_bootstrap(sub(main["lafm"]), sub(main["fm"]))
                cmp = f"{describe(t)}: {verdict(t)}"
            else:
                cmp = "description only"
            lines.append(f"| {g} | {len(ts)} | " + " | ".join(cells) + f" | {cmp} |")
    seeds_main = sorted({s for m in methods for s in main[m]})
    lines += ["", "## Offline (held-out episodes, mean ± std over seeds)", "", f"| method | {OFFLINE_HEAD} |", "|---|" + "---|" * 7]
    for m in methods:
        lines.append(f"| {m} | " + " | ".join(offline_row(raw, keys[m], seeds_main)) + " |")
    if raw.get("arms"):
        lines += ["", f"The ablation (screen and confirmation) is on its own page: [metaworld_{plan}_ablation.md](metaworld_{plan}_ablation.md)."]
    if plan == "mt50":
        t = tests.get("lafm")
        target = ("not decided: a smoke test" if smoke or t is None else
                  "reached" if t["lo"] > 0 and t["diff"] >= 0.03 else "not reached")
        reading.append(f"issue 20's target, LAFM at least 3 points above FM and significant: {target}")
    if plan == "mt50" and raw.get("mt10_ablation") and "lafm" in main and "fm" in main:
        lines += ["", "## What the MT10 ablation says about it", ""] + mt10_explanation(raw, keys, seeds_main, tests.get("lafm"))
    lines += ["", "## Reading", "", ("; ".join(reading) + ".") if reading else "No comparison is complete yet."]
    if raw.get("videos"):
        lines += ["", "## Rollout videos", "", f"Seed-0 policies on the first evaluation start states (benchmark seed {main_seed}); "
                  "the policy's cameras side by side, 128 px, real time (80 fps).", "", "| policy | task | episode | outcome | steps |", "|---|---|---|---|---|"]
        for name, vids in raw["videos"].items():
            for v in vids:
                link = f"{videos_folder(raw)}/{name}/{os.path.basename(v['file'])}"
                lines.append(f"| {name} | {v['task']} | {v['episode']} | [{'success' if v['success'] else 'failure'}]({link}) | {v['length']} |")
    jobs = raw.get("jobs", [])
    if jobs:
        busy = sum(j["end"] - j["start"] for j in jobs)
        span = max(j["end"] for j in jobs) - min(j["start"] for j in jobs)
        lines += ["", f"Compute: {len(jobs)} jobs, {busy / 3600:.1f} process-hours, {span / 3600:.1f} h from the first to the last "
                  f"({how_run(jobs)}, paused while benchmarks ran; the span includes the gaps between sessions)."]
    v = raw.get("versions", {})
    if v:
        lines += ["", f"Versions: lafm {v.get('lafm')}, MetaWorld {v.get('metaworld')}, MuJoCo {v.get('mujoco')}, Python {v.get('python')}; "
                  f"{v.get('machine')}." + ("" if not raw.get("binaries") else " The `lafm` binaries that trained and served the runs (built from "
                  "these commits): " + "; ".join(f"{c}: {w}" for c, w in raw["binaries"].items()) + "."), "", f"Reproduce: `experiments/metaworld_run.py {plan}{' --chosen ' + raw['chosen'] if raw.get('chosen') else ''}` then "
                  f"`sim/.venv/bin/python experiments/metaworld_report.py collect {plan} runs/{plan}` and `render`."]
    return "\n".join(lines) + "\n"


def how_run(jobs):
    """How the jobs shared the 2 cores, from the thread count the completing run of each job records (older lines: 1);
    an interrupted attempt that a later run at another thread count finished is not named."""
    wide = [j["job"] for j in jobs if j.get("rc") == 0 and j.get("threads", 1) > 1]
    if not wide:
        return "two 1-thread processes at a time"
    return f"two 1-thread processes at a time, except {len(wide)} job{'s' if len(wide) > 1 else ''} finished with 2 threads ({', '.join(wide)})"


def mt10_explanation(raw, keys, seeds, test):
    """Issue 20: the MT10 ablation's explanation carried over, each sentence computed from the numbers:
    the chosen arm's confirmation, the offline metrics that went with success across MT10's LAFM runs,
    and where LAFM and FM stand on those metrics here."""
    ab, out = raw["mt10_ablation"], []
    c = ab.get("confirmation")
    if c and c.get("vs_fm"):
        out.append(f"- On MT10's new seeds the chosen configuration (`{raw['chosen']}`): {verdict(c['vs_fm'], 'LAFM', 'FM')} "
                   f"({describe(c['vs_fm'])}).")
    alpha = ALPHA / len(ab["associations"])
    found = [a for a in ab["associations"] if a["p"] is not None and a["p"] < alpha]
    quiet = [a["label"] for a in ab["associations"] if a not in found]
    if not found:
        out.append(f"- Across MT10's LAFM runs no offline metric went with success (p < {alpha:.3f}), so MT10 offers no explanation.")
    per_seed = lambda key, m: [v for s in seeds if (v := ((raw["offline"].get(key, {}).get(s) or {}) | (raw["priors"].get(key, {}).get(s) or {})).get(m)) is not None]
    for a in found:
        sign = "lower" if a["rho"] < 0 else "higher"
        out.append(f"- Across {a['runs']} LAFM runs on MT10, {a['label']} went with success (Spearman ρ = {a['rho']:+.2f}, p = {a['p']:.4f}): "
                   f"{sign} values, more success.")
        la, fa = per_seed(keys["lafm"], a["metric"]), per_seed(keys["fm"], a["metric"])
        if not la or not fa:
            continue
        spread = ("every LAFM seed above every FM seed" if min(la) > max(fa) else "every LAFM seed below every FM seed" if max(la) < min(fa)
                  else "the seeds overlap")
        better = (statistics.mean(la) < statistics.mean(fa)) == (a["rho"] < 0)
        agrees = test and ((test["hi"] < 0 and not better) or (test["lo"] > 0 and better))
        out.append(f"- Here LAFM's {a['label']} is {statistics.mean(la):.4f} against FM's {statistics.mean(fa):.4f} ({spread}): by MT10's "
                   f"association LAFM's is the {'better' if better else 'worse'} of the two, which "
                   f"{'agrees with' if agrees else 'does not explain'} the test above (an association across runs, not a cause).")
    tr = per_seed(keys["lafm"], "trace_sigma")
    if tr:
        out.append(f"- LAFM's learned priors here: trace Σ_k {statistics.mean(tr):.3f} (N(0, I) has trace = the action-chunk dimension); "
                   f"MT10 found no association of success with {', '.join(quiet) if quiet else 'any other metric'}.")
    return out


ASSOC = [("action_l1", "offline action L1"), ("transport_cost", "transport cost"), ("ce_accuracy", "CE accuracy"),
         ("trace_sigma", "trace Σ_k"), ("mean_norm", "‖μ_k‖")]


def ranks(v):
    """Ranks with ties averaged."""
    v = np.asarray(v, float)
    r = np.empty(len(v))
    r[np.argsort(v, kind="stable")] = np.arange(len(v))
    for x in np.unique(v):
        r[v == x] = r[v == x].mean()
    return r


def spearman(x, y, iterations=B, seed=0):
    """Spearman's rho of x and y and its two-sided permutation p-value."""
    rx, ry = ranks(x), ranks(y)
    if rx.std() == 0 or ry.std() == 0:
        return None, None
    rho = float(np.corrcoef(rx, ry)[0, 1])
    rng = np.random.default_rng(seed)
    perm = np.argsort(rng.random((iterations, len(ry))), axis=1)
    yp = ry[perm] - ry.mean()
    null = (yp @ (rx - rx.mean())) / (np.linalg.norm(yp, axis=1) * np.linalg.norm(rx - rx.mean()))
    return rho, float(((np.abs(null) >= abs(rho) - 1e-12).sum() + 1) / (iterations + 1))


def associations(raw):
    """Across every LAFM run on the main start states (main seeds and screen arms): Spearman's rho of
    mean success with each offline metric, with its permutation p-value."""
    rows = []
    for key, runs in raw["evals"].items():
        if key != "lafm" and not key.startswith("lafm_"):
            continue
        for seed, ev in runs.items():
            if ev.get("benchmark_seed") != MAIN_SEED:
                continue
            o, pr = raw["offline"].get(key, {}).get(seed) or {}, raw["priors"].get(key, {}).get(seed) or {}
            rows.append({"run": f"{key}_s{seed}", "success": ev["mean_success_rate"]} | {m: o.get(m, pr.get(m)) for m, _ in ASSOC})
    out = []
    for m, label in ASSOC:
        pts = [(r["success"], r[m]) for r in rows if r[m] is not None]
        rho, p = spearman(*zip(*pts)) if len(pts) >= 5 else (None, None)
        out.append({"metric": m, "label": label, "runs": len(pts), "rho": rho, "p": p})
    return out


def ablation(raw):
    """The ablation page (issue 19) and its rows as data: the screen (policy seed 0), the arms the
    pre-registered rule sends to confirmation, the confirmation (5 new seeds, new start states)."""
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import metaworld_run as driver  # noqa: E402

    plan, tasks = raw["plan"], task_list(raw)
    main = {m: evals_at(raw, m, MAIN_SEED) for m in ("lafm", "fm", "fm_lac", "act")}
    lines = [f"# MetaWorld {plan.upper()} ablation: what limits LAFM", ""] + protocol()[:-1]
    lines += ["- Ablation: each arm changes one thing from the main configuration (a change that applies to several methods is applied "
              "to all of them), screened with 1 policy seed (seed 0) on the main evaluation start states. Confirmation, named in "
              f"advance: the paper-faithful arm and the {driver.CONFIRM_BEST} arms whose LAFM screen success is highest above the main "
              "LAFM seed-0 run (a tie, the same episode count, goes to the arm listed first), each with 5 new policy seeds (10..14) on a new evaluation benchmark seed, tested against FM and against "
              "LAFM in the main configuration on those seeds. An arm is only called a win after its confirmation.", ""]
    rows, reading = [], []
    screen = [(a, m) for a in raw.get("arms", []) for m in a["methods"]]
    lines += ["## Screen (policy seed 0, evaluation seed 1000; one seed: a screen, not a result)", "",
              "Δ is the arm minus the main configuration's seed-0 run of the same method, same start states; its interval resamples "
              "start states only (one seed each), so it ignores seed-to-seed variation, which the main table shows is a few points.", ""]
    spread = {m: [e["mean_success_rate"] for e in ev.values()] for m, ev in main.items() if len(ev) > 1}
    if spread:
        lines += ["The main configuration's seeds, for scale (a screen run inside its method's range is not told apart from a change "
                  "of seed): " + "; ".join(f"{m} {min(v):.3f} to {max(v):.3f} over {len(v)} seeds (seed 0: "
                                           f"{main[m]['0']['mean_success_rate']:.3f})" for m, v in spread.items() if "0" in main[m]) + ".", ""]
    lines += [f"| arm | method | what changes | success | Δ vs main (95 % interval) | {OFFLINE_HEAD} |", "|---|---|---|---|---|" + "---|" * 7]
    for m, ev in main.items():
        if "0" in ev:
            lines.append(f"| main | {m} | – | {ev['0']['mean_success_rate']:.3f} | – | " + " | ".join(offline_row(raw, m, ["0"])) + " |")
    deltas, missing = {}, []
    for a, m in screen:
        key = f"{m}_{a['name']}"
        ev = evals_at(raw, key, MAIN_SEED)
        ref = {s: e for s, e in main.get(m, {}).items() if s in ev}
        row = {"arm": a["name"], "method": m, "note": a["note"], "success": None, "delta": None, "lo": None, "hi": None}
        if ev and ref:
            t = paired_bootstrap(list(successes(ev, tasks).values()), list(successes(ref, tasks).values()))
            row.update(success=statistics.mean(e["mean_success_rate"] for e in ev.values()), delta=t["diff"], lo=t["lo"], hi=t["hi"])
            if m == "lafm":
                deltas[a["name"]] = t["diff"]
        elif m == "lafm":
            missing.append(a["name"])
        rows.append(row)
        delta = "missing" if row["delta"] is None else f"{row['delta'] * 100:+.1f} ({row['lo'] * 100:+.1f}, {row['hi'] * 100:+.1f})"
        success = "missing" if row["success"] is None else f"{row['success']:.3f}"
        lines.append(f"| {a['name']} | {m} | {a['note']} | {success} | {delta} | " + " | ".join(offline_row(raw, key, sorted(ev))) + " |")
    done = [r for r in rows if r["delta"] is not None]
    if done:
        up = [f"{r['arm']} ({r['method']})" for r in done if r["lo"] > 0]
        down = [f"{r['arm']} ({r['method']})" for r in done if r["hi"] < 0]
        reading.append(f"screen, {len(done)} of {len(rows)} arm runs in: above their main run beyond the start-state interval: "
                       f"{', '.join(up) or 'none'}; below it: {', '.join(down) or 'none'}; the rest within it")
        side = lambda cmp: ", ".join(f"{r['arm']} ({r['method']})" for r in done if r["method"] in spread and cmp(r["success"], spread[r["method"]])) or "none"
        reading.append(f"above the range of their method's main seeds: {side(lambda x, v: x > max(v))}; below it: {side(lambda x, v: x < min(v))}")
        for m in sorted({r["method"] for r in done} & {m for m in spread if "0" in main[m]}):
            s0, v = main[m]["0"]["mean_success_rate"], spread[m]
            if s0 in (min(v), max(v)) and min(v) < max(v):
                reading.append(f"{m}'s seed 0, the screen's reference, is the {'lowest' if s0 == min(v) else 'highest'} of its {len(v)} main "
                               f"seeds, so its arms' Δs lean {'positive' if s0 == min(v) else 'negative'} (the confirmation's new seeds do not)")
    pick = driver.confirm_pick(deltas) if not missing else None
    lines += ["", "## Arms sent to confirmation", "",
              f"By the rule above: {', '.join(pick)}." if pick else
              f"Not yet decided: the LAFM screen runs of {', '.join(missing)} are missing."]
    confirmed = [a for a in raw.get("arms", []) if any(evals_at(raw, f"{m}_{a['name']}", CONFIRM_SEED) for m in a["methods"])]
    confirm_rows = []
    if confirmed:
        lines += ["", f"## Confirmation (policy seeds 10..14, evaluation seed {CONFIRM_SEED})", "",
                  "| arm | LAFM variant success | its FM success | test vs FM | test vs LAFM (main configuration) |", "|---|---|---|---|---|"]
        for a in confirmed:
            if "lafm" not in a["methods"]:
                continue
            key, fm_key = f"lafm_{a['name']}", f"fm_{a['name']}" if "fm" in a["methods"] else "fm"
            ev, fev = evals_at(raw, key, CONFIRM_SEED), evals_at(raw, fm_key, CONFIRM_SEED)
            t_fm, t_lafm = compare(raw, key, fm_key, CONFIRM_SEED, tasks), compare(raw, key, "lafm", CONFIRM_SEED, tasks)
            cell = lambda t, b: f"{describe(t)}: {verdict(t, 'the arm', b)}" if t else "missing"
            lines.append(f"| {a['name']} | {fmt([e['mean_success_rate'] for e in ev.values()])} | {fmt([e['mean_success_rate'] for e in fev.values()])} | "
                         f"{cell(t_fm, 'FM')} | {cell(t_lafm, 'LAFM')} |")
            confirm_rows.append({"arm": a["name"], "vs_fm": t_fm, "vs_lafm": t_lafm})
            if t_fm:
                reading.append(f"confirmed on new seeds, the `{a['name']}` arm: {verdict(t_fm, 'it', 'FM')} ({describe(t_fm)})")
            if t_lafm:
                reading.append(f"against LAFM in the main configuration: {verdict(t_lafm, 'it', 'LAFM')} ({describe(t_lafm)})")
    assoc = associations(raw)
    alpha = ALPHA / len(ASSOC)
    lines += ["", "## What goes with success across LAFM runs", "",
              f"Every LAFM run on the main start states (the main table's seeds and the screen's arms): Spearman's ρ between mean "
              f"success and each metric, with a permutation p-value ({B} permutations). A metric is called associated only below "
              f"p = {alpha:.3f} (0.05 over the {len(ASSOC)} metrics, Bonferroni). An association across arms is a description, "
              "not a cause: arms change several metrics at once.", "", "| metric | runs | ρ | p | reading |", "|---|---|---|---|---|"]
    for a in assoc:
        if a["rho"] is None:
            lines.append(f"| {a['label']} | {a['runs']} | missing | missing | too few runs or no spread |")
            continue
        said = ("higher goes with more success" if a["rho"] > 0 else "lower goes with more success") if a["p"] < alpha else "no evidence"
        lines.append(f"| {a['label']} | {a['runs']} | {a['rho']:+.2f} | {a['p']:.4f} | {said} |")
        if a["p"] < alpha:
            reading.append(f"across {a['runs']} LAFM runs, {a['label']} goes with success (ρ = {a['rho']:+.2f}, p = {a['p']:.4f})")
    if assoc and not any(a["p"] is not None and a["p"] < alpha for a in assoc):
        reading.append("no offline metric is associated with success across the LAFM runs at the corrected level")
    if raw.get("lam"):
        lines += ["", "## LAMs and their labels", "", "| labels | codes used / C | T (frames) | perplexity | NMI(code, task) |", "|---|---|---|---|---|"]
        for k, v in raw["lam"].items():
            lines.append(f"| {k} | {v['used']} / {v['num_codes']} | {v['pair_offset']} | {v['perplexity']:.2f} | "
                         f"{'missing' if v['nmi_task'] is None else format(v['nmi_task'], '.3f')} |")
    lines += ["", "## Reading", "", ("; ".join(reading) + ".") if reading else "No arm is complete yet."]
    return "\n".join(lines) + "\n", {"plan": plan, "screen": rows, "confirm_pick": pick, "confirmation": confirm_rows,
                                     "associations": assoc}


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    c = sub.add_parser("collect")
    c.add_argument("plan", choices=["mt10", "mt50"])
    c.add_argument("out")
    c.add_argument("--archive", help="the driver's archive (default experiments/results/PLAN; 'none': do not use one)")
    r = sub.add_parser("render")
    r.add_argument("json")
    r.add_argument("--results", help="also copy the page and its JSON here")
    a = ap.parse_args()
    if a.cmd == "collect":
        archive = None if a.archive == "none" else a.archive or os.path.join(os.path.dirname(os.path.abspath(__file__)), "results", a.plan)
        raw = collect(a.plan, a.out, archive)
        path = f"{a.out}/metaworld_{a.plan}.json"
        with open(path, "w") as f:
            json.dump(raw, f, indent=1)
        print(f"wrote {path}")
        return
    raw = load(a.json)
    md = render(raw)
    path = a.json[:-5] + ".md"
    pages = [path, a.json]
    with open(path, "w") as f:
        f.write(md)
    if raw.get("arms"):
        ab_md, ab = ablation(raw)
        ab_path = a.json[:-5] + "_ablation"
        with open(ab_path + ".md", "w") as f:
            f.write(ab_md)
        with open(ab_path + ".json", "w") as f:
            json.dump(ab, f, indent=1)
        pages += [ab_path + ".md", ab_path + ".json"]
    if a.results:
        os.makedirs(a.results, exist_ok=True)
        for p in pages:
            shutil.copy(p, a.results)
        for name, vids in raw.get("videos", {}).items():  # the linked videos beside the page
            os.makedirs(os.path.join(a.results, videos_folder(raw), name), exist_ok=True)
            for v in vids:
                shutil.copy(v["file"], os.path.join(a.results, videos_folder(raw), name))
    print(md)


if __name__ == "__main__":
    main()
