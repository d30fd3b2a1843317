"""Loading a trained SVLightNet and running it over batches (prediction and evaluation)."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

import numpy as np
import torch

from svlight.train.checkpoint import last_checkpoint, load_checkpoint
from svlight.train.model import SVLightNet

INPUT_KEYS = ("image", "patch", "coord_mask")


def checkpoint_path(checkpoint_or_run: str | Path) -> Path:
    """A checkpoint file, or a run directory's latest checkpoint."""
    p = Path(checkpoint_or_run)
    path = last_checkpoint(p) if p.is_dir() else p
    if not path.is_file():
        raise FileNotFoundError(f"{checkpoint_or_run}: no checkpoint (train first: svlight train ...)")
    return path


def load_model(checkpoint_or_run: str | Path, device: torch.device | str = "cpu") -> SVLightNet:
    """SVLightNet in eval mode with the checkpoint's weights, on ``device``."""
    model = SVLightNet()
    path = checkpoint_path(checkpoint_or_run)
    try:
        load_checkpoint(path, model, restore_rng=False, map_location="cpu")
    except ValueError:
        raise  # already names the file
    except Exception as exc:  # torch's unpickler raises whatever a file that is not a checkpoint makes it meet
        raise ValueError(f"{path}: not an svlight checkpoint ({type(exc).__name__}: "
                         f"{' '.join(str(exc).split())[:200]})") from None
    return model.to(device).eval()


def predict_batches(model: SVLightNet, batches: Iterable[dict[str, torch.Tensor]],
                    device: torch.device | str = "cpu") -> dict[str, np.ndarray]:
    """Concatenated ``light_sh [N, 36, 3]`` and ``depth_sh [N, 36]`` over batches, in order."""
    light, depth = [], []
    with torch.inference_mode():
        for batch in batches:
            out = model(*(batch[k].to(device) for k in INPUT_KEYS), 0.0)
            light.append(out["light_sh"].float().cpu().numpy())
            depth.append(out["depth_sh"].float().cpu().numpy())
    if not light:
        return {"light_sh": np.zeros((0, 36, 3), np.float32), "depth_sh": np.zeros((0, 36), np.float32)}
    return {"light_sh": np.concatenate(light), "depth_sh": np.concatenate(depth)}
