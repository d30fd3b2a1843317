"""Manifest I/O: one Parquet part file per unit, read back as a dataset, merged by ``compact``."""

from __future__ import annotations

import io
import posixpath

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.dataset as pads
import pyarrow.parquet as pq

from svlight.pipeline.keys import sha256_hex
from svlight.pipeline.store import TMP_MARK, Store
from svlight.schemas.plan import PLAN_SCHEMA

PART_PREFIX = "part-"
COMPACTED_PREFIX = "compacted-"


def manifest_dir(stage: str) -> str:
    return f"manifests/{stage}"


def part_rel(stage: str, key: str) -> str:
    return f"{manifest_dir(stage)}/{PART_PREFIX}{key}.parquet"


def table_to_bytes(table: pa.Table) -> bytes:
    buf = io.BytesIO()
    pq.write_table(table, buf, compression="zstd")
    return buf.getvalue()


def write_part(store: Store, stage: str, key: str, table: pa.Table) -> None:
    """Commit a unit: its part file appears atomically, whole or not at all."""
    store.put_atomic(part_rel(stage, key), table_to_bytes(table))


def _manifest_files(store: Store, stage: str) -> tuple[list[str], list[str]]:
    names = [n for n in store.ls(manifest_dir(stage)) if n.endswith(".parquet") and TMP_MARK not in n]
    parts = [n for n in names if n.startswith(PART_PREFIX)]
    compacted = [n for n in names if n.startswith(COMPACTED_PREFIX)]
    return parts, compacted


def _read_files(store: Store, stage: str, names: list[str], columns: list[str] | None = None) -> pa.Table | None:
    if not names:
        return None
    paths = [store.path(f"{manifest_dir(stage)}/{n}") for n in names]
    ds = pads.dataset(paths, filesystem=store.fs, format="parquet")
    return ds.to_table(columns=columns)


def _latest_per_unit(table: pa.Table) -> pa.Table:
    """Keep, for each unit, the rows of its latest commit (a retried unit supersedes its old rows).

    A row present twice (an interrupted ``compact`` leaves the compacted file and its parts)
    is kept once.
    """
    if table.num_rows == 0:
        return table
    slim = pa.table({"unit_key": table["unit_key"], "item_id": table["item_id"],
                     "committed_at": table["committed_at"], "_row": pa.array(range(table.num_rows), pa.int64())})
    latest = slim.group_by("unit_key").aggregate([("committed_at", "max")])
    one_commit = slim.group_by(["unit_key", "committed_at"]).aggregate([]).num_rows == latest.num_rows
    if one_commit and slim.group_by(["unit_key", "item_id"]).aggregate([]).num_rows == table.num_rows:
        return table  # one commit per unit, each row once: nothing superseded or repeated
    joined = slim.join(latest, keys="unit_key")
    current = joined.filter(pc.equal(joined["committed_at"], joined["committed_at_max"]))
    first = current.group_by(["unit_key", "item_id"]).aggregate([("_row", "min")])["_row_min"]
    return table.take(np.sort(first.to_numpy()))


def read_stage(store: Store, stage: str, columns: list[str] | None = None) -> pa.Table | None:
    """All committed rows of a stage (parts and compacted files), the latest commit per unit."""
    parts, compacted = _manifest_files(store, stage)
    cols = None if columns is None else sorted(set(columns) | {"unit_key", "item_id", "committed_at"})
    table = _read_files(store, stage, compacted + parts, cols)
    if table is None:
        return None
    table = _latest_per_unit(table)
    return table if columns is None else table.select(columns)


def unit_statuses(store: Store, stage: str) -> dict[str, str]:
    """unit key → unit status: failed if any row failed, else ok if any row is ok, else rejected."""
    table = read_stage(store, stage, ["unit_key", "status"])
    out: dict[str, str] = {}
    if table is None:
        return out
    rank = {"failed": 2, "ok": 1, "rejected": 0}
    for key, status in zip(table["unit_key"].to_pylist(), table["status"].to_pylist()):
        if key not in out or rank[status] > rank[out[key]]:
            out[key] = status
    return out


def done_keys(store: Store, stage: str) -> set[str]:
    """Keys of committed units, from file names and compacted key columns only (cheap)."""
    parts, compacted = _manifest_files(store, stage)
    keys = {n[len(PART_PREFIX) : -len(".parquet")] for n in parts}
    ctable = _read_files(store, stage, compacted, ["unit_key"])
    if ctable is not None:
        keys.update(ctable["unit_key"].to_pylist())
    return keys


def compact(store: Store, stage: str, parts_only: bool = False) -> int:
    """Merge a stage's manifest files; returns the number of part files merged.

    By default everything (parts and earlier compacted files) becomes one compacted file.
    With ``parts_only`` just the part files are merged into a new compacted segment, so the
    cost and memory of a compaction stay bounded by the parts, however large the stage.
    The new file is written (atomically) before anything is removed, and readers keep the
    latest commit per unit, so a crash at any point loses nothing.
    """
    parts, compacted = _manifest_files(store, stage)
    if parts_only:
        if not parts:
            return 0
        table = _latest_per_unit(_read_files(store, stage, parts))
        merged = parts
    else:
        if not parts and len(compacted) <= 1:
            return 0
        table = read_stage(store, stage)
        merged = parts + compacted
    assert table is not None
    table = table.sort_by([("unit_key", "ascending"), ("item_id", "ascending")])
    data = table_to_bytes(table)
    name = f"{COMPACTED_PREFIX}{sha256_hex(data)[:16]}.parquet"
    store.put_atomic(f"{manifest_dir(stage)}/{name}", data)
    for n in merged:
        if n != name:
            store.rm(f"{manifest_dir(stage)}/{n}")
    del table, data
    pa.default_memory_pool().release_unused()  # hand the merge's buffers back, or RSS keeps the peak
    return len(parts)


# -- plans --------------------------------------------------------------------------
def plan_rel(stage: str) -> str:
    return f"plans/{stage}.parquet"


def write_plan(store: Store, stage: str, keys: list[str], unit_ids: list[str]) -> None:
    table = pa.table({"unit_key": keys, "unit_id": unit_ids}, schema=PLAN_SCHEMA)
    store.put_atomic(plan_rel(stage), table_to_bytes(table))


def read_plan(store: Store, stage: str) -> pa.Table | None:
    rel = plan_rel(stage)
    if not store.exists(rel):
        return None
    return pq.read_table(store.path(rel), filesystem=store.fs)


def stage_names_on_disk(store: Store) -> list[str]:
    return [posixpath.basename(n) for n in store.ls("manifests")]
