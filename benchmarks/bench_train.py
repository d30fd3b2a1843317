"""Loader and training throughput (samples/s) on a small synthetic dataset (the tests' fixture).

Usage: python benchmarks/bench_train.py [--images 20] [--hw 480 640] [--workers 0 2] [--batch 4]
                                        [--steps 4] [--threads 1] [--device cpu]

Loader: full augmented samples (read, flip, resize to 341×256, exposure, camera response, patch,
mask, targets) per second, one pass over the train split, for each worker count. Training: optimizer
steps of SVLightNet on those batches (forward, losses, backward, Adam), after one warm-up step.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from train_fixtures import write_dataset  # noqa: E402  (the tests' dataset writer)

from svlight.pipeline.config_schema import TrainConfig  # noqa: E402
from svlight.train.batches import ProbeBatches, make_loader  # noqa: E402
from svlight.train.loop import train  # noqa: E402


def loader_rate(dataset: str, batch: int, workers: int) -> float:
    """Samples per second over one epoch of the train split, after the first batch."""
    batches = ProbeBatches(dataset, "train", batch, seed=0)
    batches.set_epoch(0)
    it = iter(make_loader(batches, workers))
    next(it)  # the clock starts once the (spawned) workers deliver
    t0 = time.perf_counter()
    n = sum(len(b["probe_index"]) for b in it)
    return n / (time.perf_counter() - t0)


def train_rate(dataset: str, run_dir: str, batch: int, steps: int, device: str) -> float:
    """End-to-end training samples/s (loading in the main process + step), first step excluded."""
    cfg = TrainConfig(batch_size=batch, max_steps=steps + 1, loader_workers=0, val_max_batches=1)
    train(dataset, run_dir, cfg, resume=False, device=device, log=lambda _: None)
    rows = [json.loads(x) for x in (Path(run_dir) / "metrics.jsonl").read_text().splitlines()]
    timed = [r for r in rows if r["split"] == "train"][1:]
    return batch * len(timed) / sum(r["seconds"] for r in timed)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--images", type=int, default=20)
    parser.add_argument("--hw", type=int, nargs=2, default=(480, 640), help="render height width")
    parser.add_argument("--workers", type=int, nargs="+", default=(0, 2))
    parser.add_argument("--batch", type=int, default=4)
    parser.add_argument("--steps", type=int, default=4)
    parser.add_argument("--threads", type=int, default=1, help="torch threads in the main process")
    parser.add_argument("--device", default="cpu")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    with tempfile.TemporaryDirectory() as tmp:
        data = write_dataset(Path(tmp) / "ds", n_images=args.images, hw=tuple(args.hw), probes_per_image=4, n_val=1)
        for w in args.workers:
            print(f"loader, {w} workers: {loader_rate(data, args.batch, w):.1f} samples/s "
                  f"({args.images - 1} images of {args.hw[1]}×{args.hw[0]}, batch {args.batch})")
        rate = train_rate(data, str(Path(tmp) / "run"), args.batch, args.steps, args.device)
        print(f"training on {args.device} ({args.threads} torch threads): {rate:.2f} samples/s "
              f"= {args.batch / rate:.2f} s per step of {args.batch}")


if __name__ == "__main__":
    main()
