"""Builds on a real dask scheduler with two worker processes, joined by address."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path
from typing import Iterator

import pytest

from pipeline_helpers import (build, free_port, kill_session, numbers_config, procedural_toml, quiet_console,
                              require_scene_sources, run_cli, stage_report, submitted)
from svlight.storage.manifest_io import read_stage
from svlight.pipeline.config import load_config
from svlight.pipeline.runner import BuildOptions, run_build
from svlight.storage.store import Store
from svlight.pipeline.verify import verify

N_WORKERS = 2


def _wait_for_workers(address: str, n: int, timeout_s: float = 90) -> None:
    from distributed import Client

    deadline = time.monotonic() + timeout_s
    while True:
        try:
            with Client(address, timeout="10s") as client:
                client.wait_for_workers(n, timeout=max(1.0, deadline - time.monotonic()))
                return
        except (OSError, TimeoutError):
            if time.monotonic() > deadline:
                raise


@pytest.fixture(scope="module")
def scheduler(tmp_path_factory: pytest.TempPathFactory) -> Iterator[str]:
    """``tcp://127.0.0.1:<port>`` of a scheduler with two single-thread workers; torn down after."""
    logs = tmp_path_factory.mktemp("dask-logs")
    address = f"tcp://127.0.0.1:{free_port()}"
    commands = [[sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                 "--port", address.rsplit(":", 1)[1], "--no-dashboard"]]
    commands += [[sys.executable, "-m", "distributed.cli.dask_worker", address, "--nthreads", "1",
                  "--no-dashboard", "--name", f"w{i}"] for i in range(N_WORKERS)]
    procs: list[subprocess.Popen] = []
    try:
        for i, cmd in enumerate(commands):
            log = open(logs / f"proc{i}.log", "w")
            procs.append(subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, start_new_session=True))
            log.close()
        _wait_for_workers(address, N_WORKERS)
        yield address
    finally:
        for proc in reversed(procs):  # workers first, then the scheduler
            kill_session(proc)


def test_build_through_a_scheduler_matches_sync(scheduler: str, tmp_path: Path) -> None:
    cfg = numbers_config(8)
    console = quiet_console()
    remote = build(cfg, tmp_path / "remote", cluster=None, scheduler=scheduler, console=console)
    assert "starting executor: scheduler" in console.file.getvalue()
    assert remote.exit_code == 0 and submitted(remote) == {"numbers": 8, "squares": 8, "total": 1}
    build(cfg, tmp_path / "sync")
    a, b = verify(Store(str(tmp_path / "remote"))), verify(Store(str(tmp_path / "sync")))
    assert a.clean and a.digest == b.digest
    workers = set(read_stage(Store(str(tmp_path / "remote")), "squares")["worker"].to_pylist())
    assert 1 <= len(workers) <= N_WORKERS
    assert build(cfg, tmp_path / "remote", cluster=None, scheduler=scheduler).submitted == 0


def test_failures_on_remote_workers_are_recorded(scheduler: str, tmp_path: Path) -> None:
    cfg = numbers_config(4, scenes={"paths": ["fail:n000001"]})
    report = build(cfg, tmp_path, cluster=None, scheduler=scheduler)
    assert report.exit_code == 1
    assert dict(stage_report(report, "numbers").counts) == {"ok": 3, "failed": 1}
    rows = read_stage(Store(str(tmp_path)), "numbers").to_pylist()
    [failed] = [r for r in rows if r["status"] == "failed"]
    assert failed["unit_id"] == "n000001" and failed["error_class"] == "ValueError"


def test_cli_build_with_scheduler_matches_local(scheduler: str, tmp_path: Path) -> None:
    require_scene_sources()
    cfg = tmp_path / "cfg.toml"
    cfg.write_text(procedural_toml(3))
    remote = run_cli("build", str(cfg), "--out", str(tmp_path / "remote"), "--scheduler", scheduler,
                     "--until", "ingest")
    assert remote.returncode == 0, remote.stderr
    local = run_build(load_config(cfg), str(tmp_path / "local"), BuildOptions(until="ingest", cluster="sync"),
                      console=quiet_console())
    assert local.exit_code == 0
    a, b = verify(Store(str(tmp_path / "remote"))), verify(Store(str(tmp_path / "local")))
    assert a.clean and b.clean and a.digest == b.digest
    assert read_stage(Store(str(tmp_path / "remote")), "ingest").num_rows == 3
