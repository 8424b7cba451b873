"""PyTorch reference of the lafm policy (paper §2-3, SPEC §1-2), for numerical fixtures.

Builds the same small model as crates/lafm/tests/reference.rs, randomises every parameter (so
zero-initialised adaLN / final / prior tables do not hide bugs), and writes per method one
safetensors file with weights, inputs (incl. the noise zeta and tau), loss terms, all gradients,
the encoder memory, logits and a 10-step Euler sample.

    tools/reference/setup.sh            # makes .venv-ref with torch
    .venv-ref/bin/python tools/reference/policy_reference.py
"""

import json
import math
import pathlib

import torch
import torch.nn as nn
import torch.nn.functional as F

OUT = pathlib.Path(__file__).resolve().parents[2] / "crates/lafm/tests/fixtures"

MODEL = dict(
    d_model=32, ff_dim=64, enc_layers=2, dec_layers=2, heads=4, dropout=0.0, horizon=10,
    num_codes=8, prior_shape="action", time_embed_dim=16,
    backbone=dict(kind="conv_stem", channels=[8, 16], image_size=16),
    text=dict(kind="hash", dim=12), lambda_ce=0.5, lambda_kl=0.3,
)
SPEC = dict(cameras=["cam_a", "cam_b"], image_size=16, state_dim=6, action_dim=4, horizon=10,
            tasks=[], num_labels=8)
BATCH = 3
TAU_SCALE, MAX_PERIOD = 1000.0, 10000.0


class ConvStem(nn.Module):
    def __init__(self, channels):
        super().__init__()
        ins = [3] + channels[:-1]
        self.convs = nn.ModuleList(nn.Conv2d(i, o, 3, stride=2, padding=1) for i, o in zip(ins, channels))

    def forward(self, x):
        x = x - 0.5
        for c in self.convs:
            x = F.gelu(c(x))
        return x


class BasicBlock(nn.Module):
    """torchvision ResNet BasicBlock (same parameter names), for the paper preset's backbone."""

    def __init__(self, inp, out, stride):
        super().__init__()
        self.conv1 = nn.Conv2d(inp, out, 3, stride, 1, bias=False)
        self.bn1 = nn.BatchNorm2d(out)
        self.conv2 = nn.Conv2d(out, out, 3, 1, 1, bias=False)
        self.bn2 = nn.BatchNorm2d(out)
        self.downsample = None
        if stride != 1 or inp != out:
            self.downsample = nn.Sequential(nn.Conv2d(inp, out, 1, stride, bias=False), nn.BatchNorm2d(out))

    def forward(self, x):
        h = self.bn2(self.conv2(F.relu(self.bn1(self.conv1(x)))))
        return F.relu(h + (x if self.downsample is None else self.downsample(x)))


class ResNet18(nn.Module):
    """torchvision resnet18 without avgpool/fc, ImageNet-normalised input (crates/lafm/src/policy/resnet.rs)."""

    def __init__(self):
        super().__init__()
        self.conv1 = nn.Conv2d(3, 64, 7, 2, 3, bias=False)
        self.bn1 = nn.BatchNorm2d(64)
        chans, layers = [64, 64, 128, 256, 512], []
        for i in range(4):
            layers.append(nn.Sequential(BasicBlock(chans[i], chans[i + 1], 1 if i == 0 else 2),
                                        BasicBlock(chans[i + 1], chans[i + 1], 1)))
        self.layer1, self.layer2, self.layer3, self.layer4 = layers
        self.register_buffer("mean", torch.tensor([0.485, 0.456, 0.406]).reshape(1, 3, 1, 1), persistent=False)
        self.register_buffer("std", torch.tensor([0.229, 0.224, 0.225]).reshape(1, 3, 1, 1), persistent=False)

    def forward(self, x):
        x = F.relu(self.bn1(self.conv1((x - self.mean) / self.std)))
        x = F.max_pool2d(x, 3, 2, 1)
        return self.layer4(self.layer3(self.layer2(self.layer1(x))))


def backbone(bb):
    """(module, output channels) for a `model.backbone` config."""
    if bb.get("kind", "conv_stem") == "resnet18":
        return ResNet18(), 512
    return ConvStem(bb["channels"]), bb["channels"][-1]


def backbone_side(bb):
    """Feature-map cells per side (image tokens = side^2)."""
    if bb.get("kind", "conv_stem") == "resnet18":
        return bb["image_size"] // 32
    return bb["image_size"] >> len(bb["channels"])


class ImageEncoder(nn.Module):
    def __init__(self, m):
        super().__init__()
        self.backbone, channels = backbone(m["backbone"])
        self.proj = nn.Linear(channels, m["d_model"])

    def forward(self, img):
        f = self.backbone(img)
        return self.proj(f.flatten(2).transpose(1, 2))


class Priors(nn.Module):
    def __init__(self, codes, dim, horizon, action_dim, shape):
        super().__init__()
        self.mu, self.log_sigma = nn.Embedding(codes, dim), nn.Embedding(codes, dim)
        self.horizon, self.action_dim, self.shape = horizon, action_dim, shape

    def rows(self, table, k):
        r = table(k)
        if self.shape == "action":
            return r[:, None, :].expand(-1, self.horizon, -1)
        return r.reshape(-1, self.horizon, self.action_dim)

    def sample(self, k, zeta):
        return self.rows(self.mu, k) + self.rows(self.log_sigma, k).exp() * zeta

    def kl_per_code(self):
        mu, ls = self.mu.weight, self.log_sigma.weight
        return 0.5 * (mu ** 2 + (2 * ls).exp() - 1 - 2 * ls).sum(1)


class Mlp(nn.Module):
    def __init__(self, d, ff, dropout=0.0):
        super().__init__()
        self.fc1, self.fc2, self.drop = nn.Linear(d, ff), nn.Linear(ff, d), nn.Dropout(dropout)

    def forward(self, x):
        return self.fc2(self.drop(F.gelu(self.fc1(x))))


def modulate(x, shift, scale):
    return x * (1 + scale[:, None]) + shift[:, None]


class DitBlock(nn.Module):
    def __init__(self, d, ff, heads, dropout=0.0):
        super().__init__()
        self.attn = nn.MultiheadAttention(d, heads, dropout=dropout, batch_first=True)
        self.cross_attn = nn.MultiheadAttention(d, heads, dropout=dropout, batch_first=True)
        self.mlp = Mlp(d, ff, dropout)
        self.drop = nn.Dropout(dropout)
        self.adaLN_modulation = nn.Sequential(nn.SiLU(), nn.Linear(d, 9 * d))
        self.norm = nn.LayerNorm(d, elementwise_affine=False, eps=1e-6)

    def forward(self, x, c, memory):
        m = self.adaLN_modulation(c).chunk(9, dim=-1)
        h = modulate(self.norm(x), m[0], m[1])
        x = x + m[2][:, None] * self.drop(self.attn(h, h, h, need_weights=False)[0])
        h = modulate(self.norm(x), m[3], m[4])
        x = x + m[5][:, None] * self.drop(self.cross_attn(h, memory, memory, need_weights=False)[0])
        return x + m[8][:, None] * self.drop(self.mlp(modulate(self.norm(x), m[6], m[7])))


class TEmbedder(nn.Module):
    def __init__(self, freq_dim, d):
        super().__init__()
        self.freq_dim = freq_dim
        self.mlp = nn.Sequential(nn.Linear(freq_dim, d), nn.SiLU(), nn.Linear(d, d))

    def forward(self, tau):
        half = self.freq_dim // 2
        freqs = torch.exp(-math.log(MAX_PERIOD) * torch.arange(half, dtype=torch.float32) / half)
        args = (tau * TAU_SCALE)[:, None] * freqs[None]
        return self.mlp(torch.cat([args.cos(), args.sin()], dim=1))


class FinalLayer(nn.Module):
    def __init__(self, d, a):
        super().__init__()
        self.adaLN_modulation = nn.Sequential(nn.SiLU(), nn.Linear(d, 2 * d))
        self.linear = nn.Linear(d, a)
        self.norm = nn.LayerNorm(d, elementwise_affine=False, eps=1e-6)

    def forward(self, x, c):
        shift, scale = self.adaLN_modulation(c).chunk(2, dim=-1)
        return self.linear(modulate(self.norm(x), shift, scale))


class Dit(nn.Module):
    def __init__(self, m, a):
        super().__init__()
        d = m["d_model"]
        self.action_in = nn.Linear(a, d)
        self.pos_embed = nn.Parameter(torch.zeros(1, m["horizon"], d))
        self.t_embedder = TEmbedder(m["time_embed_dim"], d)
        self.blocks = nn.ModuleList(DitBlock(d, m["ff_dim"], m["heads"], m.get("dropout", 0.0)) for _ in range(m["dec_layers"]))
        self.final_layer = FinalLayer(d, a)

    def forward(self, x, tau, memory):
        c = self.t_embedder(tau)
        h = self.action_in(x) + self.pos_embed
        for b in self.blocks:
            h = b(h, c, memory)
        return self.final_layer(h, c)


class Policy(nn.Module):
    def __init__(self, method, m, spec):
        super().__init__()
        d, self.method = m["d_model"], method
        side = backbone_side(m["backbone"])
        tokens = 3 + len(spec["cameras"]) * side * side
        self.prompt_token = nn.Parameter(torch.zeros(1, 1, d))
        self.image_encoders = nn.ModuleList(ImageEncoder(m) for _ in spec["cameras"])
        self.text_proj = nn.Linear(m["text"]["dim"], d)
        self.state_proj = nn.Linear(spec["state_dim"], d)
        self.pos_embed = nn.Parameter(torch.zeros(1, tokens, d))
        layer = nn.TransformerEncoderLayer(d, m["heads"], m["ff_dim"], dropout=m.get("dropout", 0.0), activation="gelu",
                                           batch_first=True, norm_first=True)
        self.encoder = nn.TransformerEncoder(layer, m["enc_layers"], norm=nn.LayerNorm(d),
                                             enable_nested_tensor=False)
        if method != "fm":
            self.classifier = nn.Linear(d, m["num_codes"])
        if method == "lafm":
            a, h = spec["action_dim"], m["horizon"]
            dim = a if m["prior_shape"] == "action" else a * h
            self.priors = Priors(m["num_codes"], dim, h, a, m["prior_shape"])
        if method == "fm_lac":
            self.latent_embed = nn.Embedding(m["num_codes"], d)
        self.decoder = Dit(m, spec["action_dim"])

    def encode(self, images, text, state):
        b = state.shape[0]
        toks = [self.prompt_token.expand(b, -1, -1)]
        toks += [enc(img) for enc, img in zip(self.image_encoders, images)]
        toks += [self.text_proj(text)[:, None], self.state_proj(state)[:, None]]
        return self.encoder(torch.cat(toks, 1) + self.pos_embed)

    def source_and_memory(self, memory, zeta):
        if self.method == "fm":
            return zeta, memory, None
        logits = self.classifier(memory[:, 0])
        code = logits.argmax(-1)
        eps = self.priors.sample(code, zeta) if self.method == "lafm" else zeta
        if self.method == "fm_lac":
            memory = torch.cat([memory, self.latent_embed(code)[:, None]], 1)
        return eps, memory, logits

    def loss(self, images, text, state, actions, pad, labels, zeta, tau):
        memory = self.encode(images, text, state)
        eps, dec_mem, logits = self.source_and_memory(memory, zeta)
        t = tau[:, None, None]
        x, u = t * actions + (1 - t) * eps, actions - eps
        v = self.decoder(x, tau, dec_mem)
        valid = (1 - pad)[:, :, None]
        fm = ((v - u) ** 2 * valid).sum() / (valid.sum() * actions.shape[2])
        out = dict(fm=fm, total=fm, memory=memory)
        if logits is not None:
            ce = F.cross_entropy(logits, labels)
            out.update(ce=ce, logits=logits, total=out["total"] + MODEL["lambda_ce"] * ce)
            if self.method == "lafm":
                kl = (logits.softmax(-1) * self.priors.kl_per_code()[None]).sum(1).mean()
                out.update(kl=kl, total=out["total"] + MODEL["lambda_kl"] * kl)
        return out

    @torch.no_grad()
    def sample(self, images, text, state, zeta, steps=10):
        memory = self.encode(images, text, state)
        x, dec_mem, _ = self.source_and_memory(memory, zeta)
        for i in range(steps):
            tau = torch.full((x.shape[0],), i / steps)
            x = x + self.decoder(x, tau, dec_mem) / steps
        return x


def make(name, method, prior_shape):
    torch.manual_seed(1234)
    m = dict(MODEL, prior_shape=prior_shape)
    model = Policy(method, m, SPEC)
    with torch.no_grad():
        for p in model.parameters():
            p.copy_(torch.randn_like(p) * 0.2)
    h, a, s = m["horizon"], SPEC["action_dim"], SPEC["image_size"]
    images = [torch.rand(BATCH, 3, s, s) for _ in SPEC["cameras"]]
    text, state = torch.randn(BATCH, m["text"]["dim"]), torch.randn(BATCH, SPEC["state_dim"])
    actions = torch.randn(BATCH, h, a)
    pad = torch.zeros(BATCH, h)
    pad[1, 7:] = 1.0
    labels = torch.randint(0, m["num_codes"], (BATCH,))
    zeta, tau = torch.randn(BATCH, h, a), torch.tensor([0.05, 0.5, 0.93])
    out = model.loss(images, text, state, actions, pad, labels, zeta, tau)
    model.zero_grad()
    out["total"].backward()
    t = {f"param.{k}": v.detach().clone() for k, v in model.state_dict().items()}
    t.update({f"grad.{k}": p.grad.clone() for k, p in model.named_parameters()})
    t.update({f"input.image{i}": img for i, img in enumerate(images)})
    t.update({"input.text": text, "input.state": state, "input.actions": actions, "input.is_pad": pad,
              "input.labels": labels, "input.zeta": zeta, "input.tau": tau})
    t.update({f"out.{k}": v.detach().reshape(-1) if v.dim() == 0 else v.detach() for k, v in out.items()})
    model.eval()
    t["out.sample"] = model.sample(images, text, state, zeta)
    from safetensors.torch import save_file  # only here: the benchmark (bench/) imports this module without it
    save_file({k: v.contiguous().clone() for k, v in t.items()}, OUT / f"reference_{name}.safetensors")
    return dict(method=method, model=m)


def main():
    OUT.mkdir(parents=True, exist_ok=True)
    cases = {n: make(n, meth, shape) for n, meth, shape in [
        ("lafm", "lafm", "action"), ("lafm_chunk", "lafm", "chunk"), ("fm", "fm", "action"),
        ("fm_lac", "fm_lac", "action")]}
    (OUT / "reference_config.json").write_text(json.dumps(dict(spec=SPEC, cases=cases), indent=1) + "\n")
    print(f"wrote {len(cases)} fixtures to {OUT} (torch {torch.__version__})")


if __name__ == "__main__":
    main()
