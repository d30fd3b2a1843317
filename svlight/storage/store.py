"""The build root: a local path or an fsspec URL holding manifests and Zarr v3 arrays (docs/pipeline.md, storage layout).

Layout under the root::

    config.json                        resolved config of the last build
    plans/<stage>.parquet              unit keys the last build planned per stage
    manifests/<stage>/part-<key>.parquet   one part file per unit (the commit point)
    manifests/<stage>/compacted-*.parquet  merged parts (``svlight compact``)
    arrays/<stage>/<kk>/<key>.zarr     one Zarr group per unit: chunk = item, shard = unit
    outputs/<stage>/<key>/             other key-named files (the split stage's dataset)
    quarantine/<time>/...              what ``verify --repair`` moved aside (same relative paths)
    .lock, .lock.guard                 the root's lock (``pipeline/lock.py``)
"""

from __future__ import annotations

import contextlib
import os
import posixpath
import uuid
from typing import Any, Iterator

import fsspec
import numpy as np
import zarr
from fsspec.implementations.local import LocalFileSystem

from svlight.storage.keys import array_checksum, streamed_array_checksum

TMP_MARK = ".tmp-"
CONFIG_SNAPSHOT = "config.json"  # resolved config of the last build
LOCK_FILE = ".lock"


class Store:
    """File access relative to a build root, with atomic puts and per-unit Zarr groups."""

    def __init__(self, root: str):
        self.url = str(root)
        self.fs, self.root = fsspec.core.url_to_fs(self.url)
        self.is_local = isinstance(self.fs, LocalFileSystem)
        if self.is_local:
            self.root = os.path.abspath(self.root)

    def __reduce__(self):  # ship the URL, not the filesystem object, to dask workers
        return (Store, (self.url,))

    # -- paths -------------------------------------------------------------------
    def path(self, rel: str) -> str:
        return posixpath.join(self.root, rel) if rel else self.root

    @staticmethod
    def unit_array_rel(stage: str, key: str) -> str:
        return f"arrays/{stage}/{key[:2]}/{key}.zarr"

    @staticmethod
    def unit_output_rel(stage: str, key: str) -> str:
        return f"outputs/{stage}/{key}"

    # -- bytes -------------------------------------------------------------------
    def exists(self, rel: str) -> bool:
        return self.fs.exists(self.path(rel))

    def read_bytes(self, rel: str) -> bytes:
        return self.fs.cat_file(self.path(rel))

    def put_atomic(self, rel: str, data: bytes) -> None:
        """Write a whole file so readers see either nothing or all of it."""
        target = self.path(rel)
        parent = posixpath.dirname(target)
        if self.is_local:
            os.makedirs(parent, exist_ok=True)
            tmp = posixpath.join(parent, f"{TMP_MARK}{uuid.uuid4().hex}-{posixpath.basename(target)}")
            try:
                with open(tmp, "wb") as fh:
                    fh.write(data)
                    fh.flush()
                    os.fsync(fh.fileno())
                os.replace(tmp, target)
            except BaseException as exc:  # a full disk or a signal: leave no half-written temp file behind
                with contextlib.suppress(OSError):
                    os.unlink(tmp)
                if isinstance(exc, OSError) and not exc.filename:
                    raise _named(exc, target) from exc
                raise
        else:  # object stores and the memory filesystem: a single put is atomic
            self.fs.makedirs(parent, exist_ok=True)
            self.fs.pipe_file(target, data)

    def ls(self, rel: str) -> list[str]:
        """Names (not paths) directly under ``rel``; empty when it does not exist."""
        p = self.path(rel)
        try:
            entries = self.fs.ls(p, detail=False)
        except FileNotFoundError:
            return []
        return sorted(posixpath.basename(e.rstrip("/")) for e in entries)

    def walk_files(self, rel: str) -> Iterator[str]:
        """Every file under ``rel``, as paths relative to the root."""
        base = self.path(rel)
        if not self.fs.exists(base):
            return
        for path in self.fs.find(base):
            yield posixpath.relpath(path if self.is_local else "/" + path.lstrip("/"), self.root if self.is_local else "/" + self.root.lstrip("/"))

    def temp_files(self) -> list[str]:
        """Half-written temp files a killed process left (root, plans, manifests, outputs)."""
        folders = ["", "plans"] + [f"manifests/{s}" for s in self.ls("manifests")]
        for stage in self.ls("outputs"):
            folders += [f"outputs/{stage}/{k}" for k in self.ls(f"outputs/{stage}")]
        return [f"{d}/{n}" if d else n for d in folders for n in self.ls(d) if TMP_MARK in n]

    def move(self, src: str, dst: str) -> None:
        """Move a file or folder within the root (a rename on local disks)."""
        a, b = self.path(src), self.path(dst)
        if self.is_local:
            os.makedirs(posixpath.dirname(b), exist_ok=True)
            os.rename(a, b)
        else:
            self.fs.makedirs(posixpath.dirname(b), exist_ok=True)
            self.fs.mv(a, b, recursive=True)

    def rm(self, rel: str, recursive: bool = True) -> None:
        p = self.path(rel)
        if self.fs.exists(p):
            self.fs.rm(p, recursive=recursive)

    # -- zarr --------------------------------------------------------------------
    def zarr_store(self, rel: str, read_only: bool = False) -> Any:
        p = self.path(rel)
        if self.is_local:
            return zarr.storage.LocalStore(p, read_only=read_only)
        return zarr.storage.FsspecStore(fs=_async_fs(self.fs), path=p, read_only=read_only)

    def write_arrays(self, rel: str, arrays: dict[str, np.ndarray], attrs: dict[str, Any] | None = None,
                     item_arrays: tuple[str, ...] | None = None) -> dict[str, str]:
        """Write a unit's arrays as one Zarr group; returns checksums per array.

        Arrays named in ``item_arrays`` (default: all with ndim ≥ 2) are chunked one item
        (leading index) per chunk and sharded as one shard for the whole unit.
        """
        try:
            return self._write_arrays(rel, arrays, attrs, item_arrays)
        except OSError as exc:  # zarr's writes do not say where: name the unit's group
            if exc.filename:
                raise
            raise _named(exc, self.path(rel)) from exc

    def _write_arrays(self, rel: str, arrays: dict[str, np.ndarray], attrs: dict[str, Any] | None,
                      item_arrays: tuple[str, ...] | None) -> dict[str, str]:
        self.rm(rel)  # a killed earlier attempt may have left a partial group here
        group = zarr.open_group(self.zarr_store(rel), mode="w", zarr_format=3)
        if attrs:
            group.attrs.update(attrs)
        sums = {}
        for name, arr in arrays.items():
            arr = np.asarray(arr)
            itemized = (name in item_arrays) if item_arrays is not None else arr.ndim >= 2
            if itemized and arr.ndim >= 1:
                chunks = (1, *arr.shape[1:])
                shards = (max(arr.shape[0], 1), *arr.shape[1:])
            else:
                chunks = tuple(max(s, 1) for s in arr.shape) or None
                shards = None
            chunks = tuple(max(c, 1) for c in chunks) if chunks else chunks
            shards = tuple(max(s, 1) for s in shards) if shards else None
            # Named axes (unique per array, so xarray opens any unit group): <name>_item leads itemized arrays.
            dims = tuple(f"{name}_item" if (i == 0 and itemized) else f"{name}_dim{i}" for i in range(arr.ndim))
            z = group.create_array(name, shape=arr.shape, dtype=arr.dtype, chunks=chunks or "auto",
                                   shards=shards, fill_value=0, dimension_names=dims or None)
            if arr.size:
                z[...] = arr
            sums[name] = array_checksum(arr)
        return sums

    def read_arrays(self, rel: str, names: list[str] | None = None) -> dict[str, np.ndarray]:
        group = zarr.open_group(self.zarr_store(rel, read_only=True), mode="r")
        keys = names if names is not None else sorted(group.array_keys())
        return {k: np.asarray(group[k][...]) for k in keys}

    def array_checksum(self, rel: str, name: str, items_per_read: int = 64) -> str:
        """``keys.array_checksum`` of a stored array, read ``items_per_read`` items at a time (bounded memory)."""
        group = zarr.open_group(self.zarr_store(rel, read_only=True), mode="r")
        arr = group[name]
        blocks = (np.asarray(arr[i : i + items_per_read]) for i in range(0, arr.shape[0], items_per_read)) \
            if arr.ndim else iter([np.asarray(arr[...])])
        return streamed_array_checksum(np.dtype(arr.dtype), tuple(arr.shape), blocks)

    def read_attrs(self, rel: str) -> dict[str, Any]:
        group = zarr.open_group(self.zarr_store(rel, read_only=True), mode="r")
        return dict(group.attrs)


def _named(exc: OSError, path: str) -> OSError:
    """The same error (same class and errno) with the path it happened at."""
    try:
        return type(exc)(exc.errno, exc.strerror or str(exc), path)
    except TypeError:  # an OSError subclass with another signature
        return OSError(exc.errno, exc.strerror or str(exc), path)


def _async_fs(fs: Any) -> Any:
    if getattr(fs, "async_impl", False):
        return fs
    from fsspec.implementations.asyn_wrapper import AsyncFileSystemWrapper

    return AsyncFileSystemWrapper(fs)
