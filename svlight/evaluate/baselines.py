"""Light estimates compared in the evaluation: two oracle-style baselines and the trained model.

- ``global``: a *perfect global* estimate, the mean of the true SH over each image's probes: the
  best one lighting per image can do (an upper bound on a Gardner et al. style global method).
- ``dataset_mean``: one SH for every probe, the mean light SH of the train split.
- ``model``: SVLightNet's prediction, from the un-augmented input (exposure 1, γ = 2.1, no flip).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch

from svlight.dataset.reader import Dataset
from svlight.train.inference import predict_batches
from svlight.train.batches import AugmentRanges, ProbeBatches


def global_estimate(true_sh: np.ndarray, image_ids: Sequence) -> np.ndarray:
    """Each probe gets the mean of ``true_sh [N, 36, C]`` over the probes sharing its image id."""
    true_sh = np.asarray(true_sh, np.float64)
    _, group = np.unique(np.asarray(image_ids), return_inverse=True)
    sums = np.zeros((group.max() + 1,) + true_sh.shape[1:]) if len(group) else np.zeros((0,) + true_sh.shape[1:])
    np.add.at(sums, group, true_sh)
    counts = np.bincount(group, minlength=len(sums)).reshape((-1,) + (1,) * (true_sh.ndim - 1))
    return (sums / counts)[group]


def dataset_mean_sh(ds: Dataset, split: str = "train") -> np.ndarray:
    """Mean light SH ``[36, 3]`` over a split's probes, read shard-block by block."""
    index = ds.probes(split)["index"].to_numpy()
    if len(index) == 0:
        raise ValueError(f"the {split} split has no probes to average")
    total = np.zeros((36, 3))
    block = 4096
    for s in range(0, len(index), block):
        total += ds.probe_arrays(split, index[s:s + block], ["light_sh"])["light_sh"].astype(np.float64).sum(axis=0)
    return total / len(index)


def model_estimate(model: torch.nn.Module, dataset_path: str, split: str, rows: Sequence[int],
                   device: torch.device | str = "cpu", batch_size: int = 16) -> np.ndarray:
    """Predicted light SH ``[N, 36, 3]`` for the given rows of the split's probe table, in order."""
    batches = ProbeBatches(dataset_path, split, batch_size, rows=rows, shuffle=False, drop_last=False,
                           augment=AugmentRanges(enabled=False))
    return predict_batches(model, (batches.batch(0, k) for k in range(batches.batches_per_epoch)),
                           device)["light_sh"]
