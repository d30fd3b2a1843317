"""Reading the consolidated dataset: tables with pyarrow, arrays with zarr (see ``layout``).

Example::

    from svlight.dataset.reader import open_dataset
    ds = open_dataset("out/demo")                 # a build root, or a dataset folder
    probes = ds.probes("train")                   # pyarrow Table, one row per probe
    row = probes.slice(0, 1).to_pylist()[0]
    sh = ds.probe_arrays("train", [row["index"]])["light_sh"]   # [1, 36, 3]
    cube = ds.probe_cubes("train", [row["index"]])["light_cube"] # [1, 6, N, N, 3]
    img = ds.images("train", [row["image_index"]])               # [1, H, W, 3] float32 linear HDR
"""

from __future__ import annotations

import json
from functools import cached_property
from typing import Sequence

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import zarr

from svlight.dataset.layout import PROBE_ARRAYS, PROBE_CUBE_ARRAYS
from svlight.storage.store import Store


class Dataset:
    def __init__(self, store: Store, rel_dir: str):
        self.store = store
        self.rel = rel_dir

    def _p(self, name: str) -> str:
        return f"{self.rel}/{name}" if self.rel else name

    def _table(self, name: str) -> pa.Table:
        return pq.read_table(self.store.path(self._p(name)), filesystem=self.store.fs)

    @cached_property
    def card(self) -> dict:
        return json.loads(self.store.read_bytes(self._p("card.json")))

    @cached_property
    def _images(self) -> pa.Table:
        return self._table("images.parquet")

    @cached_property
    def _probes(self) -> pa.Table:
        return self._table("probes.parquet")

    def images_table(self, split: str | None = None) -> pa.Table:
        t = self._images
        return t if split is None else t.filter(pa.compute.equal(t["split"], split))

    def probes(self, split: str | None = None) -> pa.Table:
        t = self._probes
        return t if split is None else t.filter(pa.compute.equal(t["split"], split))

    def _group(self, split: str) -> zarr.Group:
        return zarr.open_group(self.store.zarr_store(self._p(f"{split}.zarr"), read_only=True), mode="r")

    def group(self, split: str) -> zarr.Group:
        """The split's Zarr group, read-only (open once and slice it when reading many items)."""
        return self._group(split)

    def images(self, split: str, indices: Sequence[int]) -> np.ndarray:
        arr = self._group(split)["images"]
        return np.stack([np.asarray(arr[int(i)], np.float32) for i in indices]) if len(indices) else \
            np.zeros((0, *arr.shape[1:]), np.float32)

    def probe_arrays(self, split: str, indices: Sequence[int], names: Sequence[str] | None = None) -> dict[str, np.ndarray]:
        g = self._group(split)
        idx = np.asarray(indices, dtype=np.int64)
        return {n: np.asarray(g[n].get_orthogonal_selection((idx,))) for n in (names or PROBE_ARRAYS)}

    def probe_cubes(self, split: str, indices: Sequence[int]) -> dict[str, np.ndarray]:
        """The probes' cubemaps: ``light_cube`` [n, 6, N, N, 3] and ``depth_cube`` [n, 6, N, N] (float32)."""
        g = self._group(split)
        missing = [n for n in PROBE_CUBE_ARRAYS if n not in g]
        if missing:
            raise FileNotFoundError(f"{self.store.path(self._p(split + '.zarr'))}: no probe cubemaps "
                                    f"({', '.join(missing)}); rebuild the split stage with this svlight")
        return self.probe_arrays(split, indices, tuple(PROBE_CUBE_ARRAYS))

    def shard_size(self, split: str, name: str = "images") -> int:
        return int(self._group(split)[name].shards[0])


def open_dataset(path: str) -> Dataset:
    """Open a dataset folder, or the current dataset of a build root."""
    store = Store(path)
    if store.exists("card.json"):
        return Dataset(store, "")
    from svlight.storage.manifest_query import dataset_dir

    rel = dataset_dir(store)
    if rel is None:
        raise FileNotFoundError(f"{path}: no consolidated dataset (run the split stage: svlight build ... )")
    return Dataset(store, rel)
