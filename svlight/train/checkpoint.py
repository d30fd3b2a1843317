"""Training checkpoints: model, optimizer, position in the schedule and RNG states, written atomically.

Resuming is exact: the loader's batches are a pure function of (seed, epoch, batch index)
(``loader``), so restoring the weights, the optimizer moments, the BatchNorm statistics (in the
model's state dict), the (epoch, batch) position and torch's RNG gives the same losses as a run
that was never interrupted (on CPU with deterministic kernels).
"""

from __future__ import annotations

import os
import random
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

CHECKPOINT_DIR = "checkpoints"
LAST = "last.pt"
FORMAT_VERSION = 1


@dataclass
class TrainState:
    """Where training stands: ``step`` optimizer steps done; the next batch is (epoch, batch)."""

    step: int = 0
    epoch: int = 0
    batch: int = 0


def last_checkpoint(run_dir: str | Path) -> Path:
    """Path of a run's latest checkpoint (it may not exist yet)."""
    return Path(run_dir) / CHECKPOINT_DIR / LAST


def rng_states() -> dict[str, Any]:
    """Every RNG a training step might touch (CUDA's too, when present)."""
    states = {"torch": torch.get_rng_state(), "numpy": np.random.get_state(), "python": random.getstate()}
    if torch.cuda.is_available():
        states["cuda"] = torch.cuda.get_rng_state_all()
    return states


def set_rng_states(states: dict[str, Any]) -> None:
    torch.set_rng_state(states["torch"])
    np.random.set_state(states["numpy"])
    random.setstate(states["python"])
    if "cuda" in states and torch.cuda.is_available():
        torch.cuda.set_rng_state_all(states["cuda"])


def save_checkpoint(path: str | Path, model: torch.nn.Module, optimizer: torch.optim.Optimizer | None,
                    state: TrainState, extra: dict[str, Any] | None = None) -> None:
    """Write a checkpoint via a temporary file + rename, so a crash never leaves a torn one."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    payload = {
        "format": FORMAT_VERSION,
        "model": model.state_dict(),
        "optimizer": optimizer.state_dict() if optimizer is not None else None,
        "state": {"step": state.step, "epoch": state.epoch, "batch": state.batch},
        "rng": rng_states(),
        "extra": extra or {},
    }
    tmp = path.with_name(f".tmp-{os.getpid()}-{path.name}")
    torch.save(payload, tmp)
    os.replace(tmp, path)


def load_checkpoint(path: str | Path, model: torch.nn.Module, optimizer: torch.optim.Optimizer | None = None,
                    *, restore_rng: bool = True, map_location: str | torch.device = "cpu") -> tuple[TrainState, dict]:
    """Load weights (and optimizer / RNG states when asked) in place; returns (state, extra)."""
    # weights_only=False: the payload holds RNG states (numpy / python objects) we wrote ourselves.
    payload = torch.load(path, map_location=map_location, weights_only=False)
    if payload.get("format") != FORMAT_VERSION:
        raise ValueError(f"{path}: checkpoint format {payload.get('format')!r}, expected {FORMAT_VERSION}")
    model.load_state_dict(payload["model"])
    if optimizer is not None and payload["optimizer"] is not None:
        optimizer.load_state_dict(payload["optimizer"])
    if restore_rng:
        set_rng_states(payload["rng"])
    return TrainState(**payload["state"]), payload.get("extra", {})
