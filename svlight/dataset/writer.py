"""Streaming writer of one split of the consolidated dataset (images and probe targets)."""

from __future__ import annotations

import hashlib
from typing import Any

import numpy as np
import zarr

from svlight.dataset.layout import IMAGES_PER_SHARD, PROBE_ARRAYS, PROBES_PER_SHARD
from svlight.pipeline.keys import KEY_LENGTH
from svlight.pipeline.store import Store


class SplitWriter:
    """Creates ``<dir>/<split>.zarr`` with fixed sizes, then takes items in order, block by block.

    Checksums are accumulated while writing (same value as ``keys.array_checksum`` of the
    whole stored array), so a large dataset is never read back to be checksummed.
    """

    def __init__(self, store: Store, rel_dir: str, split: str, n_images: int, image_hw: tuple[int, int],
                 n_probes: int):
        self.rel = f"{rel_dir}/{split}.zarr" if rel_dir else f"{split}.zarr"
        store.rm(self.rel)
        self.group = zarr.open_group(store.zarr_store(self.rel), mode="w", zarr_format=3)
        h, w = image_hw
        self.arrays: dict[str, Any] = {
            "images": self.group.create_array(
                "images", shape=(n_images, h, w, 3), dtype="float16", chunks=(1, h, w, 3),
                shards=(max(1, min(IMAGES_PER_SHARD, n_images)), h, w, 3), fill_value=0),
        }
        for name, (dtype, shape) in PROBE_ARRAYS.items():
            self.arrays[name] = self.group.create_array(
                name, shape=(n_probes, *shape), dtype=dtype, chunks=(1, *shape),
                shards=(max(1, min(PROBES_PER_SHARD, n_probes)), *shape), fill_value=0)
        self._next = {k: 0 for k in self.arrays}
        self._hash = {}
        for k, a in self.arrays.items():
            hsh = hashlib.sha256()
            hsh.update(f"{np.dtype(a.dtype).str}|{tuple(a.shape)}|".encode())
            self._hash[k] = hsh

    def append(self, name: str, block: np.ndarray) -> None:
        """Write the next ``len(block)`` items of one array (blocks of a shard's size write fastest)."""
        arr = self.arrays[name]
        block = np.ascontiguousarray(np.asarray(block).astype(arr.dtype))
        start = self._next[name]
        if start + len(block) > arr.shape[0]:
            raise ValueError(f"{self.rel}/{name}: {start + len(block)} items exceed its {arr.shape[0]}")
        if len(block):
            arr[start : start + len(block)] = block
            self._hash[name].update(block.tobytes())
        self._next[name] = start + len(block)

    def checksums(self) -> dict[str, str]:
        """Checksums keyed ``zarr:<group>:<array>`` for the manifest (every item must be written)."""
        for k, a in self.arrays.items():
            if self._next[k] != a.shape[0]:
                raise ValueError(f"{self.rel}/{k}: {self._next[k]} of {a.shape[0]} items written")
        return {f"zarr:{self.rel}:{k}": h.hexdigest()[:KEY_LENGTH] for k, h in self._hash.items()}
