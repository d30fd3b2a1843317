"""Shared helpers for the engine tests: quiet builds of the testing DAG, CLI runs, process groups.

Also two small stage lists built on ``svlight.pipeline.testing`` for tests that need what the
testing DAG lacks: a stage writing a non-Zarr output file, and a bumped stage version.
Their registry paths (``pipeline_helpers:...``) import in-process only (sync/threads executors).
"""

from __future__ import annotations

import copy
import dataclasses
import io
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path
from typing import Any, Iterable

import psutil
import pyarrow as pa
import pytest
from rich.console import Console

from svlight.pipeline.config import preset_config
from svlight.pipeline.config_schema import Config
from svlight.pipeline.runner import BuildOptions, BuildReport, StageReport, run_build
from svlight.pipeline.stage import PlanContext, Stage, UnitContext, UnitSpec
from svlight.pipeline.testing import REGISTRY, STAGES

FILE_REGISTRY = "pipeline_helpers:FILE_STAGES"
SQUARES_V2_REGISTRY = "pipeline_helpers:SQUARES_V2_STAGES"


# -- stage lists ---------------------------------------------------------------------
def _plan_notes(ctx: PlanContext) -> Iterable[UnitSpec]:
    rows = ctx.row_dicts("total")
    if rows:
        yield UnitSpec(unit_id="notes", inputs={"total": rows[0]["unit_key"]}, params={"total": rows[0]["total"]})


def _run_notes(ctx: UnitContext) -> list[dict[str, Any]]:
    ctx.put_output("notes.txt", f"total={ctx.params['total']}\n".encode())
    return [{"lines": 1}]


NOTES = Stage("notes", 1, ("total",), ("build",), "all", pa.schema([("lines", pa.int64())]), _plan_notes, _run_notes)
FILE_STAGES = (*STAGES, NOTES)
SQUARES_V2_STAGES = (STAGES[0], dataclasses.replace(STAGES[1], version=2), STAGES[2])


# -- builds --------------------------------------------------------------------------
def quiet_console() -> Console:
    """A console that records the build's messages instead of printing them."""
    return Console(file=io.StringIO(), width=300)


def _merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    out = copy.deepcopy(base)
    for k, v in over.items():
        out[k] = _merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def numbers_config(n: int = 5, **sections: dict[str, Any]) -> Config:
    """Paper defaults with ``n`` numbers; keyword arguments override whole config sections' keys."""
    return preset_config("paper", _merge({"scenes": {"n_houses": n}}, sections))


def build(config: Config, root: str | Path, *, registry: str = REGISTRY, cluster: str | None = "sync",
          console: Console | None = None, **opts: Any) -> BuildReport:
    return run_build(config, str(root), BuildOptions(registry=registry, cluster=cluster, **opts),
                     console=console or quiet_console())


def stage_report(report: BuildReport, name: str) -> StageReport:
    return next(s for s in report.stages if s.name == name)


def submitted(report: BuildReport) -> dict[str, int]:
    return {s.name: s.submitted for s in report.stages}


# -- command line and processes -------------------------------------------------------
def run_cli(*args: str, cwd: str | Path | None = None, timeout: float = 180) -> subprocess.CompletedProcess:
    """``python -m svlight ARGS`` in a fresh process."""
    return subprocess.run([sys.executable, "-m", "svlight", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=timeout)


def cli_here(*args: str) -> subprocess.CompletedProcess:
    """``svlight ARGS`` through typer's runner in this process: exit status, stdout and stderr apart.

    For tests of what a command prints and returns that need no process of their own (a fresh
    interpreter costs seconds); ``run_cli`` where the process matters (locks, kills, entry point).
    """
    from typer.testing import CliRunner

    from svlight.cli import app

    res = CliRunner().invoke(app, [str(a) for a in args])
    if res.exception is not None and not isinstance(res.exception, SystemExit):
        raise res.exception  # a crash, not an exit status: show its traceback
    return subprocess.CompletedProcess(list(args), res.exit_code, res.stdout, res.stderr)


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def session_processes(sid: int) -> list[psutil.Process]:
    """Live (non-zombie) processes of a session started with ``start_new_session=True``."""
    out = []
    for p in psutil.process_iter(["status"]):
        try:
            if os.getsid(p.pid) == sid and p.info["status"] != psutil.STATUS_ZOMBIE:
                out.append(p)
        except (ProcessLookupError, PermissionError, psutil.Error):
            continue
    return out


def kill_session(proc: subprocess.Popen, grace_s: float = 5.0) -> None:
    """SIGTERM then SIGKILL every process of ``proc``'s session, and reap ``proc``."""
    for sig in (signal.SIGTERM, signal.SIGKILL):
        for p in session_processes(proc.pid):
            try:
                p.send_signal(sig)
            except psutil.Error:
                pass
        deadline = time.monotonic() + grace_s
        while session_processes(proc.pid) and time.monotonic() < deadline:
            time.sleep(0.05)
        if not session_processes(proc.pid):
            break
    try:
        proc.wait(timeout=grace_s)
    except subprocess.TimeoutExpired:  # pragma: no cover - SIGKILL was sent
        pass


# -- real scene sources (written in parallel; skip until they land) --------------------
def require_scene_sources() -> Any:
    return pytest.importorskip("svlight.scenes.sources", reason="svlight.scenes.sources not written yet")


def procedural_toml(n_houses: int, *, seed: int = 0, extra: str = "") -> str:
    """A small procedural config for the real stages; build it ``--until ingest`` (nothing renders)."""
    return (f'[scenes]\nsource = "procedural"\nn_houses = {n_houses}\nseed = {seed}\n'
            f'[scenes.procedural]\nmax_rooms = 2\n{extra}')
