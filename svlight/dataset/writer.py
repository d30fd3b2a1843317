"""Streaming writer of one split of the consolidated dataset (images and probe targets)."""

from __future__ import annotations

from typing import Any

import numpy as np
import zarr

from svlight.dataset.layout import IMAGES_PER_SHARD, PROBE_ARRAYS, PROBES_PER_SHARD
from svlight.pipeline.keys import array_checksum
from svlight.pipeline.store import Store


class SplitWriter:
    """Creates ``<dir>/<split>.zarr`` with fixed sizes, then takes blocks of items in order."""

    def __init__(self, store: Store, rel_dir: str, split: str, n_images: int, image_hw: tuple[int, int],
                 n_probes: int):
        self.rel = f"{rel_dir}/{split}.zarr"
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

    def write(self, name: str, start: int, block: np.ndarray) -> None:
        """Write items [start, start + len(block)) of one array; blocks should align with shards."""
        if len(block):
            self.arrays[name][start : start + len(block)] = block

    def checksums(self) -> dict[str, str]:
        """Checksums of every array as stored (read back), for the manifest."""
        return {f"zarr:{self.rel}:{k}": array_checksum(np.asarray(a[...])) for k, a in self.arrays.items()}
