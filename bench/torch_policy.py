"""PyTorch eager counterpart of `lafm bench train|infer` (dev-time, not CI).

The model is tools/reference/policy_reference.py's (same architecture and parameter names as
crates/lafm/src/policy), built from the model config and shapes that `lafm bench --json` reports,
so both sides time the same network on the same batch:

    python bench/torch_policy.py --what train --config report.json --threads 1 --iterations 5

Prints one JSON object with the median step time (train: forward, backward, clip + AdamW phases).
"""

import argparse
import json
import pathlib
import statistics
import sys
import time

import torch
import torch.nn.functional as F

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "tools/reference"))
import policy_reference as ref  # noqa: E402


def build(report, device):
    m, shapes = dict(report["model"]), report["shapes"]
    spec = dict(cameras=["cam"] * shapes["cameras"], image_size=shapes["image_size"],
                state_dim=shapes["state_dim"], action_dim=shapes["action_dim"])
    torch.manual_seed(0)
    model = ref.Policy(report["method"], m, spec).to(device)
    return model, m, spec


def batch(m, spec, shapes, bs, device):
    g = torch.Generator().manual_seed(0)
    s, h, a = spec["image_size"], m["horizon"], spec["action_dim"]
    images = [torch.rand(bs, 3, s, s, generator=g) for _ in spec["cameras"]]
    out = dict(images=images, text=torch.randn(bs, m["text"]["dim"], generator=g),
               state=torch.randn(bs, spec["state_dim"], generator=g), actions=torch.randn(bs, h, a, generator=g),
               pad=torch.zeros(bs, h), labels=torch.randint(0, shapes["num_labels"], (bs,), generator=g))
    return {k: [t.to(device) for t in v] if isinstance(v, list) else v.to(device) for k, v in out.items()}


def sync(device):
    if device.type == "cuda":
        torch.cuda.synchronize()


def tau_draw(bs, device):
    return (0.999 * torch.distributions.Beta(1.0, 1.5).sample((bs,))).to(device)


def train(report, args, device):
    model, m, spec = build(report, device)
    b = batch(m, spec, report["shapes"], report["batch_size"], device)
    t = report["train"]
    opt = torch.optim.AdamW(model.parameters(), lr=t["lr"], betas=tuple(t["betas"]), eps=t["eps"],
                            weight_decay=t["weight_decay"])
    model.train()
    times, phases = [], [[], [], []]
    bs, h, a = report["batch_size"], m["horizon"], spec["action_dim"]
    for i in range(args.iterations + 1):
        sync(device)
        t0 = time.perf_counter()
        zeta, tau = torch.randn(bs, h, a, device=device), tau_draw(bs, device)
        out = model.loss(b["images"], b["text"], b["state"], b["actions"], b["pad"], b["labels"], zeta, tau)
        out["total"].item()
        t1 = time.perf_counter()
        opt.zero_grad(set_to_none=True)
        out["total"].backward()
        sync(device)
        t2 = time.perf_counter()
        torch.nn.utils.clip_grad_norm_(model.parameters(), t["grad_clip"])
        opt.step()
        sync(device)
        t3 = time.perf_counter()
        if i > 0:
            times.append(t3 - t0)
            for p, d in zip(phases, (t1 - t0, t2 - t1, t3 - t2)):
                p.append(d)
    med = statistics.median(times)
    return dict(what="train", median_s=med, min_s=min(times), steps_per_s=1 / med,
                phases_s=[statistics.median(p) for p in phases])


def infer(report, args, device):
    model, m, spec = build(report, device)
    b = batch(m, spec, report["shapes"], 1, device)
    model.eval()
    times = []
    for i in range(args.iterations + 1):
        zeta = torch.randn(1, m["horizon"], spec["action_dim"], device=device)
        sync(device)
        t0 = time.perf_counter()
        x = model.sample(b["images"], b["text"], b["state"], zeta, steps=10)
        x.cpu()
        t1 = time.perf_counter()
        if i > 0:
            times.append(t1 - t0)
    med = statistics.median(times)
    return dict(what="infer", median_s=med, min_s=min(times), ms_per_chunk=med * 1e3)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--what", choices=["train", "infer"], required=True)
    p.add_argument("--config", required=True, help="`lafm bench ... --json` output (model config and shapes)")
    p.add_argument("--iterations", type=int, default=5)
    p.add_argument("--threads", type=int, required=True)
    p.add_argument("--device", default="cpu")
    args = p.parse_args()
    torch.set_num_threads(args.threads)
    device = torch.device(args.device)
    report = json.loads(pathlib.Path(args.config).read_text())
    r = (train if args.what == "train" else infer)(report, args, device)
    r.update(torch=torch.__version__, threads=torch.get_num_threads(), device=str(device))
    print(json.dumps(r))


if __name__ == "__main__":
    main()
