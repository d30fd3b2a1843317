"""Streaming writer of one split of the consolidated dataset (images, probe targets, probe cubemaps)."""

from __future__ import annotations

import hashlib
import warnings
from typing import Any

import numpy as np
import zarr

from svlight.dataset.layout import (CUBES_PER_SHARD, DIMS, FACE_COORD, IMAGES_PER_SHARD, PROBE_ARRAYS,
                                    PROBE_CUBE_ARRAYS, PROBES_PER_SHARD, SH_COEFFS, SH_COORDS)
from svlight.geometry.cubemap import FACE_NAMES
from svlight.sh.basis import degree_of, order_of
from svlight.storage.keys import KEY_LENGTH, block_bytes
from svlight.storage.store import Store


class SplitWriter:
    """Creates ``<dir>/<split>.zarr`` with fixed sizes, then takes items in order, block by block.

    Every array gets Zarr v3 ``dimension_names`` (``layout.DIMS``) and the attributes passed in
    ``array_attrs`` (name -> dict); ``group_attrs`` go on the group. With ``face_size`` the probe
    cubemaps (``layout.PROBE_CUBE_ARRAYS``) are created too. Checksums are accumulated while
    writing (same value as ``keys.array_checksum`` of the whole stored array), so a large dataset
    is never read back to be checksummed. The coordinate arrays ``image_id`` and ``probe_id``
    (strings) are appended like the others; ``face`` (the face
    labels) is written here when there are cubemaps.
    """

    def __init__(self, store: Store, rel_dir: str, split: str, n_images: int, image_hw: tuple[int, int],
                 n_probes: int, face_size: int | None = None, group_attrs: dict[str, Any] | None = None,
                 array_attrs: dict[str, dict[str, Any]] | None = None):
        self.rel = f"{rel_dir}/{split}.zarr" if rel_dir else f"{split}.zarr"
        self.store = store
        store.rm(self.rel)
        self.group = zarr.open_group(store.zarr_store(self.rel), mode="w", zarr_format=3)
        if group_attrs:
            self.group.attrs.update(group_attrs)
        h, w = image_hw
        specs: dict[str, tuple[str, tuple[int, ...], int, int]] = {
            "images": ("float16", (h, w, 3), n_images, IMAGES_PER_SHARD)}
        for name, (dtype, shape) in PROBE_ARRAYS.items():
            specs[name] = (dtype, shape, n_probes, PROBES_PER_SHARD)
        if face_size is not None:
            for name, (dtype, channels) in PROBE_CUBE_ARRAYS.items():
                shape = (6, face_size, face_size) + ((channels,) if channels else ())
                specs[name] = (dtype, shape, n_probes, CUBES_PER_SHARD)
        self.arrays: dict[str, Any] = {}
        for name, (dtype, shape, n, per_shard) in specs.items():
            self.arrays[name] = self.group.create_array(
                name, shape=(n, *shape), dtype=dtype, chunks=(1, *shape),
                shards=(max(1, min(per_shard, n)), *shape), fill_value=0, dimension_names=DIMS[name],
                attributes=(array_attrs or {}).get(name))
        for name in SH_COORDS:  # light_sh / depth_sh name them in their "coordinates" attribute
            self.arrays[name] = self.group.create_array(
                name, shape=(SH_COEFFS,), dtype="int8", chunks=(SH_COEFFS,), fill_value=0,
                dimension_names=DIMS[name], attributes=(array_attrs or {}).get(name))
        coords = {"image_id": (n_images, IMAGES_PER_SHARD * 64), "probe_id": (n_probes, PROBES_PER_SHARD)}
        if face_size is not None:
            coords[FACE_COORD] = (6, 6)
        for name, (n, per_chunk) in coords.items():  # Zarr's variable-length "string": xarray, zarr readers
            self.arrays[name] = self.group.create_array(
                name, shape=(n,), dtype=str, chunks=(max(1, min(per_chunk, n)),), fill_value="",
                dimension_names=DIMS[name], attributes=(array_attrs or {}).get(name))
        self._next = {k: 0 for k in self.arrays}
        self._hash = {}
        for k, a in self.arrays.items():
            hsh = hashlib.sha256()
            hsh.update(f"{np.dtype(a.dtype).str}|{tuple(a.shape)}|".encode())
            self._hash[k] = hsh
        k = np.arange(SH_COEFFS)
        self.append("sh_l", degree_of(k))
        self.append("sh_m", order_of(k))
        if FACE_COORD in self.arrays:
            self.append(FACE_COORD, np.array(FACE_NAMES))

    def append(self, name: str, block: np.ndarray) -> None:
        """Write the next ``len(block)`` items of one array (blocks of a shard's size write fastest)."""
        arr = self.arrays[name]
        block = np.ascontiguousarray(np.asarray(block).astype(arr.dtype))
        start = self._next[name]
        if start + len(block) > arr.shape[0]:
            raise ValueError(f"{self.rel}/{name}: {start + len(block)} items exceed its {arr.shape[0]}")
        if len(block):
            arr[start : start + len(block)] = block
            self._hash[name].update(block_bytes(block, arr.dtype))
        self._next[name] = start + len(block)

    def checksums(self) -> dict[str, str]:
        """Checksums keyed ``zarr:<group>:<array>`` for the manifest (every item must be written).

        Also consolidates the group's metadata, so readers such as ``xarray.open_zarr`` open it in one read.
        """
        for k, a in self.arrays.items():
            if self._next[k] != a.shape[0]:
                raise ValueError(f"{self.rel}/{k}: {self._next[k]} of {a.shape[0]} items written")
        consolidate(self.store, self.rel)
        return {f"zarr:{self.rel}:{k}": h.hexdigest()[:KEY_LENGTH] for k, h in self._hash.items()}


def consolidate(store: Store, rel: str) -> None:
    """Consolidated metadata of a finished group (zarr warns that v3 has no spec for it yet; it is read widely)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)
        zarr.consolidate_metadata(store.zarr_store(rel))
