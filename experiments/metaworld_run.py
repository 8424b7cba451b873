#!/usr/bin/env python3
"""MetaWorld experiments (issues 19, 20, 34, 35 and 36) as a resumable job graph.

    experiments/metaworld_run.py mt10 [--out runs/mt10] [--jobs 2] [--confirm ARM,...] [--dry-run]
    experiments/metaworld_run.py mt50 [--out runs/mt50] [--jobs 2]
    experiments/metaworld_run.py mt50_priors [--out runs/mt50_priors] [--jobs 2]
    experiments/metaworld_run.py mm [--out runs/mm] [--jobs 2]
    experiments/metaworld_run.py status mt10 [--out runs/mt10]

Every job (demos, LAM, labels, a policy, an evaluation, offline metrics) writes one output and is
skipped when that output exists; training resumes from its last checkpoint and `metaworld eval`
from its last finished task, so rerunning the same command after an interruption continues.
The small final outputs (evaluations, offline metrics, prior statistics, videos, the job log) are
also kept in `--archive` (default experiments/results/PLAN, committed): a fresh clone restores them
and only runs what they do not cover (a policy whose every result is archived is not retrained; one whose
finished checkpoint is archived, a `keep` job's copy, is restored from it). Jobs
run `--jobs` at a time (one thread each, at lower priority), in the order the plan lists them.
The protocol (docs/results/metaworld_mt10.md, top): demos from benchmark seed 0; evaluation start
states from a reserved benchmark seed (1000; confirmation 2000), checked disjoint from the demos';
the same start states for every method; the policy seed is the training and serving seed only.
The tables are written by experiments/metaworld_report.py.
"""

import argparse
import json
import os
import shlex
import shutil
import signal
import socket
import subprocess
import sys
import time
import urllib.request
from dataclasses import dataclass, field

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SIM = os.path.join(ROOT, "sim", ".venv", "bin")

# The defaults of both experiments (issue 19's protocol; the MT10 settings of the earlier page).
SIZE, CAMERA, LAM_STEPS, LAM_SECONDS, MAX_STEPS = 32, "corner2", 3000, 0.25, 200
EVAL_SEED, CONFIRM_EVAL_SEED = 1000, 2000
# Rollout videos linked from the results page: seed 0 of each main-table method, the first episodes of a few tasks.
VIDEO_TASKS, VIDEO_EPISODES = "reach-v3,pick-place-v3,peg-insert-side-v3", 2


@dataclass
class Job:
    name: str
    kind: str  # demos | lam | label | train | eval | video | offline | priors | field | keep
    args: dict
    deps: list = field(default_factory=list)


def lafm_bin():
    return os.environ.get("LAFM", os.path.join(ROOT, "target", "release", "lafm"))


def analysis_bin():
    """The binary of the read-only analyses (`analyze field`): LAFM_ANALYSIS, else the training binary."""
    return os.environ.get("LAFM_ANALYSIS", lafm_bin())


# What `keep` archives of a policy run: enough for `lafm analyze|serve|eval-offline` to load it (no optimizer state).
KEPT = ("text_cache.json", "checkpoint/config.json", "checkpoint/model.safetensors", "checkpoint/state.json")


def done_path(job, out):
    a = job.args
    return {"demos": lambda: f"{a['out']}/meta/info.json", "lam": lambda: f"{a['out']}/DONE", "label": lambda: f"{a['out']}/meta/info.json",
            "train": lambda: f"{a['out']}/DONE", "eval": lambda: a["result"], "video": lambda: a["result"], "offline": lambda: a["result"],
            "priors": lambda: f"{a['out']}/priors.json", "field": lambda: f"{a['out']}/field.json",
            "keep": lambda: f"{a['out']}/checkpoint/model.safetensors"}[job.kind]()


def archived(job):
    """The files of a finished job worth keeping in the archive (relative to the run folder)."""
    if job.kind in ("eval", "offline", "video"):
        return [job.args["result"]]
    if job.kind == "priors":
        return [f"{job.args['out']}/priors.json"]
    if job.kind == "field":
        return [f"{job.args['out']}/field.json", f"{job.args['out']}/field.png"]
    if job.kind == "keep":
        return [f"{job.args['out']}/{f}" for f in KEPT]
    return []


def sync(src, dst, rel):
    """Copies `rel` (and a video job's mp4 folder) from folder src to dst where dst lacks it."""
    paths = [rel] + ([os.path.join(os.path.splitext(rel)[0], f) for f in os.listdir(os.path.join(src, os.path.splitext(rel)[0]))]
                     if rel.startswith("videos/") and os.path.isdir(os.path.join(src, os.path.splitext(rel)[0])) else [])
    for r in paths:
        if os.path.exists(os.path.join(src, r)) and not os.path.exists(os.path.join(dst, r)):
            os.makedirs(os.path.dirname(os.path.join(dst, r)), exist_ok=True)
            shutil.copy(os.path.join(src, r), os.path.join(dst, r))


def needed(jobs, done):
    """The jobs still to run: not done, and either a final output or a dependency of a job still to run."""
    by_name, need = {j.name: j for j in jobs}, set()
    dependents = {j.name: [] for j in jobs}
    for j in jobs:
        for d in j.deps:
            dependents[d].append(j.name)
    for j in reversed(jobs):  # plans list dependencies first
        if j.name not in done and (not dependents[j.name] or any(d in need for d in dependents[j.name])):
            need.add(j.name)
    return [by_name[n] for n in (j.name for j in jobs) if n in need]


def trained(run, steps):
    state = os.path.join(run, "checkpoint", "state.json")
    if not os.path.exists(state):
        return False
    with open(state) as f:
        return json.load(f)["step"] >= steps


def restore_trained(jobs, out):
    """A policy whose run folder is missing but whose `keep` copy (restored from the archive) reached its planned step
    count is restored from that copy and marked DONE: evaluations can serve it again without retraining. Returns the
    restored job names."""
    by_name, restored = {j.name: j for j in jobs}, []
    for j in jobs:
        keep = by_name.get(j.name.replace("train ", "keep ", 1))
        if j.kind != "train" or keep is None or os.path.exists(j.args["out"]):
            continue
        if not (all(os.path.exists(os.path.join(keep.args["out"], f)) for f in KEPT) and trained(keep.args["out"], j.args["steps"])):
            continue
        tmp = j.args["out"] + ".restoring"
        shutil.rmtree(tmp, ignore_errors=True)
        for f in KEPT:
            os.makedirs(os.path.dirname(os.path.join(tmp, f)), exist_ok=True)
            shutil.copy(os.path.join(keep.args["out"], f), os.path.join(tmp, f))
        open(os.path.join(tmp, "DONE"), "w").close()
        os.replace(tmp, j.args["out"])
        restored.append(j.name)
    return restored


def settled(jobs, out, todo, restored=()):
    """The jobs not to run: those whose output exists, and those not needed (`todo`: what needed() left), except what a
    restored policy's evaluations still read besides its checkpoint (its labelled dataset and what makes it)."""
    by_name, data = {j.name: j for j in jobs}, set()
    stack = [d for name in restored for d in by_name[name].deps]
    while stack:
        d = stack.pop()
        data.add(d)
        stack += by_name[d].deps
    return {j.name for j in jobs if os.path.exists(done_path(j, out))} | {j.name for j in jobs if j.name not in set(todo) | data}


def command(job):
    """The argv of a job, decided when it starts (training resumes when a checkpoint exists)."""
    a, lafm = job.args, lafm_bin()
    if job.kind == "demos":
        return [f"{SIM}/metaworld", "generate", "--tasks", a["tasks"], "--episodes", str(a["episodes"]), "--cameras", CAMERA,
                "--size", str(SIZE), "--seed", "0", "--out", a["out"]] + (["--benchmark", a["benchmark"]] if a.get("benchmark") else []) \
            + (["--style", a["style"]] if a.get("style") else [])
    if job.kind in ("lam", "train"):
        sub = ["lam", "train"] if job.kind == "lam" else ["train"]
        if os.path.exists(os.path.join(a["out"], "checkpoint")):
            return [lafm, *sub, "--resume", a["out"], "--quiet"]
        argv = list(a["argv"])
        if "codes_from" in a:  # the policy has as many priors as the LAM that labelled its data has codes
            codes = json.load(open(a["codes_from"]))["config"]["model"]["num_codes"] if os.path.exists(a["codes_from"]) else "<C of the LAM>"
            argv += ["--set", f"model.num_codes={codes}"]
        return [lafm, *sub, *argv, "--out", a["out"], "--quiet"]
    if job.kind == "label":
        return [lafm, "lam", "label", "--checkpoint", a["lam"], "--dataset", a["dataset"], "--camera", f"observation.images.{CAMERA}",
                "--out", a["out"], "--quiet"]
    if job.kind in ("eval", "video"):
        return [sys.executable, os.path.abspath(__file__), "serve-eval", json.dumps(a)]
    if job.kind == "offline":
        code = f" --code-infer {a['code_infer']}" if a.get("code_infer") else ""
        code += f" --steps {a['steps']}" if a.get("steps") else ""
        code += f" --modes {a['modes']}" if a.get("modes") else ""
        return ["sh", "-c", f"mkdir -p {shlex.quote(os.path.dirname(a['result']))} && {shlex.quote(lafm)} eval-offline --checkpoint "
                f"{shlex.quote(a['run'])}{code} --json > {shlex.quote(a['result'])}.tmp && mv {shlex.quote(a['result'])}.tmp {shlex.quote(a['result'])}"]
    if job.kind == "priors":
        return [lafm, "analyze", "priors", "--checkpoint", a["run"], "--out", a["out"]]
    if job.kind == "field":
        return [analysis_bin(), "analyze", "field", "--checkpoint", a["run"], "--out", a["out"]]
    if job.kind == "keep":  # copied into a temporary folder, renamed into place
        tmp = shlex.quote(a["out"] + ".tmp")
        copy = " && ".join(f"mkdir -p $(dirname {tmp}/{f}) && cp {shlex.quote(a['run'] + '/' + f)} {tmp}/{f}" for f in KEPT)
        return ["sh", "-c", f"rm -rf {tmp} && {copy} && rm -rf {shlex.quote(a['out'])} && mv {tmp} {shlex.quote(a['out'])}"]
    raise ValueError(job.kind)


def finish(job):
    """Marks LAM and policy runs complete (their checkpoint reached the planned step count)."""
    if job.kind in ("lam", "train") and trained(job.args["out"], job.args["steps"]):
        open(os.path.join(job.args["out"], "DONE"), "w").close()


# --- plans -------------------------------------------------------------------------------------

@dataclass
class Arm:
    """One row of the ablation: what changes, for which methods (a change that applies to several
    methods applies to all of them), and on which labels."""
    name: str
    methods: tuple
    sets: tuple = ()
    labels: str = "labelled"
    steps: int = 3000
    code_infer: str = None
    note: str = ""


ARMS = [
    Arm("paper", ("lafm",), ("train.prior_lr_scale=1",), note="paper-faithful: one lr for every parameter, lambda1 = lambda2 = 1e-3"),
    Arm("teacher", ("lafm", "fm_lac"), ("model.code_train=\"label\"",), note="the LAM label's prior (code) in training, argmax at inference"),
    Arm("sample", ("lafm",), code_infer="sample", note="code drawn from the classifier's softmax at inference (same checkpoints)"),
    Arm("chunk", ("lafm",), ("model.prior_shape=\"chunk\"",), note="one prior per chunk element (H x A) instead of per action dimension"),
    Arm("muinit", ("lafm",), ("model.prior_init=\"code_mean\"",), note="mu_k initialised at the code's mean action (beyond the paper)"),
    Arm("chunk_muinit", ("lafm",), ("model.prior_shape=\"chunk\"", "model.prior_init=\"code_mean\""),
        note="chunk priors initialised at the code's mean action chunk (beyond the paper)"),
    Arm("sigma1", ("lafm",), ("model.learn_sigma=false",), note="sigma fixed at 1, mu learned only"),
    Arm("ce1e-2", ("lafm", "fm_lac"), ("model.lambda_ce=1e-2",), note="CE weight lambda1 = 1e-2"),
    Arm("ce1e-1", ("lafm", "fm_lac"), ("model.lambda_ce=1e-1",), note="CE weight lambda1 = 1e-1"),
    Arm("kl1e-2", ("lafm",), ("model.lambda_kl=1e-2",), note="KL weight lambda2 = 1e-2"),
    Arm("kl1e-1", ("lafm",), ("model.lambda_kl=1e-1",), note="KL weight lambda2 = 1e-1"),
    Arm("drop", ("lafm", "fm", "fm_lac"), ("data.drop_clamped_pairs=true",), note="frames whose LAM pair runs past the episode end left out of training"),
    Arm("c16", ("lafm", "fm_lac"), labels="labelled_c16", note="LAM codebook C = 16"),
    Arm("c32", ("lafm", "fm_lac"), labels="labelled_c32", note="LAM codebook C = 32"),
    Arm("gap0.5", ("lafm", "fm_lac"), labels="labelled_gap0.5", note="LAM pair gap 0.5 s (40 frames)"),
    Arm("gap1", ("lafm", "fm_lac"), labels="labelled_gap1", note="LAM pair gap 1 s (80 frames; the paper's)"),
    Arm("ood", ("lafm", "fm_lac"), labels="labelled_ood", note="LAM trained out of domain: on the 40 MT50 tasks outside MT10"),
    Arm("steps3x", ("lafm", "fm", "fm_lac"), steps=9000, note="3x the training steps (9000)"),
]
# LAM variants behind the label sets: (LAM overrides, demos it trains on).
LAMS = {"labelled": ((), "demos"), "labelled_c16": (("model.num_codes=16",), "demos"), "labelled_c32": (("model.num_codes=32",), "demos"),
        "labelled_gap0.5": (("pairs.seconds=0.5",), "demos"), "labelled_gap1": (("pairs.seconds=1.0",), "demos"),
        "labelled_ood": ((), "demos_ood")}


CONFIRM_BEST = 2  # pre-registered: the paper-faithful arm and the 2 LAFM arms of highest positive screen Δ are confirmed


def confirm_pick(deltas):
    """The arms to confirm, from {arm: LAFM screen success − the main LAFM seed-0 run's}; equal Δs (to 1e-9: the
    same episode count) keep the order of `deltas` (ARMS)."""
    best = sorted((a for a, d in deltas.items() if a != "paper" and d > 1e-9), key=lambda a: -round(deltas[a], 9))[:CONFIRM_BEST]
    return ["paper"] + best


SMOKE_ARMS = ("paper", "teacher", "sample", "muinit", "sigma1", "drop", "c16", "steps3x")


def screen_deltas(*dirs, smoke=False):
    """{arm: LAFM screen success − main LAFM seed 0} from the evaluations in the first of `dirs` holding each;
    None while any is missing."""
    path = lambda name: next((p for p in (f"{d}/evals/{name}.json" for d in dirs) if os.path.exists(p)), None)
    names = [a.name for a in ARMS if "lafm" in a.methods and (not smoke or a.name in SMOKE_ARMS)]
    if any(path(n) is None for n in ["lafm_s0"] + [f"lafm_{n}_s0" for n in names]):
        return None
    mean = lambda name: json.load(open(path(name)))["mean_success_rate"]
    return {n: mean(f"lafm_{n}_s0") - mean("lafm_s0") for n in names}


def run_name(method, arm, seed):
    return f"{method}{'_' + arm if arm else ''}_s{seed}"


def label_jobs(out, labels, lam_steps=LAM_STEPS):
    sets, demos = LAMS[labels]
    suffix = labels[len("labelled"):]
    lam = f"{out}/lam{suffix}"
    argv = ["--dataset", f"{out}/{demos}", "--camera", f"observation.images.{CAMERA}", "--preset", "tiny", "--set", f"model.image_size={SIZE}",
            "--set", f"pairs.seconds={LAM_SECONDS}", "--steps", str(lam_steps)]
    for s in sets:
        argv += ["--set", s]
    return [Job(f"lam{suffix}", "lam", {"out": lam, "argv": argv, "steps": lam_steps}, [demos]),
            Job(labels, "label", {"lam": lam, "dataset": f"{out}/demos", "out": f"{out}/{labels}"}, [f"lam{suffix}", "demos"])]


def policy_jobs(out, method, arm, seed, eval_seed, episodes, tasks="mt10"):
    """Train, evaluate (served), offline metrics and (lafm) prior statistics of one policy."""
    arm = arm or Arm("", (method,))
    name = run_name(method, arm.name, seed)
    base = run_name(method, "", seed) if arm.code_infer and not arm.sets else name  # inference-only arms reuse the checkpoint
    run = f"{out}/runs/{base}"
    codes_from = f"{out}/lam{arm.labels[len('labelled'):]}/checkpoint/config.json"
    jobs = []
    if base == name:
        argv = ["--preset", "tiny", "--method", method.replace("_", "-"), "--dataset", f"{out}/{arm.labels}", "--steps", str(arm.steps),
                "--seed", str(seed), "--set", f"model.backbone.image_size={SIZE}", "--set", f"data.cameras=[\"observation.images.{CAMERA}\"]"]
        if method == "lafm" and not any(s.startswith("model.prior_fit=") for s in arm.sets):
            argv += ["--set", "model.prior_fit=\"learned\""]  # the paper's priors (the presets fit them since issue 34)
        for s in arm.sets:
            argv += ["--set", s]
        train = {"out": run, "argv": argv, "steps": arm.steps}
        if method != "act":  # ACT has no priors or codes
            train["codes_from"] = codes_from
        jobs.append(Job(f"train {name}", "train", train, [arm.labels]))
    ev = {"run": run, "result": f"{out}/evals/{name}.json", "seed": seed, "benchmark_seed": eval_seed, "episodes": episodes,
          "tasks": tasks, "demos": f"{out}/demos", "code_infer": arm.code_infer}
    jobs.append(Job(f"eval {name}", "eval", ev, [f"train {base}"]))
    jobs.append(Job(f"offline {name}", "offline", {"run": run, "result": f"{out}/offline/{name}.json", "code_infer": arm.code_infer},
                    [f"train {base}"]))
    if base == name:
        if method == "lafm":
            jobs.append(Job(f"priors {name}", "priors", {"run": run, "out": f"{out}/priors/{name}"}, [f"train {name}"]))
    return jobs


def video_jobs(out, method, seed, eval_seed):
    """A short served evaluation of one trained policy that records its episodes as mp4 (`metaworld eval --video`)."""
    name = run_name(method, "", seed)
    ev = {"run": f"{out}/runs/{name}", "result": f"{out}/videos/{name}.json", "video": f"{out}/videos/{name}", "seed": seed,
          "benchmark_seed": eval_seed, "episodes": VIDEO_EPISODES, "tasks": VIDEO_TASKS, "demos": f"{out}/demos", "code_infer": None}
    return [Job(f"video {name}", "video", ev, [f"train {name}"])]


def mt10_plan(out, confirm, smoke=False, lafm_screen_only=False):
    """Main table, ACT, the screen's LAFM arms, the confirmation of `confirm`, the screen's FM/FM+LAC arms, in that
    order (jobs start in plan order); `lafm_screen_only` stops after the LAFM arms (what the pick needs)."""
    seeds, episodes, demos = (range(2), 2, 2) if smoke else (range(5), 50, 20)
    lam_steps = 30 if smoke else LAM_STEPS
    jobs = [Job("demos", "demos", {"tasks": "mt10", "episodes": demos, "out": f"{out}/demos"})]
    jobs += label_jobs(out, "labelled", lam_steps)
    main_table = lambda seeds: [j for seed in seeds for method in ("lafm", "fm", "fm_lac") for j in policy_jobs(out, method, None, seed, EVAL_SEED, episodes)]
    jobs += main_table(seeds)  # 1. main table, all five seeds (the verdict of issue 19 needs them)
    for seed in seeds[:3]:  # ACT, 3 seeds (issue 16)
        jobs += policy_jobs(out, "act", None, seed, EVAL_SEED, episodes)
    jobs.append(Job("demos_ood", "demos", {"tasks": "mt50-rest", "episodes": 1 if smoke else 10, "benchmark": "mt50", "out": f"{out}/demos_ood"}))
    for labels in LAMS:
        if labels != "labelled":
            jobs += label_jobs(out, labels, lam_steps)
    for method in ("lafm", "fm", "fm_lac"):  # rollout videos of the main table's seed-0 policies
        jobs += video_jobs(out, method, 0, EVAL_SEED)
    arms = [a for a in ARMS if a.name in SMOKE_ARMS] if smoke else ARMS
    # 2. screen: seed 0, same evaluation seed (the main table's seed-0 runs are its reference); every LAFM arm first,
    # since the confirmation's pick needs them only
    screen = lambda lafm: [j for arm in arms for m in arm.methods if (m == "lafm") == lafm for j in policy_jobs(out, m, arm, 0, EVAL_SEED, episodes)]
    jobs += screen(True)
    for name in [] if lafm_screen_only else confirm:  # 3. confirmation: new policy seeds, new evaluation benchmark seed
        arm = next((a for a in ARMS if a.name == name), None)
        if arm is None:
            sys.exit(f"error: --confirm {name}: no such arm (arms: {', '.join(a.name for a in ARMS)})")
        for seed in range(10, 15):
            for method in arm.methods:
                jobs += policy_jobs(out, method, arm, seed, CONFIRM_EVAL_SEED, episodes)
    if confirm and not lafm_screen_only:
        for seed in range(10, 15):
            for method in ("fm", "lafm"):
                jobs += policy_jobs(out, method, None, seed, CONFIRM_EVAL_SEED, episodes)
    jobs += [] if lafm_screen_only else screen(False)
    if smoke:
        for j in jobs:
            if j.kind == "train":
                j.args["steps"] = 30 * j.args["steps"] // 3000
                j.args["argv"][j.args["argv"].index("--steps") + 1] = str(j.args["steps"])
    return dedupe(jobs)


def mt50_plan(out, chosen, episodes=20, mt10_out="runs/mt10"):
    """Issue 20: every MT50 task, FM and LAFM in the configuration chosen on MT10 (5 seeds each), ACT,
    LAFM paper-faithful and FM+LAC (3 seeds), trained for as many passes over the demos as the MT10 runs."""
    arm = next((a for a in ARMS if a.name == chosen), None) if chosen else Arm("", ("lafm",))
    if arm is None:
        sys.exit(f"error: --chosen {chosen}: no such arm (arms: {', '.join(a.name for a in ARMS)})")
    frames = lambda d: json.load(open(f"{d}/meta/info.json"))["total_frames"]
    jobs = [Job("demos", "demos", {"tasks": "mt50", "episodes": 10, "out": f"{out}/demos"})]
    mt10_summary = os.path.join(ROOT, "experiments", "results", "mt10", "summaries.json")  # MT10's demo count, archived
    if os.path.exists(f"{mt10_out}/demos/meta/info.json"):
        mt10_frames = frames(f"{mt10_out}/demos")
    else:
        mt10_frames = json.load(open(mt10_summary))["demos"]["frames"] if os.path.exists(mt10_summary) else None
    if not os.path.exists(f"{out}/demos/meta/info.json") or mt10_frames is None:
        steps = None  # known once the demos exist
    else:  # same epochs: steps_50 / frames_50 = steps_10 / frames_10
        steps = round(arm.steps * frames(f"{out}/demos") / mt10_frames)
    jobs += label_jobs(out, arm.labels if arm.labels in LAMS and LAMS[arm.labels][1] == "demos" else "labelled")
    if steps is None:
        return jobs
    scaled = lambda a: Arm(a.name, a.methods, a.sets, a.labels, steps, a.code_infer, a.note)
    for seed in range(5):
        for method in ("fm", "lafm"):
            jobs += policy_jobs(out, method, scaled(arm) if method in arm.methods else None, seed, EVAL_SEED, episodes, "mt50")
    paper = next(a for a in ARMS if a.name == "paper")
    for seed in range(3):
        jobs += policy_jobs(out, "lafm", scaled(paper), seed, EVAL_SEED, episodes, "mt50")
        jobs += policy_jobs(out, "fm_lac", scaled(arm) if "fm_lac" in arm.methods else None, seed, EVAL_SEED, episodes, "mt50")
    # ACT last (3 seeds, the main configuration's steps): its ResNet18 trains at ~1/6 of the
    # policies' rate here (~2.5 h a seed on one core, 87 min alone with --jobs 1 --threads 2), and the issue's
    # comparison is FM vs LAFM.
    for seed in range(3):
        jobs += policy_jobs(out, "act", None, seed, EVAL_SEED, episodes, "mt50")
    for j in jobs:
        if j.kind == "train" and j.args["steps"] != steps:
            j.args["steps"] = steps
            i = j.args["argv"].index("--steps")
            j.args["argv"][i + 1] = str(steps)
    return dedupe(jobs)


# Issue 34: priors that cannot collapse (docs/results/metaworld_mt50_priors.md, pre-registered there). Every LAFM arm
# takes one learning rate for all parameters (train.prior_lr_scale = 1), as the paper does.
PRIOR_ARMS = [
    Arm("paper", ("lafm",), ("train.prior_lr_scale=1",), note="paper-faithful: priors learned, lambda1 = lambda2 = 1e-3"),
    Arm("moments", ("lafm",), ("train.prior_lr_scale=1", "model.prior_fit=\"moments\""),
        note="mu_k, sigma_k = per-code mean and std of the normalised training actions, no gradient (the primary arm)"),
    Arm("floor", ("lafm",), ("train.prior_lr_scale=1", "model.sigma_floor=0.5"), note="learned priors, sigma_k >= 0.5 x the code's action std"),
    Arm("codesample", ("lafm",), ("train.prior_lr_scale=1", "model.code_train=\"sample\""),
        note="learned priors, the training code drawn from the classifier's softmax"),
    Arm("kldetached", ("lafm",), ("train.prior_lr_scale=1", "model.kl_probs=\"detached\"", "model.lambda_kl=0.1"),
        note="learned priors, lambda2 = 0.1 with the softmax detached in R_KL (screened on MT10 only)"),
]
PRIOR_SCREEN = ("moments", "floor", "codesample")  # on MT50, seed 0, with fm and paper as references
PRIOR_CHALLENGERS = ("floor", "codesample")  # confirmed beside moments only if its screen success is above moments'
PRIOR_CONFIRM_SEEDS = range(10, 15)


def prior_arm(name, steps):
    a = next(a for a in PRIOR_ARMS if a.name == name)
    return Arm(a.name, a.methods, a.sets, a.labels, steps, a.code_infer, a.note)


def priors_pick(success):
    """The arms to confirm (pre-registered): moments always, plus the challenger (floor or codesample, and kldetached
    where it entered the screen) whose screen success is highest, if that is above moments'. `success`: {arm: mean
    screen success}."""
    rivals = [a for a in PRIOR_CHALLENGERS + ("kldetached",) if a in success]
    best = max(rivals, key=lambda a: (success[a], -rivals.index(a)), default=None)
    return ["moments"] + ([best] if best is not None and success[best] > success["moments"] + 1e-9 else [])


def diagnostics(jobs, out):
    """`jobs` plus, per flow-policy training run, the vector-field diagnostics (`analyze field`) and a copy of its
    checkpoint (`keep`, a few MB at the tiny preset) in the archive, so the diagnostics can be rerun later."""
    extra = []
    for j in jobs:
        if j.kind == "train" and "/act_s" not in j.args["out"]:
            run = j.args["out"]
            name, base = os.path.basename(run), os.path.dirname(os.path.dirname(run))  # the run, its study folder
            extra += [Job(j.name.replace("train ", "field ", 1), "field", {"run": run, "out": f"{base}/field/{name}"}, [j.name]),
                      Job(j.name.replace("train ", "keep ", 1), "keep", {"run": run, "out": f"{base}/checkpoints/{name}"}, [j.name])]
    return jobs + extra


def prefixed(jobs, prefix):
    """The jobs of a sub-study (its own demos, LAM and labels) with names that cannot clash with the main study's."""
    for j in jobs:
        j.name, j.deps = f"{prefix}{j.name}", [f"{prefix}{d}" for d in j.deps]
    return jobs


def mt50_priors_plan(out, screen=PRIOR_SCREEN, confirm=(), mt10_out="runs/mt10", episodes=20):
    """Issue 34: the MT50 screen of `screen` (seed 0, benchmark seed 1000, with fm and paper retrained as references),
    the MT10 screen of kldetached against moments (9000 steps, the MT10 steps3x budget), then 5 new seeds (10..14,
    benchmark seed 2000) of the `confirm` arms (priors_pick of the screen), fm and paper. The MT50 runs train as many
    steps as issue 20's (the passes over the data of MT10's 9000 steps)."""
    frames = lambda d: json.load(open(f"{d}/meta/info.json"))["total_frames"]
    jobs = [Job("demos", "demos", {"tasks": "mt50", "episodes": 10, "out": f"{out}/demos"})]
    jobs += label_jobs(out, "labelled")
    mt10 = f"{out}/mt10"
    sub = [Job("demos", "demos", {"tasks": "mt10", "episodes": 20, "out": f"{mt10}/demos"})] + label_jobs(mt10, "labelled")
    for name in ("moments", "kldetached"):
        sub += policy_jobs(mt10, "lafm", prior_arm(name, 9000), 0, EVAL_SEED, 50)
    sub = prefixed(sub, "mt10/")
    mt10_summary = os.path.join(ROOT, "experiments", "results", "mt10", "summaries.json")
    if os.path.exists(f"{mt10_out}/demos/meta/info.json"):
        mt10_frames = frames(f"{mt10_out}/demos")
    else:
        mt10_frames = json.load(open(mt10_summary))["demos"]["frames"] if os.path.exists(mt10_summary) else None
    if not os.path.exists(f"{out}/demos/meta/info.json") or mt10_frames is None:
        return diagnostics(jobs + sub, out)  # the MT50 training length is known once its demos exist
    steps = round(9000 * frames(f"{out}/demos") / mt10_frames)
    refs = lambda seed, ev: (policy_jobs(out, "fm", Arm("", ("fm",), steps=steps), seed, ev, episodes, "mt50")
                             + policy_jobs(out, "lafm", prior_arm("paper", steps), seed, ev, episodes, "mt50"))
    jobs += refs(0, EVAL_SEED)
    jobs += [j for arm in screen for j in policy_jobs(out, "lafm", prior_arm(arm, steps), 0, EVAL_SEED, episodes, "mt50")]
    jobs += sub
    for seed in PRIOR_CONFIRM_SEEDS if confirm else ():
        for name in confirm:
            jobs += policy_jobs(out, "lafm", prior_arm(name, steps), seed, CONFIRM_EVAL_SEED, episodes, "mt50")
        jobs += refs(seed, CONFIRM_EVAL_SEED)
    return dedupe(diagnostics(dedupe(jobs), out))


def priors_screen(*dirs):
    """(the MT50 screen's arms, {arm: mean success} or None while an evaluation is missing), reading the first of `dirs`
    that holds each evaluation. kldetached joins the MT50 screen only if it beat moments on MT10; the arms are None until
    both MT10 evaluations exist."""
    path = lambda rel: next((p for p in (f"{d}/{rel}" for d in dirs) if os.path.exists(p)), None)
    mean = lambda rel: json.load(open(path(rel)))["mean_success_rate"]
    if any(path(f"mt10/evals/lafm_{a}_s0.json") is None for a in ("moments", "kldetached")):
        return None, None
    arms = PRIOR_SCREEN + (("kldetached",) if mean("mt10/evals/lafm_kldetached_s0.json") > mean("mt10/evals/lafm_moments_s0.json") + 1e-9 else ())
    if any(path(f"evals/lafm_{a}_s0.json") is None for a in arms):
        return arms, None
    return arms, {a: mean(f"evals/lafm_{a}_s0.json") for a in arms}


def run_priors(out, archive, parallel, threads, read_only):
    """Issue 34's study in its three phases (each resumable): the screen, the screen widened by kldetached if it beat
    moments on MT10, then the pre-registered confirmation."""
    plan = lambda screen=PRIOR_SCREEN, confirm=(): mt50_priors_plan(out, screen, confirm)
    if read_only:
        arms, success = priors_screen(out, *([archive] if archive else []))
        confirm = priors_pick(success) if success else ()
        return run_plan(plan(arms or PRIOR_SCREEN, confirm), out, parallel, True, archive, threads)
    if not any(j.kind == "train" and not j.name.startswith("mt10/") for j in plan()):
        rc = run_plan(plan(), out, parallel, False, archive, threads)  # the demos first: they fix the training length
        if rc:
            return rc
    rc = run_plan(plan(), out, parallel, False, archive, threads)
    arms, success = priors_screen(out, *([archive] if archive else []))
    if rc or arms is None:
        return rc or 1
    if success is None:
        stamp(f"the MT10 screen widens the MT50 screen to {', '.join(arms)}")
        rc = run_plan(plan(arms), out, parallel, False, archive, threads)
        arms, success = priors_screen(out, *([archive] if archive else []))
        if rc or success is None:
            return rc or 1
    confirm = priors_pick(success)
    stamp(f"screen {json.dumps(success)}: confirming {', '.join(confirm)}")
    return run_plan(plan(arms, confirm), out, parallel, False, archive, threads)


# Issue 35 (docs/results/metaworld_mm.md, pre-registered there) and issue 36 (docs/results/rtc_metaworld.md): multimodal
# demonstrations. LAFM arms fit their priors to the data (issue 34's primary arm, `moments`); the strategy-label
# reference trains on the recorded strategy (C = K = 3) instead of the LAM's codes.
MM_ARMS = {
    "moments": ("train.prior_lr_scale=1", "model.prior_fit=\"moments\""),
    "style": ("train.prior_lr_scale=1", "model.prior_fit=\"moments\"", "data.label_column=\"style\"", "model.num_codes=3"),
    "paper": ("train.prior_lr_scale=1",),
    # The steering amendment (FM+LAC only): the decoder is conditioned on the recorded strategy in training.
    "style_label": ("data.label_column=\"style\"", "model.num_codes=3", "model.code_train=\"label\""),
}
STEER = ("lafm_style", "fm_lac_style_label")  # the pre-registered steering runs, then the amendment's
MM_STEPS = (1, 2, 4, 10)  # Euler steps every policy is evaluated at (evaluation only)
MM_EPISODES = 50
MM_SEEDS, MM_FEW = range(5), range(3)
# Real-time chunking cells (issue 36): (name, mode, latency D, execute S, jacobian); sync is latency-free.
RTC_CELLS = [("sync", "sync", 0, 5, True), ("naive_d2", "naive", 2, 5, True), ("rtc_d2", "rtc", 2, 5, True),
             ("naive_d4", "naive", 4, 5, True), ("rtc_d4", "rtc", 4, 5, True), ("rtcid_d4", "rtc", 4, 5, False),
             ("naive_d4_s6", "naive", 4, 6, True), ("rtc_d4_s6", "rtc", 4, 6, True)]
RTC_TRACE = 2  # naive_d4 and rtc_d4 keep the first 2 episodes' actions per task (the page's trajectory figure)


def mm_study(out, prefix, tasks, benchmark, ref_frames, methods, multimodal=True, steps_at=MM_STEPS):
    """One demo set of issue 35: demos, LAM, labels, then every (method, arm, seeds) of `methods`, trained for the
    passes over the data of MT10's 9000-step runs (`ref_frames` frames) and evaluated at each Euler-step count on
    benchmark seed 2000 (50 episodes per task; with --strategies on multimodal demos) at each of `steps_at`."""
    base = f"{out}/{prefix}"
    demos = {"tasks": tasks, "episodes": 20, "out": f"{base}/demos"} | ({"style": "multimodal"} if multimodal else {}) \
        | ({"benchmark": benchmark} if benchmark else {})
    jobs = [Job("demos", "demos", demos)] + label_jobs(base, "labelled")
    info = f"{base}/demos/meta/info.json"
    if not os.path.exists(info):
        return prefixed(jobs, prefix + "/")
    steps = max(9000, round(9000 * json.load(open(info))["total_frames"] / ref_frames))
    for method, arm, seeds in methods:
        for seed in seeds:
            a = Arm(arm or "", (method,), MM_ARMS.get(arm, ()), steps=steps)
            js = policy_jobs(base, method, a if arm else Arm("", (method,), steps=steps), seed, CONFIRM_EVAL_SEED, MM_EPISODES, tasks)
            name = run_name(method, arm, seed)
            train = next(j for j in js if j.kind == "train")
            if arm in ("style", "style_label"):  # the strategy column's C, not the LAM's
                train.args.pop("codes_from", None)
            jobs.append(train)
            jobs += [j for j in js if j.kind == "priors"]
            for k in steps_at:
                ev = dict(next(j for j in js if j.kind == "eval").args, result=f"{base}/evals/{name}_k{k}.json", steps=k,
                          strategies=multimodal)
                if benchmark:
                    ev["benchmark"] = benchmark
                jobs.append(Job(f"eval {name}_k{k}", "eval", ev, [train.name]))
                off = {"run": train.args["out"], "result": f"{base}/offline/{name}_k{k}.json", "steps": k}
                if multimodal:
                    off["modes"] = "style"
                jobs.append(Job(f"offline {name}_k{k}", "offline", off, [train.name]))
    return prefixed(diagnostics(dedupe(jobs), base), prefix + "/")


def mm_plan(out, mt10_frames=None):
    """Issues 35 and 36: MT10-MM (FM, LAFM moments and strategy-label LAFM x 5 seeds; LAFM paper-faithful and FM+LAC
    x 3), the same MT10 tasks on deterministic demos (FM and LAFM moments x 5, seeds 10..14 as MT10's confirmation),
    Wall-MM (FM, LAFM moments, strategy-label LAFM x 5), steering the strategy-label policy by code, and the
    real-time-chunking cells on MT10-MM's FM and LAFM moments seeds 0..2."""
    summary = os.path.join(ROOT, "experiments", "results", "mt10", "summaries.json")
    ref = mt10_frames or json.load(open(summary))["demos"]["frames"]
    main = [("fm", None, MM_SEEDS), ("lafm", "moments", MM_SEEDS), ("lafm", "style", MM_SEEDS), ("lafm", "paper", MM_FEW),
            ("fm_lac", None, MM_FEW)]
    jobs = mm_study(out, "mt10mm", "mt10", None, ref, main)
    jobs += mm_study(out, "det", "mt10", None, ref, [("fm", None, range(10, 15)), ("lafm", "moments", range(10, 15))], multimodal=False)
    jobs += mm_study(out, "wallmm", "wall", "mt50", ref, [("fm", None, MM_SEEDS), ("lafm", "moments", MM_SEEDS), ("lafm", "style", MM_SEEDS)])
    jobs += mm_study(out, "mt10mm", "mt10", None, ref, [("fm_lac", "style_label", MM_FEW)], steps_at=(10,))
    base = f"{out}/mt10mm"
    if any(j.name == "mt10mm/train lafm_style_s0" for j in jobs):
        for seed, run, k in ((s, r, k) for r in STEER for s in MM_FEW for k in range(3)):  # steering: command each code
            name = f"{run}_s{seed}"
            ev = {"run": f"{base}/runs/{name}", "result": f"{base}/evals/{name}_code{k}.json", "seed": seed, "benchmark_seed": CONFIRM_EVAL_SEED,
                  "episodes": 20, "tasks": "mt10", "demos": f"{base}/demos", "code": k, "strategies": True}
            jobs.append(Job(f"mt10mm/eval {name}_code{k}", "eval", ev, [f"mt10mm/train {name}"]))
        for method, arm in (("fm", None), ("lafm", "moments")):
            for seed in MM_FEW:
                name = run_name(method, arm, seed)
                for cell, mode, d, s_, jac in RTC_CELLS:
                    ev = {"run": f"{base}/runs/{name}", "result": f"{base}/rtc/{name}_{cell}.json", "seed": seed,
                          "benchmark_seed": CONFIRM_EVAL_SEED, "episodes": MM_EPISODES, "tasks": "mt10", "demos": f"{base}/demos",
                          "mode": mode, "latency": d, "execute": s_, "jacobian": jac, "strategies": True,
                          "trace": RTC_TRACE if cell in ("naive_d4", "rtc_d4") else 0}
                    jobs.append(Job(f"mt10mm/rtc {name}_{cell}", "eval", ev, [f"mt10mm/train {name}"]))
    # Train everything first (with the seconds-long diagnostics and checkpoint copies), then the RTC cells (all issue 36
    # needs), the 10-step evaluations, steering, then 1, 2 and 4 steps, each first for the named questions' runs; the
    # steering amendment (added after the pre-registered steering result) comes last.
    def order(j):
        if "_style_label_s" in j.name:
            return (9, 0)
        if j.kind in ("demos", "lam", "label", "train", "field", "keep"):
            return (0, 0)
        if "/rtc " in j.name:
            return (1, 0)
        named = 0 if any(f" {key}_s" in j.name for key in ("fm", "lafm_moments")) else 1
        k = next((k for k in MM_STEPS if j.name.endswith(f"_k{k}")), None)
        return (2, 0) if k == 10 else (3, 0) if k is None else (4 + MM_STEPS.index(k), named)
    return sorted(dedupe(jobs), key=order)


def dedupe(jobs):
    seen, out = set(), []
    for j in jobs:
        if j.name not in seen:
            seen.add(j.name)
            out.append(j)
    return out


# --- runner ------------------------------------------------------------------------------------

def run_plan(jobs, out, parallel, dry_run, archive=None, threads=1):
    by_name = {j.name: j for j in jobs}
    for j in jobs:
        missing = [d for d in j.deps if d not in by_name]
        assert not missing, f"{j.name}: unknown dependencies {missing}"
    rel = lambda path: os.path.relpath(path, out)
    if archive and not dry_run:
        for j in jobs:
            for f in archived(j):
                sync(archive, out, rel(f))
    done = {j.name for j in jobs if os.path.exists(done_path(j, out)) or (dry_run and archive and all(
        os.path.exists(os.path.join(archive, rel(f))) for f in archived(j)) and archived(j))}
    todo = {j.name for j in needed(jobs, done)}
    if dry_run:
        for j in jobs:
            state = "done " if j.name in done else "todo " if j.name in todo else "skip "
            print(f"{state} {j.name}: {shlex.join(command(j))}")
        return 0
    restored = restore_trained(jobs, out) if archive else []
    for name in restored:
        stamp(f"restored {name} from the archive's checkpoint")
    done = settled(jobs, out, todo, restored)
    for d in ("logs", "runs", "evals", "videos", "offline", "priors", "field", "checkpoints", "rtc"):
        os.makedirs(f"{out}/{d}", exist_ok=True)
    if archive:
        os.makedirs(archive, exist_ok=True)
    failed, running = set(), {}
    stop = {"now": False}

    def on_signal(sig, _):
        stop["now"] = True
        for p, _, _ in running.values():
            p.send_signal(signal.SIGINT)

    signal.signal(signal.SIGINT, on_signal)
    signal.signal(signal.SIGTERM, on_signal)
    t0 = time.time()
    while True:
        for name, (p, log, _) in list(running.items()):
            if p.poll() is not None:
                log.close()
                started = running.pop(name)[2]
                job = by_name[name]
                finish(job)
                line = json.dumps({"job": name, "start": round(started), "end": round(time.time()), "rc": p.returncode,
                                   "threads": threads}) + "\n"
                for d in [out] + ([archive] if archive else []):
                    with open(f"{d}/jobs.jsonl", "a") as f:
                        f.write(line)
                if archive and p.returncode == 0:
                    for f in archived(job):
                        sync(out, archive, rel(f))
                if os.path.exists(done_path(job, out)):
                    done.add(name)
                    stamp(f"done {name} ({len(done)}/{len(jobs)})")
                else:
                    failed.add(name)
                    stamp(f"FAILED {name} (rc {p.returncode}): see {out}/logs/{slug(name)}.log")
        if stop["now"] and not running:
            stamp("interrupted; rerun the same command to continue")
            return 130
        ready = [j for j in jobs if j.name not in done | failed and j.name not in running and all(d in done for d in j.deps)]
        while ready and len(running) < parallel and not stop["now"]:
            job = ready.pop(0)
            if job.kind == "train" and not os.path.exists(os.path.join(job.args["out"], "checkpoint")) and os.path.isdir(job.args["out"]):
                subprocess.run(["rm", "-r", job.args["out"]], check=True)  # interrupted before its first checkpoint: nothing to keep
            log = open(f"{out}/logs/{slug(job.name)}.log", "a")
            env = dict(os.environ, RAYON_NUM_THREADS=str(threads), MUJOCO_GL="egl")
            stamp(f"start {job.name}")
            proc = subprocess.Popen(["nice", "-n", "10", *command(job)], stdout=log, stderr=subprocess.STDOUT, env=env, cwd=ROOT)
            running[job.name] = (proc, log, time.time())
        if not running:
            left = [j.name for j in jobs if j.name not in done]
            stamp(f"{len(done)}/{len(jobs)} jobs done in {(time.time() - t0) / 3600:.2f} h" + (f"; failed: {', '.join(sorted(failed))}" if failed else "")
                  + (f"; not run: {len(left) - len(failed)}" if len(left) > len(failed) else ""))
            return 1 if failed else 0
        time.sleep(2)


def record_chosen(archive, chosen, read_only):
    """MT50's configuration in `archive/plan.json` (the report's main table reads it); a rerun with another one is refused."""
    if not archive:
        return
    path = os.path.join(archive, "plan.json")
    if os.path.exists(path):
        with open(path) as f:
            was = json.load(f).get("chosen")
        if was != chosen:
            sys.exit(f"error: {path} says this MT50 study runs --chosen {was}, not {chosen}: one configuration per study")
    elif not read_only:
        os.makedirs(archive, exist_ok=True)
        with open(path, "w") as f:
            json.dump({"chosen": chosen}, f)


def slug(name):
    return name.replace(" ", "_").replace("/", "_")


def stamp(msg):
    print(f"[{time.strftime('%H:%M:%S')}] {msg}", flush=True)


def serve_eval(spec):
    """Starts `lafm serve` on a free port, runs `metaworld eval` against it, stops the server."""
    a = json.loads(spec)
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    serve = [lafm_bin(), "serve", "--checkpoint", a["run"], "--port", str(port), "--seed", str(a["seed"]), "--quiet"]
    if a.get("code_infer"):
        serve += ["--code-infer", a["code_infer"]]
    if a.get("steps"):
        serve += ["--steps", str(a["steps"])]
    if a.get("mode") == "rtc":
        serve += ["--rtc", "--rtc-jacobian", "true" if a.get("jacobian", True) else "false"]
    server = subprocess.Popen(serve)
    try:
        for _ in range(300):
            try:
                urllib.request.urlopen(f"http://127.0.0.1:{port}/healthz", timeout=1)
                break
            except OSError:
                if server.poll() is not None:
                    sys.exit(f"lafm serve exited with {server.returncode}")
                time.sleep(0.2)
        os.makedirs(os.path.dirname(a["result"]), exist_ok=True)
        ev = [f"{SIM}/metaworld", "eval", "--server", f"ws://127.0.0.1:{port}", "--tasks", a["tasks"], "--episodes", str(a["episodes"]),
              "--benchmark-seed", str(a["benchmark_seed"]), "--disjoint-from", a["demos"], "--size", str(SIZE), "--max-steps", str(MAX_STEPS),
              "--out", a["result"]]
        if a.get("video"):
            ev += ["--video", a["video"], "--video-episodes", str(a["episodes"])]
        if a.get("benchmark"):
            ev += ["--benchmark", a["benchmark"]]
        if a.get("code") is not None:
            ev += ["--code", str(a["code"])]
        if a.get("mode"):
            ev += ["--mode", a["mode"], "--latency", str(a.get("latency", 0)), "--execute", str(a["execute"])]
        if a.get("strategies"):
            ev += ["--strategies"]
        if a.get("trace"):
            ev += ["--trace", str(a["trace"])]
        sys.exit(subprocess.run(ev).returncode)
    finally:
        server.terminate()
        server.wait()


def main():
    if len(sys.argv) > 2 and sys.argv[1] == "serve-eval":
        return serve_eval(sys.argv[2])
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("plan", nargs="+", help="mt10 | mt50 | mt50_priors | status PLAN")
    ap.add_argument("--out")
    ap.add_argument("--jobs", type=int, default=2, help="jobs at a time")
    ap.add_argument("--threads", type=int, default=1, help="threads per job (e.g. --jobs 1 --threads 2 to finish one long run sooner)")
    ap.add_argument("--confirm", default="", help="mt10: comma-separated arms to confirm with 5 new seeds on a new evaluation seed, "
                    "or 'auto': the pre-registered pick from the screen (see confirm_pick)")
    ap.add_argument("--chosen", default="", help="mt50: the arm chosen on MT10 (default: the main-table configuration)")
    ap.add_argument("--dry-run", action="store_true", help="list the jobs and their commands")
    ap.add_argument("--archive", help="where the small final outputs are kept and restored from (default experiments/results/PLAN; 'none': nowhere)")
    ap.add_argument("--smoke", action="store_true", help="mt10: the whole graph at toy size (2 demos, 30 steps, 2 episodes) to check the plumbing")
    a = ap.parse_args()
    status = a.plan[0] == "status"
    name = a.plan[-1]
    out = os.path.abspath(a.out or f"runs/{name}{'_smoke' if a.smoke else ''}")
    confirm = [c for c in a.confirm.split(",") if c]
    archive = None if a.smoke or a.archive == "none" else os.path.abspath(a.archive or os.path.join(ROOT, "experiments", "results", name))
    if not os.path.exists(lafm_bin()):
        sys.exit(f"error: {lafm_bin()} not found: cargo build --release (or set LAFM)")
    if name == "mt10" and confirm == ["auto"]:
        deltas = screen_deltas(out, *([archive] if archive else []), smoke=a.smoke)
        if deltas is None:
            if status or a.dry_run:
                sys.exit("error: --confirm auto: the LAFM arms of the screen are not all evaluated yet")
            stamp("--confirm auto: the LAFM arms of the screen first, then the pick")
            rc = run_plan(mt10_plan(out, [], a.smoke, lafm_screen_only=True), out, a.jobs, False, archive, a.threads)
            if rc:
                return rc
            deltas = screen_deltas(out, smoke=a.smoke)
            if deltas is None:
                sys.exit(f"error: --confirm auto: LAFM screen evaluations missing in {out}/evals after the screen ran")
        confirm = confirm_pick(deltas)
        stamp(f"--confirm auto: {', '.join(confirm)}")
    if name == "mt10":
        jobs = mt10_plan(out, confirm, a.smoke)
    elif name == "mt50":
        jobs = mt50_plan(out, a.chosen)
        record_chosen(archive, a.chosen or None, status or a.dry_run)
    elif name == "mt50_priors":
        return run_priors(out, archive, a.jobs, a.threads, status or a.dry_run)
    elif name == "mm":
        jobs = mm_plan(out)
        if not status and not a.dry_run and not any(j.kind == "train" for j in jobs):
            rc = run_plan(jobs, out, a.jobs, False, archive, a.threads)  # the demos fix the training lengths: then plan again
            if rc:
                return rc
            jobs = mm_plan(out)
        if not status and not a.dry_run and any(j.kind == "train" for j in jobs) and not all(
                os.path.exists(f"{out}/{p}/demos/meta/info.json") for p in ("mt10mm", "det", "wallmm")):
            rc = run_plan([j for j in jobs if j.kind == "demos"], out, a.jobs, False, archive, a.threads)
            if rc:
                return rc
            jobs = mm_plan(out)
    else:
        sys.exit(f"error: unknown plan {name} (mt10, mt50, mt50_priors, mm)")
    if name == "mt50" and not status and not a.dry_run and not any(j.kind == "train" for j in jobs):
        rc = run_plan(jobs, out, a.jobs, False, archive, a.threads)  # MT50's training length needs its demos: then plan again
        if rc:
            return rc
        jobs = mt50_plan(out, a.chosen)
    return run_plan(jobs, out, a.jobs, a.dry_run or status, archive, a.threads)


if __name__ == "__main__":
    sys.exit(main())
