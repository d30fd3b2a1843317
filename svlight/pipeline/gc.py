"""``svlight gc``: remove what no manifest row vouches for (and, on request, stale units)."""

from __future__ import annotations

import json
from dataclasses import dataclass, field

import pyarrow.compute as pc
import pyarrow.parquet as pq

from svlight.storage.manifest_io import (COMPACTED_PREFIX, PART_PREFIX, read_stage, stage_names_on_disk,
                                       table_to_bytes)
from svlight.storage.manifest_query import plan_keys, rows_of_units
from svlight.storage.lock import BuildLock
from svlight.storage.store import Store
from svlight.pipeline.verify import output_dirs, unit_dirs


@dataclass
class GcReport:
    removed: list[str] = field(default_factory=list)


def _drop_stale_rows(store: Store, stage: str, keep: set[str], report: GcReport, dry_run: bool) -> None:
    for name in store.ls(f"manifests/{stage}"):
        rel = f"manifests/{stage}/{name}"
        if name.startswith(PART_PREFIX) and name[len(PART_PREFIX):-len(".parquet")] not in keep:
            report.removed.append(rel)
            if not dry_run:
                store.rm(rel)
        elif name.startswith(COMPACTED_PREFIX):
            # Rewrite this file alone without its stale rows (not the whole stage: parts stay parts).
            table = pq.read_table(store.path(rel), filesystem=store.fs)
            stale = pc.invert(rows_of_units(table, keep))
            n = pc.sum(stale).as_py() or 0
            if n and not dry_run:
                kept = table.filter(pc.invert(stale))
                store.put_atomic(rel, table_to_bytes(kept))
            if n:
                report.removed.append(f"{rel} ({n} stale rows)")


def gc(store: Store, stale: bool = False, dry_run: bool = False) -> GcReport:
    """Remove temp files, orphans and (with ``stale``) stale units, holding the root's lock.

    Raises :class:`LockError` while a build (or another gc) runs: what it is writing has no row yet.
    """
    with BuildLock(store, "gc"):
        return _gc(store, stale, dry_run)


def _gc(store: Store, stale: bool, dry_run: bool) -> GcReport:
    report = GcReport()
    for rel in store.temp_files():
        report.removed.append(rel)
        if not dry_run:
            store.rm(rel)
    for stage in stage_names_on_disk(store):
        if stale:
            keep = plan_keys(store, stage)
            if keep is not None:
                _drop_stale_rows(store, stage, keep, report, dry_run)
    referenced: set[str] = set()
    for stage in stage_names_on_disk(store):
        table = read_stage(store, stage, ["array_path", "checksums"])
        if table is None:
            continue
        for row in table.to_pylist():
            if row["array_path"]:
                referenced.add(row["array_path"])
            sums = json.loads(row["checksums"] or "{}")
            referenced.update(output_dirs(sums))
    for top in ("arrays", "outputs"):
        for _stage, dirs in unit_dirs(store, top).items():
            for d in sorted(dirs - referenced):
                report.removed.append(d)
                if not dry_run:
                    store.rm(d)
    return report
