"""PyTorch reference for `cargo xtask bench train`: the same GraspNet (valid 5x5/2 convs 8-8-16-16,
5x5 average pool, 1x1 convs 16 and 1), batch, loss (BCE with logits) and optimiser (Adam, lr 0.001,
eps 1e-8) as graspnet's training step, on the CPU with as many threads as the machine has cores.

    python torch_graspnet.py --steps 512 --batch 64 --warmup 20

Prints one JSON line: median ms per step and the wall time of the steps.
"""

import argparse
import json
import os
import statistics
import time

import torch
import torch.nn as nn


def graspnet() -> nn.Module:
    conv = lambda i, o: nn.Conv2d(i, o, 5, stride=2)
    return nn.Sequential(
        conv(3, 8), nn.ReLU(), conv(8, 8), nn.ReLU(), conv(8, 16), nn.ReLU(), conv(16, 16), nn.ReLU(),
        nn.AvgPool2d(5, stride=1), nn.Conv2d(16, 16, 1), nn.ReLU(), nn.Conv2d(16, 1, 1),
    )


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=512)
    ap.add_argument("--batch", type=int, default=64)
    ap.add_argument("--warmup", type=int, default=20)
    args = ap.parse_args()
    torch.set_num_threads(os.cpu_count() or 1)
    torch.manual_seed(0)
    model = graspnet()
    optim = torch.optim.Adam(model.parameters(), lr=1e-3, eps=1e-8)
    loss_fn = nn.BCEWithLogitsLoss()
    x = torch.rand(args.batch, 3, 128, 128) * 4 - 2
    y = (torch.arange(args.batch) % 2).float().reshape(args.batch, 1)
    times = []
    start = None
    for i in range(args.warmup + args.steps):
        if i == args.warmup:
            start = time.perf_counter()
        t = time.perf_counter()
        optim.zero_grad()
        loss = loss_fn(model(x).reshape(args.batch, 1), y)
        loss.backward()
        optim.step()
        loss.item()
        if i >= args.warmup:
            times.append((time.perf_counter() - t) * 1e3)
    print(json.dumps({"framework": f"pytorch {torch.__version__}", "threads": torch.get_num_threads(),
                      "median_ms": statistics.median(times), "total_s": time.perf_counter() - start}))


if __name__ == "__main__":
    main()
