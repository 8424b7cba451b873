"""Times LeRobot 0.4.4's ACTPolicy the way `lafm bench act` times ours: the training loss forward
(CVAE posterior, L1 + KL) and its backward at a batch size, and one chunk at batch 1 (eval, z = 0),
medians after one warm-up; MetaWorld shapes (39-d state, 4-d action), random weights and inputs.

    .venv-act/bin/python tools/reference/act_timing.py --preset tiny --batch-size 16 --json
"""
import argparse
import json
import statistics
import time

import torch

from lerobot.configs.types import FeatureType, PolicyFeature
from lerobot.policies.act.configuration_act import ACTConfig
from lerobot.policies.act.modeling_act import ACTPolicy

# lafm's ActConfig::preset values (crates/lafm/src/policy/act/mod.rs).
PRESETS = {
    "tiny": dict(dim_model=64, dim_feedforward=128, n_heads=4, n_encoder_layers=2, n_decoder_layers=1, n_vae_encoder_layers=2, dropout=0.0),
    "paper": dict(dim_model=512, dim_feedforward=3200, n_heads=8, n_encoder_layers=4, n_decoder_layers=1, n_vae_encoder_layers=4, dropout=0.1),
}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--preset", default="tiny", choices=PRESETS)
    ap.add_argument("--image-size", type=int, default=64)
    ap.add_argument("--batch-size", type=int, default=16)
    ap.add_argument("--iterations", type=int, default=3)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    cams = ["observation.images.cam0"]
    cfg = ACTConfig(
        input_features={
            "observation.state": PolicyFeature(type=FeatureType.STATE, shape=(39,)),
            cams[0]: PolicyFeature(type=FeatureType.VISUAL, shape=(3, a.image_size, a.image_size)),
        },
        output_features={"action": PolicyFeature(type=FeatureType.ACTION, shape=(4,))},
        chunk_size=10,
        n_action_steps=10,
        latent_dim=32,
        kl_weight=10.0,
        pretrained_backbone_weights=None,
        device="cpu",
        push_to_hub=False,
        **PRESETS[a.preset],
    )
    torch.manual_seed(0)
    policy = ACTPolicy(cfg)
    b = a.batch_size

    def batch(n, actions=True):
        out = {"observation.state": torch.randn(n, 39), cams[0]: torch.rand(n, 3, a.image_size, a.image_size)}
        if actions:
            out["action"] = torch.randn(n, 10, 4)
            out["action_is_pad"] = torch.zeros(n, 10, dtype=torch.bool)
        return out

    train, one = batch(b), batch(1, actions=False)
    fwd, bwd, sample = [], [], []
    for i in range(a.iterations + 1):
        policy.train()
        policy.zero_grad(set_to_none=True)
        t0 = time.perf_counter()
        loss, _ = policy.forward(train)
        t1 = time.perf_counter()
        loss.backward()
        t2 = time.perf_counter()
        policy.eval()
        with torch.no_grad():
            policy.predict_action_chunk(one)
        t3 = time.perf_counter()
        if i > 0:
            fwd.append(t1 - t0)
            bwd.append(t2 - t1)
            sample.append(t3 - t2)
    f, w, s = statistics.median(fwd), statistics.median(bwd), statistics.median(sample)
    r = {
        "preset": a.preset,
        "parameters": sum(p.numel() for p in policy.parameters()),
        "batch_size": b,
        "threads": torch.get_num_threads(),
        "forward_s": f,
        "backward_s": w,
        "sample_s": s,
        "train_samples_per_s": b / (f + w),
    }
    print(json.dumps(r) if a.json else r)


if __name__ == "__main__":
    main()
