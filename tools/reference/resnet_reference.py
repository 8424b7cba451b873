"""Dev-time reference for the ResNet18 backbone (crates/lafm/tests/resnet.rs).

torchvision's resnet18 with weights set by a formula Rust reproduces exactly (no 46 MB of weights
in the repo), ImageNet-normalised inputs, features (no avgpool/fc) in eval and train mode, the
running statistics after one train-mode forward (all float32), and per-parameter gradients (L2
norm + first 32 entries) of sum(features * R) in train mode, computed in float64: with batch
statistics over 2x2 maps the float32 gradients of this random net differ from float64 by up to
20% in torch itself, so both sides compare the well-conditioned float64 computation. Also a tiny .pth state dict for the loader's error paths.

    .venv-ref/bin/python tools/reference/resnet_reference.py
"""
import collections
import copy
import math
from pathlib import Path

import numpy as np
import torch
import torchvision
from safetensors.torch import save_file

OUT = Path(__file__).resolve().parents[2] / "crates/lafm/tests/fixtures"
MEAN = torch.tensor([0.485, 0.456, 0.406]).view(1, 3, 1, 1)
STD = torch.tensor([0.229, 0.224, 0.225]).view(1, 3, 1, 1)
SIZE = 64


def fnv1a64(name):
    """64-bit FNV-1a of the UTF-8 name (`fnv1a64` in crates/lafm/tests/resnet.rs)."""
    h = 0xCBF29CE484222325
    for byte in name.encode():
        h = ((h ^ byte) * 0x100000001B3) % 2**64
    return h


def uniform(name, n):
    """splitmix64(i + fnv1a64(name)) as U(-1, 1); exact in numpy and Rust (wrapping u64 ops).

    The seed is a real hash of the name: a byte sum gave anagram-like names (`layer1.0.conv2`,
    `layer1.1.conv1`) identical weights, so a swap of those layers went unnoticed.
    """
    seed = np.uint64(fnv1a64(name))
    with np.errstate(over="ignore"):
        z = np.arange(n, dtype=np.uint64) + seed + np.uint64(0x9E3779B97F4A7C15)
        z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
        z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
        z = z ^ (z >> np.uint64(31))
    return (z >> np.uint64(11)).astype(np.float64) * 2.0**-53 * 2.0 - 1.0


def formula(name, shape):
    """Must match `formula` in crates/lafm/tests/resnet.rs."""
    n = math.prod(shape)
    s = uniform(name, n)
    leaf = name.rsplit(".", 1)[1]
    if leaf == "num_batches_tracked":
        return torch.tensor(3, dtype=torch.int64)
    if len(shape) == 4:  # conv: kaiming std sqrt(2 / fan_in); U(-1, 1) has variance 1/3
        v = math.sqrt(6.0 / (n // shape[0])) * s
    elif leaf == "weight":
        v = 1.0 + 0.1 * s
    elif leaf == "running_var":
        v = 0.75 + 0.25 * s
    else:  # bias, running_mean
        v = 0.1 * s
    return torch.from_numpy(v.reshape(shape)).float()


def features(m, x):
    x = (x - MEAN.to(x.dtype)) / STD.to(x.dtype)
    x = m.maxpool(m.relu(m.bn1(m.conv1(x))))
    return m.layer4(m.layer3(m.layer2(m.layer1(x))))


def main():
    torch.manual_seed(0)
    m = torchvision.models.resnet18()
    sd = m.state_dict()
    m.load_state_dict({k: formula(k, tuple(v.shape)) for k, v in sd.items()})
    x = torch.rand(2, 3, SIZE, SIZE)
    out = {"input.images": x}
    m.eval()
    with torch.no_grad():
        out["out.eval"] = features(m, x)
    m64 = copy.deepcopy(m).double()
    m.train()
    with torch.no_grad():
        y = features(m, x)
    r = torch.randn(y.shape, generator=torch.Generator().manual_seed(1))
    out["input.r"] = r
    out["out.train"] = y
    for k, v in m.state_dict().items():
        if "running" in k or "num_batches" in k:
            out[f"after.{k}"] = v.clone()
    m64.train()
    y64 = features(m64, x.double())
    (y64 * r.double()).sum().backward()
    for k, p in m64.named_parameters():
        if k.startswith("fc."):
            continue
        g = p.grad.flatten().float()
        out[f"gradnorm.{k}"] = g.norm().reshape(1)
        out[f"grad32.{k}"] = g[:32].clone()
    save_file({k: v.contiguous() for k, v in out.items()}, OUT / "resnet18_reference.safetensors")

    # Loader fixture: real names, one mis-shaped, one unexpected, fc.* (ignored), an int64 scalar.
    small = collections.OrderedDict()
    small["bn1.weight"] = formula("bn1.weight", (64,))
    small["bn1.running_mean"] = formula("bn1.running_mean", (64,))
    small["bn1.num_batches_tracked"] = torch.tensor(3, dtype=torch.int64)
    small["conv1.weight"] = torch.zeros(64, 3, 3, 3)
    small["layer9.bogus"] = torch.ones(2)
    small["fc.weight"] = torch.zeros(10, 512)
    small["fc.bias"] = torch.zeros(10)
    torch.save(small, OUT / "resnet18_partial.pth")


if __name__ == "__main__":
    main()
