"""Dev-time reference for the ACT policy (crates/lafm/tests/act.rs), from LeRobot's own code.

LeRobot 0.4.4 (the newest release that installs on Python 3.11; 0.5+ needs 3.12) builds a small
`ACTPolicy` (d 32, 4 heads, ff 64, 2 VAE-encoder / 2 encoder / 2 decoder layers, latent 8, chunk
10, MetaWorld-sized 39-d state and 4-d action, one 64x64 camera, ResNet18 with FrozenBatchNorm,
dropout 0) and saves it with LeRobot's own `save_pretrained` (config.json, model.safetensors) and
its pre/post-processor pipelines (policy_preprocessor.json, policy_postprocessor.json and their
normalizer state files). Into `crates/lafm/tests/fixtures/act_lerobot/` go:

- LeRobot's config.json and processor files as written;
- `model_without_backbone.safetensors`: LeRobot's model.safetensors minus the 11.2M
  `model.backbone.*` tensors (45 MB), which are the formula weights of resnet_reference.py
  (`formula(name without "model.backbone.")`); the Rust test writes them back to get the full file;
- `reference.safetensors`: raw inputs, the inputs after LeRobot's preprocessor, the CVAE sample
  drawn by `torch.randn_like` (captured by wrapping it), the model outputs (actions, mu,
  log_sigma_x2), the loss terms, every parameter's gradient (in full outside the backbone; for
  the backbone convolutions, from a float64 copy: L2 norm, first 32 entries and the projection
  on `uniform("proj." + name)`),
  the eval-mode chunk (z = 0) before and after the postprocessor, LeRobot's
  `ACTSinusoidalPositionEmbedding2d` on a non-square 3x2 map, and `ACTTemporalEnsembler` outputs
  over a sequence of chunks.

    tools/reference/act_setup.sh && .venv-act/bin/python tools/reference/act_reference.py
"""
import copy
import json
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np
import torch
from safetensors.torch import load_file, save_file

sys.path.insert(0, str(Path(__file__).resolve().parent))
from resnet_reference import formula, uniform  # noqa: E402

import lerobot  # noqa: E402
from lerobot.configs.types import FeatureType, PolicyFeature  # noqa: E402
from lerobot.policies.act.configuration_act import ACTConfig  # noqa: E402
from lerobot.policies.act.modeling_act import (  # noqa: E402
    ACTPolicy,
    ACTSinusoidalPositionEmbedding2d,
    ACTTemporalEnsembler,
)
from lerobot.policies.act.processor_act import make_act_pre_post_processors  # noqa: E402

OUT = Path(__file__).resolve().parents[2] / "crates/lafm/tests/fixtures/act_lerobot"
STATE, ACTION, H, SIZE, B = 39, 4, 10, 64, 3
CAMERA = "observation.images.top"
BACKBONE = "model.backbone."


def config():
    return ACTConfig(
        input_features={
            "observation.state": PolicyFeature(type=FeatureType.STATE, shape=(STATE,)),
            CAMERA: PolicyFeature(type=FeatureType.VISUAL, shape=(3, SIZE, SIZE)),
        },
        output_features={"action": PolicyFeature(type=FeatureType.ACTION, shape=(ACTION,))},
        chunk_size=H,
        n_action_steps=H,
        dim_model=32,
        n_heads=4,
        dim_feedforward=64,
        n_encoder_layers=2,
        n_decoder_layers=2,
        n_vae_encoder_layers=2,
        latent_dim=8,
        dropout=0.0,
        kl_weight=10.0,
        pretrained_backbone_weights=None,
        device="cpu",
        push_to_hub=False,
    )


def stats(g):
    """Dataset statistics as LeRobot's factory leaves them: data stats, ImageNet mean/std for cameras."""
    def feature(dim):
        mean = torch.randn(dim, generator=g)
        std = 0.5 + torch.rand(dim, generator=g)
        return {"mean": mean, "std": std, "min": mean - 2 * std, "max": mean + 2 * std, "count": torch.tensor([500])}

    image = {
        "mean": torch.tensor([[[0.485]], [[0.456]], [[0.406]]]),
        "std": torch.tensor([[[0.229]], [[0.224]], [[0.225]]]),
        "min": torch.zeros(3, 1, 1),
        "max": torch.ones(3, 1, 1),
        "count": torch.tensor([500]),
    }
    return {"observation.state": feature(STATE), "action": feature(ACTION), CAMERA: image}


def set_weights(policy, g):
    """Backbone: the shared formula; elsewhere torch's init with every 1-D tensor randomised (LayerNorm
    weights and biases start at 1 / 0, attention biases at 0: a swap between them would go unseen)."""
    sd = policy.state_dict()
    new = {}
    for k, v in sd.items():
        if k.startswith(BACKBONE):
            new[k] = formula(k[len(BACKBONE):], tuple(v.shape))
        elif k == "model.vae_encoder_pos_enc":
            new[k] = v
        elif v.dim() == 1 and k.endswith("weight"):
            new[k] = 1.0 + 0.2 * torch.randn(v.shape, generator=g)
        elif v.dim() == 1:
            new[k] = 0.2 * torch.randn(v.shape, generator=g)
        else:
            new[k] = v
    policy.load_state_dict(new, strict=True)


def main():
    g = torch.Generator().manual_seed(0)
    torch.manual_seed(0)
    cfg = config()
    policy = ACTPolicy(cfg)
    set_weights(policy, g)
    dataset_stats = stats(g)
    pre, post = make_act_pre_post_processors(cfg, dataset_stats=dataset_stats)

    st, act = dataset_stats["observation.state"], dataset_stats["action"]
    state = st["mean"] + st["std"] * torch.randn(B, STATE, generator=g)
    actions = act["mean"] + act["std"] * torch.randn(B, H, ACTION, generator=g)
    images = torch.rand(B, 3, SIZE, SIZE, generator=g)
    is_pad = torch.zeros(B, H, dtype=torch.bool)
    is_pad[1, 7:] = True
    is_pad[2, 3:] = True
    raw = {"observation.state": state, CAMERA: images, "action": actions, "action_is_pad": is_pad}
    batch = pre(dict(raw))
    out = {
        "input.state": state,
        "input.images": images,
        "input.actions": actions,
        "input.action_is_pad": is_pad.float(),
        "norm.state": batch["observation.state"],
        "norm.actions": batch["action"],
    }

    # Training mode: capture the CVAE sample and the model outputs, backpropagate the loss.
    drawn, outputs = [], []
    randn_like = torch.randn_like

    def recording_randn_like(x, *args, **kwargs):
        t = randn_like(x, *args, **kwargs)
        drawn.append(t.detach().clone())
        return t

    hook = policy.model.register_forward_hook(lambda m, i, o: outputs.append(o))
    policy.train()
    torch.randn_like = recording_randn_like
    try:
        loss, terms = policy.forward(batch)
    finally:
        torch.randn_like = randn_like
        hook.remove()
    assert len(drawn) == 1 and drawn[0].shape == (B, cfg.latent_dim), [d.shape for d in drawn]
    pred, (mu, log_sigma_x2) = outputs[0]
    # The backbone's gradients in float64 from a copy of the same policy: LeRobot's own float32
    # gradient of `conv1` differs from its float64 one by 5e-4 of its scale (ResNet18 depth), so
    # both sides compare the backbone in float64 (as resnet_reference.py does).
    policy64 = copy.deepcopy(policy).double()
    batch64 = {k: v.double() if torch.is_tensor(v) and v.is_floating_point() else v for k, v in batch.items()}
    torch.randn_like = lambda x, *args, **kwargs: drawn[0].to(x.dtype)
    try:
        loss64, _ = policy64.forward(batch64)
    finally:
        torch.randn_like = randn_like
    loss64.backward()
    grads64 = dict(policy64.named_parameters())
    loss.backward()
    out["noise.latent"] = drawn[0]
    out["out.actions"] = pred.detach()
    out["out.mu"] = mu.detach()
    out["out.log_sigma_x2"] = log_sigma_x2.detach()
    out["loss.total"] = loss.detach().reshape(1)
    out["loss.l1"] = torch.tensor([terms["l1_loss"]])
    out["loss.kld"] = torch.tensor([terms["kld_loss"]])
    for k, p in policy.named_parameters():
        assert p.grad is not None, f"{k}: no gradient in LeRobot"
        if k.startswith(BACKBONE):
            gr = grads64[k].grad.flatten()
            proj = torch.from_numpy(uniform("proj." + k, gr.numel()))
            out[f"gradnorm.{k}"] = gr.norm().reshape(1)
            out[f"grad32.{k}"] = gr[:32].clone()
            out[f"gradproj.{k}"] = (gr * proj).sum().reshape(1)
        else:
            out[f"grad.{k}"] = p.grad.clone()

    # Eval mode: z = 0, no actions needed; then LeRobot's postprocessor un-normalises.
    policy.eval()
    obs = {k: v for k, v in batch.items() if k not in ("action", "action_is_pad")}
    with torch.no_grad():
        chunk = policy.predict_action_chunk(obs)
    out["eval.actions_norm"] = chunk
    out["eval.actions"] = post(chunk.clone())

    pos2d = ACTSinusoidalPositionEmbedding2d(16)(torch.zeros(1, 7, 3, 2))
    out["pos2d.3x2"] = pos2d

    coeff = 0.3
    chunks = torch.randn(12, 2, H, ACTION, generator=g)
    ens = ACTTemporalEnsembler(coeff, H)
    out["ensemble.coeff"] = torch.tensor([coeff])
    out["ensemble.chunks"] = chunks
    out["ensemble.actions"] = torch.stack([ens.update(c.clone()) for c in chunks])

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        policy.save_pretrained(tmp)
        pre.save_pretrained(tmp)
        post.save_pretrained(tmp)
        full = load_file(tmp / "model.safetensors")
        assert set(full) == set(policy.state_dict()), "save_pretrained did not write the state dict"
        for k, v in full.items():
            if k.startswith(BACKBONE):
                assert torch.equal(v, formula(k[len(BACKBONE):], tuple(v.shape))), k
        if OUT.exists():
            shutil.rmtree(OUT)
        OUT.mkdir(parents=True)
        rest = {k: v for k, v in full.items() if not k.startswith(BACKBONE)}
        save_file(rest, OUT / "model_without_backbone.safetensors")
        written = sorted(p.name for p in tmp.iterdir())
        for name in written:
            if name != "model.safetensors":
                shutil.copy(tmp / name, OUT / name)
    save_file({k: v.contiguous().float() for k, v in out.items()}, OUT / "reference.safetensors")
    # The paper preset's size (lafm's `ActConfig::preset("paper")`, one 128x128 camera).
    paper = ACTConfig(
        input_features={
            "observation.state": PolicyFeature(type=FeatureType.STATE, shape=(STATE,)),
            CAMERA: PolicyFeature(type=FeatureType.VISUAL, shape=(3, 128, 128)),
        },
        output_features={"action": PolicyFeature(type=FeatureType.ACTION, shape=(ACTION,))},
        chunk_size=H,
        n_action_steps=H,
        pretrained_backbone_weights=None,
        device="cpu",
        push_to_hub=False,
    )
    assert (paper.dim_model, paper.dim_feedforward, paper.n_heads) == (512, 3200, 8)
    assert (paper.n_vae_encoder_layers, paper.n_encoder_layers, paper.n_decoder_layers) == (4, 4, 1)
    paper_parameters = sum(p.numel() for p in ACTPolicy(paper).parameters())
    meta = {
        "paper_parameters": paper_parameters,
        "lerobot": lerobot.__version__,
        "torch": torch.__version__,
        "lerobot_files": written,
        "backbone": {k: list(full[k].shape) for k in sorted(full) if k.startswith(BACKBONE)},
        "loss": {"total": loss.item(), **terms},
    }
    (OUT / "meta.json").write_text(json.dumps(meta, indent=1) + "\n")
    print(json.dumps({k: meta[k] for k in ("lerobot", "torch", "lerobot_files", "loss", "paper_parameters")}, indent=1))
    print("parameters", sum(p.numel() for p in policy.parameters()), "| without backbone", sum(v.numel() for v in rest.values()))


if __name__ == "__main__":
    main()
