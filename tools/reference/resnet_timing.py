"""ms per image of torchvision resnet18 features (no avgpool/fc), batch 1, eval mode, 2 threads.
Compare with `lafm bench resnet --size S` (same machine, same thread count).

    .venv-ref/bin/python tools/reference/resnet_timing.py 128 224
"""
import sys
import time

import torch
import torchvision

torch.set_num_threads(2)
m = torchvision.models.resnet18().eval()
body = torch.nn.Sequential(*list(m.children())[:-2])
for size in [int(s) for s in sys.argv[1:]] or [128, 224]:
    x = torch.rand(1, 3, size, size)
    with torch.no_grad():
        body(x)
        times = []
        for _ in range(20):
            t0 = time.perf_counter()
            body(x)
            times.append(time.perf_counter() - t0)
    times.sort()
    print(f"torchvision resnet18 {size}x{size} batch 1 threads 2: {times[len(times) // 2] * 1e3:.2f} ms per image (median of 20, best {times[0] * 1e3:.2f} ms)")
