"""Where the demo training's loss spikes come from: the loss parts of every batch of one epoch.

    python benchmarks/loss_spikes.py DATASET [DATASET ...] [--limit N] [--no-augment]

One untrained network (seed 0) scores every training batch (augmented exactly as in training,
epoch 0) of each dataset, forward only, and prints per batch the loss parts and the largest
log-shading target, then per dataset the median and maximum of each part. The same model and the
same batch order for each dataset, so differences between datasets come from their targets.
"""

from __future__ import annotations

import argparse

import numpy as np
import torch

from svlight.pipeline.config_schema import TrainConfig
from svlight.train.batches import AugmentRanges, ProbeBatches
from svlight.train.inference import INPUT_KEYS
from svlight.train.losses import total_loss
from svlight.train.loop import build_model

PARTS = ("i_sh", "d_sh", "rs_mse", "rs_recons", "total")


def epoch_parts(dataset: str, cfg: TrainConfig, model: torch.nn.Module, limit: int | None,
                augment: bool = True) -> list[dict[str, float]]:
    ranges = AugmentRanges(exposure=tuple(cfg.exposure), gamma=tuple(cfg.gamma), hflip=cfg.hflip, enabled=augment)
    batches = ProbeBatches(dataset, "train", cfg.batch_size, seed=cfg.seed, augment=ranges)
    batches.set_epoch(0)
    rows = []
    with torch.no_grad():
        for k, batch in enumerate(batches):
            if limit is not None and k >= limit:
                break
            out = model(*(batch[key] for key in INPUT_KEYS), 0.0)
            _, parts = total_loss(out, batch, 0.0)
            shading = batch["shading"]
            finite = shading[torch.isfinite(shading)]
            rows.append({**{p: float(parts[p]) for p in PARTS},
                         "max_log_shading": float(torch.log(finite.clamp_min(1e-4)).max()) if finite.numel() else 0.0,
                         "masked_cells": int((~torch.isfinite(shading)).sum())})
    return rows


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("datasets", nargs="+")
    ap.add_argument("--limit", type=int, default=None)
    ap.add_argument("--no-augment", action="store_true", help="neutral exposure, gamma and no flip")
    args = ap.parse_args()
    torch.set_num_threads(1)
    cfg = TrainConfig(batch_size=4)
    model = build_model(None, cfg.seed, log=lambda _: None).eval()
    for d in args.datasets:
        rows = epoch_parts(d, cfg, model, args.limit, augment=not args.no_augment)
        print(d)
        for k, r in enumerate(rows):
            print(f"  batch {k}: " + " ".join(f"{p} {r[p]:.3f}" for p in PARTS)
                  + f"  max log shading {r['max_log_shading']:.2f}, masked cells {r['masked_cells']}")
        for p in PARTS:
            v = np.array([r[p] for r in rows])
            print(f"  {p}: median {np.median(v):.3f}, max {v.max():.3f}, max/median {v.max() / np.median(v):.1f}")


if __name__ == "__main__":
    main()
