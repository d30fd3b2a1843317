"""Manifest I/O: one Parquet part file per unit, read back as a dataset, merged by ``compact``."""

from __future__ import annotations

import io
import logging
import posixpath

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.dataset as pads
import pyarrow.parquet as pq

from svlight.storage.keys import sha256_hex
from svlight.storage.store import TMP_MARK, Store
from svlight.schemas.plan import PLAN_SCHEMA

_log = logging.getLogger(__name__)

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


Damaged = list  # collects "ROOT-relative path: reason" of manifest files that could not be read


def _report_damaged(rel: str, exc: BaseException, damaged: Damaged | None) -> None:
    reason = " ".join(str(exc).split())[:200] or type(exc).__name__
    line = f"{rel}: {type(exc).__name__}: {reason}"
    if damaged is not None:
        damaged.append(line)
    else:
        _log.warning("damaged manifest file skipped (its units count as missing; "
                     "svlight verify ROOT --repair quarantines it): %s", line)


def _read_files(store: Store, stage: str, names: list[str], columns: list[str] | None = None,
                damaged: Damaged | None = None) -> pa.Table | None:
    """The rows of these manifest files; a file that cannot be read is reported and skipped."""
    if not names:
        return None
    rels = [f"{manifest_dir(stage)}/{n}" for n in names]
    try:
        ds = pads.dataset([store.path(r) for r in rels], filesystem=store.fs, format="parquet")
        return ds.to_table(columns=columns)
    except (pa.ArrowException, OSError, ValueError):
        pass  # some file is damaged: read them one by one to find it and keep the others
    tables = []
    for rel in rels:
        try:
            t = pq.read_table(store.path(rel), filesystem=store.fs, columns=columns)
        except FileNotFoundError:
            continue  # removed since it was listed (a concurrent compact): its rows are elsewhere
        except (pa.ArrowException, OSError, ValueError) as exc:
            _report_damaged(rel, exc, damaged)
            continue
        tables.append(t)
    if not tables:
        return None
    try:
        return pa.concat_tables(tables, promote_options="permissive")
    except pa.ArrowException:  # a file with foreign columns: keep the files that match the first
        first = tables[0].schema
        keep = []
        for rel, t in zip(rels, tables):
            if t.schema.equals(first):
                keep.append(t)
            else:
                _report_damaged(rel, ValueError("columns differ from the stage's other manifest files"), damaged)
        return pa.concat_tables(keep)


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


def read_stage(store: Store, stage: str, columns: list[str] | None = None,
               damaged: Damaged | None = None) -> pa.Table | None:
    """All committed rows of a stage (parts and compacted files), the latest commit per unit.

    A manifest file that cannot be read is skipped (its units count as missing) and named in
    ``damaged`` when given, else in a logged warning.
    """
    parts, compacted = _manifest_files(store, stage)
    cols = None if columns is None else sorted(set(columns) | {"unit_key", "item_id", "committed_at"})
    table = _read_files(store, stage, compacted + parts, cols, damaged)
    if table is None:
        return None
    table = _latest_per_unit(table)
    return table if columns is None else table.select(columns)


def unit_statuses(store: Store, stage: str) -> dict[str, str]:
    """unit key → unit status: failed if any row failed, else ok if any row is ok, else rejected."""
    return statuses_of(read_stage(store, stage, ["unit_key", "status"]))


def statuses_of(table: pa.Table | None) -> dict[str, str]:
    """unit key → unit status of a table with ``unit_key`` and ``status`` columns."""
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
    damaged: Damaged = []
    if parts_only:
        if not parts:
            return 0
        table = _read_files(store, stage, parts, damaged=damaged)
        table = None if table is None else _latest_per_unit(table)
        merged = parts
    else:
        if not parts and len(compacted) <= 1:
            return 0
        table = read_stage(store, stage, damaged=damaged)
        merged = parts + compacted
    for line in damaged:  # never merged, never removed: left for verify --repair to quarantine
        _log.warning("damaged manifest file not compacted: %s", line)
    bad = {posixpath.basename(line.split(": ", 1)[0]) for line in damaged}
    merged = [n for n in merged if n not in bad]
    if table is None or not merged:
        return 0
    table = table.sort_by([("unit_key", "ascending"), ("item_id", "ascending")])
    data = table_to_bytes(table)
    name = f"{COMPACTED_PREFIX}{sha256_hex(data)[:16]}.parquet"
    store.put_atomic(f"{manifest_dir(stage)}/{name}", data)
    for n in merged:
        if n != name:
            store.rm(f"{manifest_dir(stage)}/{n}")
    del table, data
    pa.default_memory_pool().release_unused()  # hand the merge's buffers back, or RSS keeps the peak
    return len([n for n in parts if n in merged])


# -- plans --------------------------------------------------------------------------
def plan_rel(stage: str) -> str:
    return f"plans/{stage}.parquet"


def write_plan(store: Store, stage: str, keys: list[str], unit_ids: list[str]) -> None:
    table = pa.table({"unit_key": keys, "unit_id": unit_ids}, schema=PLAN_SCHEMA)
    store.put_atomic(plan_rel(stage), table_to_bytes(table))


def read_plan(store: Store, stage: str) -> pa.Table | None:
    """The unit keys the last build planned for a stage; None when absent or unreadable (warned)."""
    rel = plan_rel(stage)
    if not store.exists(rel):
        return None
    try:
        return pq.read_table(store.path(rel), filesystem=store.fs)
    except (pa.ArrowException, OSError, ValueError) as exc:
        _log.warning("unreadable plan %s skipped (the next build rewrites it): %s", rel,
                     " ".join(str(exc).split())[:200])
        return None


def stage_names_on_disk(store: Store) -> list[str]:
    return [posixpath.basename(n) for n in store.ls("manifests") if TMP_MARK not in n]
