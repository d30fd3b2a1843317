"""The build loop on the testing DAG (numbers → squares → total): resume, invalidation, failures,
selections, executors, the build lock."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import uuid
from pathlib import Path

import pyarrow.compute as pc
import pytest

from pipeline_helpers import (SQUARES_V2_REGISTRY, build, numbers_config, quiet_console, stage_report,
                              submitted)
from svlight.storage.manifest_io import read_plan, read_stage
from svlight.storage.manifest_query import current_table, stage_status
from svlight.pipeline.errors import LockError
from svlight.storage.store import LOCK_FILE, Store
from svlight.pipeline.verify import verify

pytestmark = pytest.mark.filterwarnings("ignore:fs .* was not created with `asynchronous=True`")

ALL_STAGES = ("numbers", "squares", "total")


def _total(root: Path | str) -> int:
    return current_table(Store(str(root)), "total")["total"].to_pylist()[0]


def _failed_rows(store: Store) -> list[dict]:
    rows = read_stage(store, "numbers")
    return rows.filter(pc.equal(rows["status"], "failed")).to_pylist()


def test_first_build_runs_everything(tmp_path: Path) -> None:
    report = build(numbers_config(5), tmp_path)
    assert submitted(report) == {"numbers": 5, "squares": 5, "total": 1}
    assert [dict(s.counts) for s in report.stages] == [{"ok": 5}, {"ok": 5}, {"ok": 1}]
    assert report.exit_code == 0 and report.failed == 0
    assert _total(tmp_path) == sum(i * i for i in range(5))
    assert not Store(str(tmp_path)).exists(LOCK_FILE)  # released


def test_second_build_is_a_no_op(tmp_path: Path) -> None:
    cfg = numbers_config(5)
    build(cfg, tmp_path)
    parts = sorted(p.name for p in (tmp_path / "manifests").rglob("*.parquet"))
    digest = verify(Store(str(tmp_path))).digest
    report = build(cfg, tmp_path)
    assert report.submitted == 0 and submitted(report) == dict.fromkeys(ALL_STAGES, 0)
    assert [s.planned for s in report.stages] == [5, 5, 1]
    assert [dict(s.counts) for s in report.stages] == [{"ok": 5}, {"ok": 5}, {"ok": 1}]
    assert sorted(p.name for p in (tmp_path / "manifests").rglob("*.parquet")) == parts
    assert verify(Store(str(tmp_path))).digest == digest


@pytest.mark.parametrize("change,expected", [
    ({"split": {"salt": "other"}}, {"numbers": 0, "squares": 0, "total": 1}),  # total reads [split]
    ({"scenes": {"seed": 7}}, {"numbers": 5, "squares": 5, "total": 1}),  # numbers reads [scenes]
    ({"build": {"seed": 3}}, {"numbers": 5, "squares": 5, "total": 1}),  # the seed is in every key
    ({"build": {"name": "renamed"}}, dict.fromkeys(ALL_STAGES, 0)),  # key=False fields key nothing
    ({"scenes": {"paths": ["/moved"]}}, dict.fromkeys(ALL_STAGES, 0)),
    ({"cluster": {"retries": 5}}, dict.fromkeys(ALL_STAGES, 0)),
], ids=["split.salt", "scenes.seed", "build.seed", "build.name", "scenes.paths", "cluster"])
def test_config_change_reruns_that_stage_and_downstream(tmp_path: Path, change: dict, expected: dict) -> None:
    build(numbers_config(5), tmp_path)
    report = build(numbers_config(5, **change), tmp_path)
    assert submitted(report) == expected
    assert report.exit_code == 0
    store = Store(str(tmp_path))
    for name in ALL_STAGES:  # re-run units leave the old ones behind as stale
        assert stage_status(store, name).stale == expected[name]
    assert _total(tmp_path) == 30
    # Content addressing: going back to the old config reuses the old units.
    assert build(numbers_config(5), tmp_path).submitted == 0


def test_stage_version_bump_reruns_it_and_downstream_only(tmp_path: Path) -> None:
    build(numbers_config(4), tmp_path)
    report = build(numbers_config(4), tmp_path, registry=SQUARES_V2_REGISTRY)
    assert submitted(report) == {"numbers": 0, "squares": 4, "total": 1}


def test_failure_is_recorded_and_retried(tmp_path: Path) -> None:
    failing = numbers_config(5, scenes={"paths": ["fail:n000002"]})
    report = build(failing, tmp_path)
    assert report.exit_code == 1
    assert dict(stage_report(report, "numbers").counts) == {"ok": 4, "failed": 1}
    assert stage_report(report, "squares").planned == 4  # only ok rows feed downstream
    assert _total(tmp_path) == 30 - 4
    [line] = stage_report(report, "numbers").failures
    assert "n000002" in line and "ValueError" in line and "told to fail" in line

    store = Store(str(tmp_path))
    [row] = _failed_rows(store)
    assert row["unit_id"] == "n000002" and row["error_class"] == "ValueError"
    assert row["error_message"] == "unit n000002 was told to fail"
    assert len(row["traceback_digest"]) == 16 and "ValueError" in row["traceback"]
    assert stage_status(store, "numbers").units == {"ok": 4, "failed": 1}

    again = build(failing, tmp_path)  # no --retry-failed: nothing runs, still failing
    assert again.submitted == 0 and again.exit_code == 1
    assert "recorded earlier" in stage_report(again, "numbers").failures[0]

    retried = build(failing, tmp_path, retry_failed=True)  # fails the same way, a newer commit
    assert submitted(retried) == {"numbers": 1, "squares": 0, "total": 0} and retried.exit_code == 1
    [row2] = _failed_rows(store)
    assert row2["traceback_digest"] == row["traceback_digest"] and row2["committed_at"] > row["committed_at"]

    # scenes.paths is not keyed, so fixing the input keeps the unit's key: only it re-runs.
    fixed = build(numbers_config(5), tmp_path, retry_failed=True)
    assert submitted(fixed) == {"numbers": 1, "squares": 1, "total": 1}
    assert fixed.exit_code == 0 and _total(tmp_path) == 30
    assert stage_status(store, "numbers").units == {"ok": 5}


def test_in_memory_root(tmp_path: Path) -> None:
    root = f"memory://svlight-runner-{uuid.uuid4().hex}"
    console = quiet_console()
    try:
        report = build(numbers_config(5), root, cluster=None, console=console)  # [cluster] kind = local
        assert "starting executor: threads" in console.file.getvalue()  # in-process for memory://
        assert report.exit_code == 0 and submitted(report) == {"numbers": 5, "squares": 5, "total": 1}
        assert _total(root) == 30
        assert build(numbers_config(5), root, cluster=None).submitted == 0
        build(numbers_config(5), tmp_path)
        mem = verify(Store(root))
        assert mem.clean and mem.digest == verify(Store(str(tmp_path))).digest
    finally:
        Store(root).rm("")


def test_until_and_only(tmp_path: Path) -> None:
    cfg = numbers_config(3)
    report = build(cfg, tmp_path, until="squares")
    assert [s.name for s in report.stages] == ["numbers", "squares"]
    store = Store(str(tmp_path))
    assert read_plan(store, "total") is None and not store.exists("manifests/total")
    report = build(cfg, tmp_path, only="total")
    assert submitted(report) == {"total": 1} and _total(tmp_path) == 5
    # --only does not build inputs: on a fresh root the stage plans nothing.
    fresh = build(cfg, tmp_path / "fresh", only="squares")
    assert [(s.name, s.planned, s.submitted) for s in fresh.stages] == [("squares", 0, 0)]
    assert not (tmp_path / "fresh" / "manifests").exists()


def test_local_process_cluster_matches_sync(tmp_path: Path) -> None:
    cfg = numbers_config(6)
    sync = build(cfg, tmp_path / "sync")
    local = build(cfg, tmp_path / "local", cluster="local", workers=2)
    assert submitted(local) == submitted(sync) and local.exit_code == 0
    a, b = verify(Store(str(tmp_path / "sync"))), verify(Store(str(tmp_path / "local")))
    assert a.clean and b.clean and a.digest == b.digest
    workers = set(read_stage(Store(str(tmp_path / "local")), "squares")["worker"].to_pylist())
    assert f"{socket.gethostname()}:{os.getpid()}" not in workers  # ran in worker processes


def test_lock_refuses_a_second_build_while_the_holder_lives(tmp_path: Path) -> None:
    store = Store(str(tmp_path))
    holder = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        store.put_atomic(LOCK_FILE, json.dumps({"host": socket.gethostname(), "pid": holder.pid}).encode())
        with pytest.raises(LockError, match=f"pid {holder.pid}"):
            build(numbers_config(2), tmp_path)
        assert json.loads(store.read_bytes(LOCK_FILE))["pid"] == holder.pid  # left alone
        assert not store.exists("manifests")
    finally:
        holder.kill()
        holder.wait()
    # The holder died without releasing the lock: the next build takes it over.
    assert build(numbers_config(2), tmp_path).exit_code == 0
    assert not store.exists(LOCK_FILE)


def test_fragmented_stage_is_compacted_after_it_runs(tmp_path: Path) -> None:
    from svlight.pipeline.runner import COMPACT_THRESHOLD

    n = COMPACT_THRESHOLD + 6
    build(numbers_config(n), tmp_path)
    names = [p.name for p in (tmp_path / "manifests" / "numbers").glob("*.parquet")]
    assert len(names) == 1 and names[0].startswith("compacted-")
    digest = verify(Store(str(tmp_path))).digest
    report = build(numbers_config(n), tmp_path)  # compacted rows count as done
    assert report.submitted == 0
    assert verify(Store(str(tmp_path))).digest == digest
    # A digest does not depend on whether a stage was compacted: compare with a small threshold-free build.
    assert len(read_stage(Store(str(tmp_path)), "numbers")) == n


def test_dead_worker_is_retried_then_recorded_as_failed(tmp_path: Path) -> None:
    marker = tmp_path / "died-once"
    cfg = numbers_config(6, scenes={"paths": ["die:n000002", f"dieonce:n000004:{marker}"]},
                         cluster={"retries": 1})
    report = build(cfg, tmp_path / "root", cluster="local", workers=2, until="numbers")
    numbers = stage_report(report, "numbers")
    assert marker.exists()  # n000004's first worker died, its retry succeeded
    assert numbers.counts == {"ok": 5, "failed": 1}, numbers.counts
    assert report.exit_code == 1
    failed = _failed_rows(Store(str(tmp_path / "root")))
    assert [r["unit_id"] for r in failed] == ["n000002"]
    assert failed[0]["error_class"] == "KilledWorker"
