"""Batch-1 inference latency of SVLightNet, beside the paper's "< 20 ms on a GTX 970M".

Usage: python benchmarks/bench_inference.py [--device cpu|cuda] [--threads 2] [--repeats 20]
"""

from __future__ import annotations

import argparse
import statistics
import time

import torch

from svlight.train.model import IMAGE_HW, MASK_HW, PATCH_HW, SVLightNet

PAPER_MS = 20.0


def measure(device: str, repeats: int, warmup: int) -> list[float]:
    """Per-call wall times in ms of a batch-1 forward pass in eval/inference mode."""
    torch.manual_seed(0)
    net = SVLightNet().eval().to(device)
    image = torch.rand(1, 3, *IMAGE_HW, device=device)
    patch = torch.rand(1, 3, *PATCH_HW, device=device)
    mask = torch.zeros(1, 1, *MASK_HW, device=device)
    mask[0, 0, MASK_HW[0] // 2, MASK_HW[1] // 2] = 1.0
    sync = torch.cuda.synchronize if device.startswith("cuda") else (lambda: None)
    times = []
    with torch.inference_mode():
        for i in range(warmup + repeats):
            sync()
            t0 = time.perf_counter()
            net(image, patch, mask)
            sync()
            if i >= warmup:
                times.append((time.perf_counter() - t0) * 1e3)
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--device", default="cpu")
    parser.add_argument("--threads", type=int, default=2, help="torch intra-op threads (CPU)")
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument("--warmup", type=int, default=5)
    args = parser.parse_args()

    torch.set_num_threads(args.threads)
    n_params = sum(p.numel() for p in SVLightNet().parameters())
    times = measure(args.device, args.repeats, args.warmup)
    where = (torch.cuda.get_device_name() if args.device.startswith("cuda")
             else f"CPU, {args.threads} threads")
    print(f"SVLightNet parameters: {n_params:,}")
    print(f"batch-1 latency on {where}: median {statistics.median(times):.1f} ms "
          f"(min {min(times):.1f}, max {max(times):.1f}, n={len(times)}) | "
          f"paper: < {PAPER_MS:.0f} ms on a GTX 970M")


if __name__ == "__main__":
    main()
