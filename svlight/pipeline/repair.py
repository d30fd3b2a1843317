"""``svlight verify --repair``: quarantine what verify found bad, re-run exactly those units.

1. Under the root's lock: damaged manifest files, and every row and the data of each unit whose
   data failed its checksums (or is gone), are *moved* to ``ROOT/quarantine/<UTC time>/`` with
   their relative paths (nothing is deleted); those units now count as missing.
2. A build with the last build's config (``config.json``) re-runs the stages that lost units;
   only the missing units run, so the rest of the root is untouched.
3. Under the lock again: orphans left over (data of quarantined rows no plan wants) are moved
   to the quarantine too, half-written temp files removed; then the root is verified.
"""

from __future__ import annotations

import time
import uuid
from dataclasses import dataclass, field

import pyarrow.compute as pc
import pyarrow.parquet as pq
from rich.console import Console

from svlight.storage.manifest_io import COMPACTED_PREFIX, PART_PREFIX, manifest_dir, table_to_bytes
from svlight.storage.manifest_query import rows_of_units, snapshot
from svlight.pipeline.config import config_from_dict
from svlight.storage.lock import BuildLock
from svlight.pipeline.runner import BuildOptions, BuildReport, run_build
from svlight.storage.store import Store
from svlight.pipeline.verify import VerifyReport, verify

QUARANTINE = "quarantine"


@dataclass
class RepairReport:
    before: VerifyReport
    after: VerifyReport | None = None
    quarantine: str = ""  # root-relative folder of this repair's quarantine
    moved: list[str] = field(default_factory=list)  # root-relative paths moved into the quarantine
    removed: list[str] = field(default_factory=list)  # temp files deleted
    build: BuildReport | None = None
    needs_build: str = ""  # why no re-run happened (no config snapshot); the user must build


def _quarantine_rows(store: Store, stage: str, keys: set[str], qdir: str, report: RepairReport) -> None:
    """Move every row of these units (in part files and compacted segments) into the quarantine."""
    for name in store.ls(manifest_dir(stage)):
        rel = f"{manifest_dir(stage)}/{name}"
        if name.startswith(PART_PREFIX) and name[len(PART_PREFIX):-len(".parquet")] in keys:
            _move(store, rel, qdir, report)
        elif name.startswith(COMPACTED_PREFIX) and name.endswith(".parquet"):
            table = pq.read_table(store.path(rel), filesystem=store.fs)
            bad = rows_of_units(table, keys)
            if not (pc.sum(bad).as_py() or 0):
                continue
            # The quarantined copy is written before the segment shrinks: a crash loses no row.
            store.put_atomic(f"{qdir}/{rel}", table_to_bytes(table.filter(bad)))
            kept = table.filter(pc.invert(bad))
            if kept.num_rows:
                store.put_atomic(rel, table_to_bytes(kept))
            else:
                store.rm(rel)
            report.moved.append(f"{rel} (rows of {len(keys)} unit(s))")


def _move(store: Store, rel: str, qdir: str, report: RepairReport) -> None:
    if store.exists(rel):
        store.move(rel, f"{qdir}/{rel}")
        report.moved.append(rel)


def _quarantine(store: Store, found: VerifyReport, qdir: str, report: RepairReport) -> None:
    for rel in found.damaged_files:
        _move(store, rel, qdir, report)
    for stage, keys in sorted(found.bad_units.items()):
        _quarantine_rows(store, stage, keys, qdir, report)
        for key in sorted(keys):
            _move(store, Store.unit_array_rel(stage, key), qdir, report)
            _move(store, Store.unit_output_rel(stage, key), qdir, report)


def _tidy(store: Store, qdir: str, report: RepairReport) -> None:
    found = verify(store)
    for rel in found.orphans:
        _move(store, rel, qdir, report)
    for rel in found.temp_files:
        store.rm(rel)
        report.removed.append(rel)


def repair(store: Store, opts: BuildOptions | None = None, console: Console | None = None) -> RepairReport:
    """Quarantine bad units and damaged manifest files, re-run them, verify again."""
    console = console or Console(stderr=True)
    qdir = f"{QUARANTINE}/{time.strftime('%Y%m%dT%H%M%SZ', time.gmtime())}-{uuid.uuid4().hex[:6]}"
    with BuildLock(store, "repair", say=console.print):
        found = verify(store)
        report = RepairReport(before=found, quarantine=qdir)
        if found.clean:
            report.after = found
            return report
        _quarantine(store, found, qdir, report)
    stages = set(found.bad_units) | {rel.split("/")[1] for rel in found.damaged_files}
    snap = snapshot(store)
    if stages and snap is None:
        report.needs_build = f"{store.url} has no config.json: re-run svlight build CONFIG --out {store.url}"
    elif stages:
        base = opts or BuildOptions()
        run_opts = BuildOptions(registry=snap.get("registry", base.registry), stages=tuple(sorted(stages)),
                                workers=base.workers, scheduler=base.scheduler, cluster=base.cluster)
        report.build = run_build(config_from_dict(snap["config"]), store.url, run_opts, console)
    with BuildLock(store, "repair", say=console.print):
        _tidy(store, qdir, report)
    report.after = verify(store)
    return report
