"""Running one unit where it is scheduled: call the stage, then commit its manifest rows.

Arrays are written by the stage (to their key-named location) before the rows; the part
file is written last and atomically, so a unit with a row is done (docs/pipeline.md, the unit contract).
"""

from __future__ import annotations

import datetime as dt
import json
import os
import socket
import time
import traceback
from dataclasses import dataclass
from typing import Any

import pyarrow as pa

from svlight.storage.manifest_io import write_part
from svlight.pipeline.config import config_from_dict
from svlight.pipeline.faults import environment_fault
from svlight.storage.keys import canonical_json, sha256_hex
from svlight.pipeline.registry import load_stages
from svlight.pipeline.stage import Stage, UnitContext, UnitSpec
from svlight.pipeline.status import Rejected, Status
from svlight.storage.store import Store
from svlight.schemas.manifest import NO_DIGEST, manifest_schema


@dataclass(frozen=True)
class UnitTask:
    """Everything a worker needs to run one unit (small and picklable)."""

    registry: str
    stage: str
    key: str
    spec: UnitSpec
    config: dict[str, Any]
    root: str
    threads: int = 0  # Dr.Jit threads; 0 = the cores this process may use


@dataclass(frozen=True)
class UnitOutcome:
    stage: str
    key: str
    unit_id: str
    status: str
    rows: int
    message: str  # the failure or rejection, one line; "" when ok
    duration_s: float


def _worker_name() -> str:
    return f"{socket.gethostname()}:{os.getpid()}"


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def traceback_digest(exc: BaseException) -> str:
    """Digest of where an error arose (frames and class, not the message), to group failures."""
    frames = traceback.extract_tb(exc.__traceback__)
    shape = [(os.path.basename(f.filename), f.name, f.lineno) for f in frames]
    return sha256_hex(canonical_json([type(exc).__name__, shape]))[:16]


def failure_row(exc: BaseException) -> dict[str, Any]:
    return {
        "status": Status.FAILED.value,
        "error_class": type(exc).__name__,
        "error_message": _one_line(str(exc)) or type(exc).__name__,
        "traceback_digest": traceback_digest(exc),
        "traceback": "".join(traceback.format_exception(exc))[-8000:],
    }


def _row_digest(stage: Stage, row: dict[str, Any]) -> str:
    digested = {f.name: row.get(f.name) for f in stage.schema
                if (f.metadata or {}).get(NO_DIGEST) != b"false"}
    digested.update({k: row.get(k) for k in ("item_id", "status", "reason", "error_class")})
    return sha256_hex(canonical_json(digested))[:32]


def rows_to_table(stage: Stage, task: UnitTask, rows: list[dict[str, Any]], *, array_path: str | None,
                  checksums: dict[str, str], duration_s: float) -> pa.Table:
    """Complete the stage's rows with the common columns and type them with its schema."""
    schema = manifest_schema(stage.schema)
    allowed = set(schema.names)
    now = dt.datetime.now(dt.timezone.utc)
    full = []
    for i, row in enumerate(rows):
        unknown = set(row) - allowed
        if unknown:
            raise ValueError(f"stage '{stage.name}' returned unknown manifest columns {sorted(unknown)}")
        r = dict(row)
        r.setdefault("item_id", task.spec.unit_id if len(rows) == 1 else str(i))
        r.setdefault("status", Status.OK.value)
        r.update(
            stage=stage.name,
            stage_version=stage.version,
            unit_key=task.key,
            unit_id=task.spec.unit_id,
            inputs=task.spec.inputs.as_column(),
            array_path=array_path,
            checksums=json.dumps(checksums, sort_keys=True),
            committed_at=now,
            duration_s=duration_s,
            worker=_worker_name(),
        )
        r["row_digest"] = _row_digest(stage, r)
        full.append(r)
    return pa.Table.from_pylist(full, schema=schema)


def _unit_status(rows: list[dict[str, Any]]) -> tuple[str, str]:
    statuses = [r.get("status", Status.OK.value) for r in rows]
    for wanted in (Status.FAILED.value, Status.OK.value, Status.REJECTED.value):
        if wanted in statuses:
            msg = ""
            if wanted != Status.OK.value:
                r = rows[statuses.index(wanted)]
                msg = r.get("reason") or f"{r.get('error_class')}: {r.get('error_message')}"
            return wanted, msg
    return Status.OK.value, ""


def _resolve_threads(requested: int) -> int:
    if requested > 0:
        return requested
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def _commit(store: Store, stage: str, task: UnitTask, table: pa.Table) -> None:
    """Write the unit's part file; a disk that refuses it is an environment fault."""
    try:
        write_part(store, stage, task.key, table)
    except OSError as exc:
        fault = environment_fault(exc, task.root)
        if fault is None:
            raise
        raise fault from exc


def execute_unit(task: UnitTask) -> UnitOutcome:
    """Run one unit and commit its rows.

    Errors inside the stage become a ``failed`` row; environment faults (a full disk, a
    permission, an I/O error) raise :class:`EnvironmentFault` and record nothing.
    """
    stages = {s.name: s for s in load_stages(task.registry)}
    stage = stages[task.stage]
    store = Store(task.root)
    config = config_from_dict(task.config)
    ctx = UnitContext(stage, task.key, task.spec, config, store, threads=_resolve_threads(task.threads))
    t0 = time.perf_counter()
    try:
        ctx.start_renderer()  # a variant that cannot be used fails the unit, like any error of its own
        rows = stage.run(ctx)
        if not rows:
            raise RuntimeError(f"stage '{stage.name}' returned no manifest rows")
    except Rejected as rej:
        rows = [{"status": Status.REJECTED.value, "reason": rej.reason}]
    except Exception as exc:  # recorded, never lost: the unit is 'failed' and retryable
        fault = environment_fault(exc, task.root)
        if fault is not None:  # the machine's fault, not the unit's: record nothing, stop the build
            raise fault from exc
        rows = [failure_row(exc)]
    duration = time.perf_counter() - t0
    try:
        table = rows_to_table(stage, task, rows, array_path=ctx.array_path, checksums=ctx.checksums,
                              duration_s=duration)
    except Exception as exc:  # a stage returned rows its schema does not accept
        rows = [failure_row(exc)]
        table = rows_to_table(stage, task, rows, array_path=None, checksums={}, duration_s=duration)
    _commit(store, stage.name, task, table)
    status, message = _unit_status(rows)
    return UnitOutcome(stage.name, task.key, task.spec.unit_id, status, len(rows), message, duration)


def commit_lost_unit(task: UnitTask, exc: BaseException) -> UnitOutcome:
    """Record a unit whose worker died (after the allowed retries) as failed."""
    stages = {s.name: s for s in load_stages(task.registry)}
    stage = stages[task.stage]
    rows = [failure_row(exc)]
    table = rows_to_table(stage, task, rows, array_path=None, checksums={}, duration_s=0.0)
    _commit(Store(task.root), stage.name, task, table)
    return UnitOutcome(stage.name, task.key, task.spec.unit_id, Status.FAILED.value, 1,
                       f"{type(exc).__name__}: {_one_line(str(exc))}", 0.0)
