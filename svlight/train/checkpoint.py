"""Training checkpoints: model, optimizer, position in the schedule and RNG states, written atomically.

Resuming is exact: the loader's batches are a pure function of (seed, epoch, batch index)
(``loader``), so restoring the weights, the optimizer moments, the BatchNorm statistics (in the
model's state dict), the (epoch, batch) position and torch's RNG gives the same losses as a run
that was never interrupted (on CPU with deterministic kernels).

No code from data files: checkpoints and weight files are read with ``torch.load(weights_only=True)``,
which builds tensors and plain containers only and never calls what a pickle names. So every
checkpoint svlight writes holds only those (numpy and Python RNG states as lists); a file that
needs more is refused with :class:`CheckpointError` naming it.
"""

from __future__ import annotations

import os
import pickle
import random
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

CHECKPOINT_DIR = "checkpoints"
LAST = "last.pt"
FORMAT_VERSION = 2  # 2: RNG states as plain lists, loadable with weights_only=True


class CheckpointError(ValueError):
    """A checkpoint or weights file that cannot be loaded safely or at all (the message names it)."""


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
    """Every RNG a training step might touch (CUDA's too, when present), as tensors and plain lists."""
    kind, keys, pos, has_gauss, cached = np.random.get_state()
    version, internal, gauss_next = random.getstate()
    states = {"torch": torch.get_rng_state(),
              "numpy": [str(kind), [int(k) for k in keys], int(pos), int(has_gauss), float(cached)],
              "python": [int(version), [int(v) for v in internal], gauss_next]}
    if torch.cuda.is_available():
        states["cuda"] = torch.cuda.get_rng_state_all()
    return states


def set_rng_states(states: dict[str, Any]) -> None:
    torch.set_rng_state(states["torch"])
    kind, keys, pos, has_gauss, cached = states["numpy"]
    np.random.set_state((kind, np.asarray(keys, dtype=np.uint32), pos, has_gauss, cached))
    version, internal, gauss_next = states["python"]
    random.setstate((version, tuple(internal), gauss_next))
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
    payload = load_weights_file(path, map_location=map_location)
    if not isinstance(payload, dict) or payload.get("format") != FORMAT_VERSION:
        found = payload.get("format") if isinstance(payload, dict) else type(payload).__name__
        raise CheckpointError(f"{path}: checkpoint format {found!r}, expected {FORMAT_VERSION} "
                              f"(written by another svlight version, or not an svlight checkpoint)")
    model.load_state_dict(payload["model"])
    if optimizer is not None and payload["optimizer"] is not None:
        optimizer.load_state_dict(payload["optimizer"])
    if restore_rng:
        set_rng_states(payload["rng"])
    return TrainState(**payload["state"]), payload.get("extra", {})


def load_weights_file(path: str | Path, map_location: str | torch.device = "cpu") -> Any:
    """``torch.load`` that builds tensors and plain containers only; anything else is refused.

    Raises :class:`CheckpointError` naming the file when it asks for code (a pickled callable,
    a class) or is not a readable torch file; FileNotFoundError when it does not exist.
    """
    if not Path(path).exists():
        raise FileNotFoundError(f"{path}: no such checkpoint or weights file")
    try:
        return torch.load(path, map_location=map_location, weights_only=True)
    except pickle.UnpicklingError as exc:
        text = " ".join(str(exc).split())
        m = re.search(r"Unsupported global: GLOBAL (\S+)", text)
        if m:
            raise CheckpointError(f"{path}: refused: it needs code to load ({m.group(1)}), not just tensors "
                                  f"and plain containers; convert a file you trust to a plain state dict") from None
        m = re.search(r"WeightsUnpickler error: (.*?)(?: Check the documentation|$)", text)
        raise CheckpointError(f"{path}: not a readable torch file ({(m.group(1) if m else text)[:200]})") from None
    except Exception as exc:  # the unpickler raises whatever a non-torch file makes it meet (IndexError, ...)
        raise CheckpointError(f"{path}: not a readable torch file ({type(exc).__name__}: "
                              f"{' '.join(str(exc).split())[:200]})") from None
