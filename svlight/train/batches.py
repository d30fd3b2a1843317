"""Shard-shuffled, deterministic batches from the consolidated dataset, optionally half real.

Order. Each epoch visits the image shards of the split (``images.shards``, 16 images) in a random
order and shuffles the probes within each shard, so reads stay shard-local and samples mix. The
order is a pure function of (seed, epoch). That order is cut into batches; one iteration runs from a
start (epoch, batch) through the end of a range of epochs, the i-th batch of it going to worker
i mod n_workers, and PyTorch's DataLoader hands workers' outputs back round-robin, so the batch
sequence is identical for any number of workers and a resumed run restarts at its exact batch.

Workers. They are *spawned*, not forked: a process forked after Mitsuba has read an image hangs in
its next Bitmap read, and real EXR photographs are read with Mitsuba. One iteration covering the
whole schedule pays the spawn (about 2 s a worker) once per run.

Randomness. A synthetic sample's augmentation is drawn from a generator seeded by (seed, epoch,
probe index); the real half of batch k from one seeded by (seed, epoch, k). Nothing depends on
worker scheduling.

Real images (``real_images``, unlabelled photographs) fill ``batch_size // 2`` slots of every batch
(the paper's 50/50 mix): a random image, a random pixel at least 5% from each border, the same
flip; EXR/HDR photographs also get exposure and camera response, PNG/JPG ones are used as they are
(already LDR). They carry NaN targets and ``is_real`` True, so only L_da sees them. An epoch is one
pass over the synthetic probes; real images are drawn with replacement.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from torch.utils.data import DataLoader, IterableDataset, get_worker_info

from svlight.dataset.reader import Dataset, open_dataset
from svlight.train.augment import EXPOSURE_RANGE, GAMMA_RANGE, Augmentation, draw_augmentation
from svlight.train.image_io import read_image
from svlight.train.samples import IMAGE_WH, PATCH_SIZE, build_sample
from svlight.train.model import MASK_HW

REAL_BORDER = 0.05
_ORDER_STREAM = 0  # generator stream tags, so order, sample and real draws never share a sequence
_SAMPLE_STREAM = 1
_REAL_STREAM = 2


@dataclass(frozen=True)
class AugmentRanges:
    """What the loader may draw; ``enabled=False`` gives the neutral :class:`Augmentation`."""

    exposure: tuple[float, float] = EXPOSURE_RANGE
    gamma: tuple[float, float] = GAMMA_RANGE
    hflip: bool = True
    enabled: bool = True

    def draw(self, rng: np.random.Generator) -> Augmentation:
        if not self.enabled:
            return Augmentation()
        return draw_augmentation(rng, self.exposure, self.gamma, self.hflip)


def shard_shuffled_order(shard_of: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """A permutation of ``range(len(shard_of))``: shards in random order, items shuffled within each."""
    shard_of = np.asarray(shard_of)
    out = []
    for shard in rng.permutation(np.unique(shard_of)):
        members = np.flatnonzero(shard_of == shard)
        out.append(members[rng.permutation(len(members))])
    return np.concatenate(out) if out else np.zeros(0, np.int64)


def collate(samples: Sequence[dict[str, np.ndarray]]) -> dict[str, torch.Tensor]:
    """Stack per-sample arrays into batch tensors (same keys)."""
    return {k: torch.from_numpy(np.stack([s[k] for s in samples])) for k in samples[0]}


class ProbeBatches(IterableDataset):
    """Iterable of collated batches of one split; call :meth:`set_epoch` before each pass."""

    def __init__(self, dataset_path: str, split: str, batch_size: int, *, seed: int = 0,
                 real_images: Sequence[str | Path] = (), augment: AugmentRanges = AugmentRanges(),
                 drop_last: bool = True, shuffle: bool = True, rows: Sequence[int] | None = None,
                 image_wh: tuple[int, int] = IMAGE_WH, patch: int = PATCH_SIZE,
                 mask_hw: tuple[int, int] = MASK_HW) -> None:
        """``rows``: use only these rows of the split's probe table; ``shuffle=False``: table order."""
        super().__init__()
        self.dataset_path = dataset_path
        self.split = split
        self.seed = int(seed)
        self.real_images = [str(p) for p in real_images]
        self.n_real = batch_size // 2 if self.real_images else 0
        self.n_syn = batch_size - self.n_real
        self.augment = augment
        self.drop_last = drop_last
        self.geometry = {"image_wh": tuple(image_wh), "patch": int(patch), "mask_hw": tuple(mask_hw)}
        ds = open_dataset(dataset_path)
        table = ds.probes(split).select(["index", "image_index", "u", "v"])
        if rows is not None:
            table = table.take(np.asarray(rows, dtype=np.int64))
        self.shuffle = shuffle
        self.probe_index = table["index"].to_numpy().astype(np.int64)
        self.image_index = table["image_index"].to_numpy().astype(np.int64)
        self.u = table["u"].to_numpy().astype(np.int64)
        self.v = table["v"].to_numpy().astype(np.int64)
        self.shard_size = ds.shard_size(split) if len(self.probe_index) else 1
        self.epoch = 0
        self.start_batch = 0
        self.end_epoch = 1
        self._ds: Dataset | None = None  # opened lazily in each worker process

    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        state["_ds"] = None  # workers open their own
        return state

    def __len__(self) -> int:
        """Batches the next iteration yields."""
        return (self.end_epoch - self.epoch) * self.batches_per_epoch - self.start_batch

    @property
    def n_samples(self) -> int:
        return len(self.probe_index)

    @property
    def batches_per_epoch(self) -> int:
        full, rest = divmod(self.n_samples, self.n_syn)
        return full + (1 if rest and not self.drop_last else 0)

    def set_epoch(self, epoch: int, start_batch: int = 0, end_epoch: int | None = None) -> None:
        """Iterate from batch ``start_batch`` of ``epoch`` to the end of epoch ``end_epoch − 1`` (default: one epoch)."""
        self.epoch, self.start_batch = int(epoch), int(start_batch)
        self.end_epoch = self.epoch + 1 if end_epoch is None else int(end_epoch)

    def epoch_order(self, epoch: int) -> np.ndarray:
        """Positions into the split's probe table, in this epoch's shard-shuffled order."""
        if not self.shuffle:
            return np.arange(self.n_samples)
        rng = np.random.default_rng([self.seed, int(epoch), _ORDER_STREAM])
        return shard_shuffled_order(self.image_index // self.shard_size, rng)

    def _dataset(self) -> Dataset:
        if self._ds is None:
            self._ds = open_dataset(self.dataset_path)
        return self._ds

    def batch(self, epoch: int, k: int, order: np.ndarray | None = None) -> dict[str, torch.Tensor]:
        """Batch ``k`` of ``epoch`` (synthetic first, then real)."""
        order = self.epoch_order(epoch) if order is None else order
        pos = order[k * self.n_syn:(k + 1) * self.n_syn]
        samples = self._synthetic(epoch, pos) + self._real(epoch, k)
        for s in samples:
            s["epoch"], s["batch"] = np.int64(epoch), np.int64(k)
        return collate(samples)

    def _synthetic(self, epoch: int, pos: np.ndarray) -> list[dict[str, np.ndarray]]:
        if not len(pos):
            return []
        ds = self._dataset()
        probe_idx = self.probe_index[pos]
        targets = ds.probe_arrays(self.split, probe_idx)
        images = dict(zip(np.unique(self.image_index[pos]).tolist(),
                          ds.images(self.split, np.unique(self.image_index[pos]))))
        out = []
        for j, p in enumerate(pos):
            rng = np.random.default_rng([self.seed, epoch, _SAMPLE_STREAM, int(probe_idx[j])])
            s = build_sample(images[int(self.image_index[p])], int(self.u[p]), int(self.v[p]),
                             self.augment.draw(rng), {k: v[j] for k, v in targets.items()}, **self.geometry)
            s["probe_index"] = np.int64(probe_idx[j])
            out.append(s)
        return out

    def _real(self, epoch: int, k: int) -> list[dict[str, np.ndarray]]:
        if not self.n_real:
            return []
        rng = np.random.default_rng([self.seed, epoch, _REAL_STREAM, k])
        out = []
        for _ in range(self.n_real):
            image, is_hdr = read_image(self.real_images[int(rng.integers(len(self.real_images)))])
            h, w = image.shape[:2]
            bu, bv = int(REAL_BORDER * w), int(REAL_BORDER * h)
            u, v = int(rng.integers(bu, w - bu)), int(rng.integers(bv, h - bv))
            s = build_sample(image, u, v, self.augment.draw(rng), None, ldr_input=not is_hdr, **self.geometry)
            s["probe_index"] = np.int64(-1)
            out.append(s)
        return out

    def __iter__(self) -> Iterator[dict[str, torch.Tensor]]:
        info = get_worker_info()
        wid, nw = (info.id, info.num_workers) if info is not None else (0, 1)
        i = 0  # position in this iteration: the DataLoader asks workers round-robin from worker 0
        for epoch in range(self.epoch, self.end_epoch):
            order = self.epoch_order(epoch)
            for k in range(self.start_batch if epoch == self.epoch else 0, self.batches_per_epoch):
                if i % nw == wid:
                    yield self.batch(epoch, k, order)
                i += 1


def _worker_init(_: int) -> None:
    # Each worker builds samples single-threaded; the main process keeps the cores for the model.
    torch.set_num_threads(1)


def make_loader(batches: ProbeBatches, workers: int) -> DataLoader:
    """A DataLoader over already-collated batches (``batch_size=None``), ``workers`` processes."""
    return DataLoader(batches, batch_size=None, num_workers=workers, worker_init_fn=_worker_init,
                      prefetch_factor=2 if workers else None, persistent_workers=False,
                      multiprocessing_context="spawn" if workers else None)
