"""Environment faults are not bad input: a full disk, a refused permission, a lost scheduler and
workers record nothing, stop the build with one ``error:`` line (exit 3), and a plain re-run
resumes to the digest of an uninterrupted build. gc is refused while a build holds the root."""

from __future__ import annotations

import errno
import os
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

import pyarrow.compute as pc
import pytest

from pipeline_helpers import (build, free_port, kill_session, numbers_config, procedural_toml, quiet_console,
                              require_scene_sources, run_cli, session_processes)
from svlight.pipeline.config import load_config
from svlight.pipeline.runner import BuildOptions, run_build
from svlight.storage.manifest_io import read_stage, stage_names_on_disk
from svlight.pipeline.errors import EXIT_ENVIRONMENT, EnvironmentFault, LockError
from svlight.pipeline.gc import gc
from svlight.storage.lock import BuildLock
from svlight.storage.store import LOCK_FILE, Store
from svlight.pipeline.verify import verify

pytestmark = pytest.mark.filterwarnings("ignore:fs .* was not created with `asynchronous=True`")


def _failed_rows(root: Path) -> int:
    store = Store(str(root))
    n = 0
    for stage in stage_names_on_disk(store):
        table = read_stage(store, stage, ["status"])
        if table is not None:
            n += pc.sum(pc.equal(table["status"], "failed")).as_py() or 0
    return n


def _error_lines(stderr: str) -> list[str]:
    return [line for line in stderr.splitlines() if line.startswith("error:")]


@pytest.mark.parametrize("code,cause", [(errno.ENOSPC, "no space left on device"),
                                        (errno.EACCES, "permission denied"), (errno.EIO, "I/O error")])
def test_an_environment_error_inside_a_unit_records_nothing(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                                            code: int, cause: str) -> None:
    real = Store.write_arrays
    root = tmp_path / "root"

    def refusing(self, rel, arrays, *a, **k):
        if rel.endswith(".zarr") and "squares" in rel and len(list((root / "arrays").rglob("*.zarr"))) >= 2:
            raise OSError(code, os.strerror(code), str(root / rel / "square" / "c"))
        return real(self, rel, arrays, *a, **k)

    monkeypatch.setattr(Store, "write_arrays", refusing)
    with pytest.raises(EnvironmentFault, match=rf"^{cause} under {root}/arrays: "):
        build(numbers_config(5), root)
    assert _failed_rows(root) == 0
    monkeypatch.setattr(Store, "write_arrays", real)
    assert build(numbers_config(5), root).exit_code == 0
    assert verify(Store(str(root))).digest == verify(Store(str(_reference(tmp_path)))).digest


def _reference(tmp_path: Path) -> Path:
    ref = tmp_path / "reference"
    if not ref.exists():
        assert build(numbers_config(5), ref).exit_code == 0
    return ref


@pytest.fixture
def small_disk(tmp_path: Path):
    """A 2 MiB tmpfs (root only: mounting needs CAP_SYS_ADMIN)."""
    if os.geteuid() != 0:
        pytest.skip("mounting a small tmpfs needs root")
    mnt = tmp_path / "small"
    mnt.mkdir()
    res = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=2m", "tmpfs", str(mnt)], capture_output=True, text=True)
    if res.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {res.stderr.strip()}")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", "-l", str(mnt)], check=False)


def test_disk_full_stops_with_one_error_line_and_resumes(tmp_path: Path, small_disk: Path) -> None:
    require_scene_sources()
    cfg = tmp_path / "cfg.toml"
    cfg.write_text(procedural_toml(8))
    # The uninterrupted reference in this process (sync): only the builds that hit the full disk need the CLI.
    ref = run_build(load_config(cfg), str(tmp_path / "ref"), BuildOptions(cluster="sync", until="ingest"),
                    console=quiet_console())
    assert ref.exit_code == 0, [s.failures for s in ref.stages]

    root = small_disk / "root"
    filler = small_disk / "filler"
    free = shutil.disk_usage(small_disk).free
    filler.write_bytes(b"\0" * (free - 400 * 1024))  # room for a few houses, not eight
    full = run_cli("build", str(cfg), "--out", str(root), "--until", "ingest", "--workers", "1")
    assert full.returncode == EXIT_ENVIRONMENT, full.stdout + full.stderr
    [line] = _error_lines(full.stderr)
    assert "no space left on device under" in line and str(root) in line and "free space and re-run" in line
    assert "Traceback" not in full.stderr and "--retry-failed" not in full.stderr
    assert _failed_rows(root) == 0

    filler.unlink()
    again = run_cli("build", str(cfg), "--out", str(root), "--until", "ingest", "--workers", "1")
    assert again.returncode == 0, again.stderr
    a, b = verify(Store(str(root))), verify(Store(str(tmp_path / "ref")))
    assert a.clean, a.problems
    assert a.digest == b.digest


def _start_cluster(logs: Path, n_workers: int = 2) -> tuple[str, list[subprocess.Popen]]:
    from test_pipeline_distributed import _wait_for_workers

    address = f"tcp://127.0.0.1:{free_port()}"
    commands = [[sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
                 "--port", address.rsplit(":", 1)[1], "--no-dashboard"]]
    commands += [[sys.executable, "-m", "distributed.cli.dask_worker", address, "--nthreads", "1",
                  "--no-dashboard", "--name", f"w{i}"] for i in range(n_workers)]
    procs = []
    logs.mkdir(parents=True, exist_ok=True)
    for i, cmd in enumerate(commands):
        with open(logs / f"proc{i}.log", "w") as log:
            procs.append(subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, start_new_session=True))
    _wait_for_workers(address, n_workers)
    return address, procs


def _stop_cluster(procs: list[subprocess.Popen]) -> None:
    for proc in reversed(procs):
        kill_session(proc, grace_s=2.0)


SLEEPY = numbers_config(20, scenes={"paths": ["sleep:0.2"]})  # 20 units of 0.2 s: time to kill mid-stage


@pytest.fixture(scope="module")
def sleepy_reference(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The uninterrupted sync build of ``SLEEPY`` both kill cases compare with (only read)."""
    root = tmp_path_factory.mktemp("sleepy") / "ref"
    assert build(SLEEPY, root).exit_code == 0
    return root


@pytest.mark.parametrize("killed", ["scheduler and workers", "workers"])
def test_scheduler_and_workers_killed_mid_build(tmp_path: Path, killed: str, sleepy_reference: Path) -> None:
    cfg = SLEEPY
    root = tmp_path / "root"
    address, procs = _start_cluster(tmp_path / "logs1")
    try:
        def kill_when_started() -> None:
            # On progress, not on the clock: once two units are committed (18 x 0.2 s of work are left).
            deadline = time.monotonic() + 300
            parts = root / "manifests" / "numbers"
            while len(list(parts.glob("part-*.parquet"))) < 2 and time.monotonic() < deadline:
                time.sleep(0.01)
            for proc in procs if killed != "workers" else procs[1:]:  # SIGKILL: no goodbye
                os.killpg(proc.pid, 9)

        killer = threading.Thread(target=kill_when_started)
        killer.start()
        t0 = time.monotonic()
        with pytest.raises(EnvironmentFault, match="lost the dask cluster"):
            build(cfg, root, cluster=None, scheduler=address)
        stopped_s = time.monotonic() - t0
        killer.join()
        print(f"build stopped {stopped_s:.1f} s after it began")
    finally:
        _stop_cluster(procs)
    assert stopped_s < 40, stopped_s
    assert _failed_rows(root) == 0
    done = read_stage(Store(str(root)), "numbers")
    assert done is not None and 0 < done.num_rows < 20  # it stopped mid-stage

    address, procs = _start_cluster(tmp_path / "logs2")
    try:
        again = build(cfg, root, cluster=None, scheduler=address)
    finally:
        _stop_cluster(procs)
    assert again.exit_code == 0
    a, b = verify(Store(str(root))), verify(Store(str(sleepy_reference)))
    assert a.clean, a.problems
    assert a.digest == b.digest


def test_gc_is_refused_while_a_build_runs(tmp_path: Path) -> None:
    require_scene_sources()
    cfg = tmp_path / "cfg.toml"
    cfg.write_text(procedural_toml(6))
    root = tmp_path / "root"
    proc = subprocess.Popen([sys.executable, "-m", "svlight", "build", str(cfg), "--out", str(root),
                             "--until", "ingest", "--workers", "0"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    refused = 0
    try:
        deadline = time.monotonic() + 60
        while proc.poll() is None and time.monotonic() < deadline:
            if (root / LOCK_FILE).exists():
                try:
                    gc(Store(str(root)))
                except LockError as exc:
                    assert "another build" in str(exc)
                    refused += 1
            time.sleep(0.02)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert refused > 0, "the build finished before gc could try"
    assert proc.returncode == 0, err
    report = verify(Store(str(root)))
    assert report.clean, report.problems


def test_cli_gc_and_compact_refuse_a_locked_root(tmp_path: Path) -> None:
    assert build(numbers_config(2), tmp_path).exit_code == 0
    with BuildLock(Store(str(tmp_path))):
        for command in ("gc", "compact"):
            res = run_cli(command, str(tmp_path))
            assert res.returncode == 2, res.stdout + res.stderr
            [line] = _error_lines(res.stderr)
            assert f"pid {os.getpid()}" in line and "Traceback" not in res.stderr
    assert run_cli("gc", str(tmp_path)).returncode == 0


def test_sigterm_stops_the_build_with_one_error_line(tmp_path: Path) -> None:
    require_scene_sources()
    cfg = tmp_path / "cfg.toml"
    cfg.write_text(procedural_toml(6))
    root = tmp_path / "root"
    proc = subprocess.Popen([sys.executable, "-m", "svlight", "build", str(cfg), "--out", str(root),
                             "--until", "ingest", "--workers", "1"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    deadline = time.monotonic() + 60
    while not (root / LOCK_FILE).exists() and time.monotonic() < deadline:
        time.sleep(0.02)
    proc.terminate()
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == EXIT_ENVIRONMENT, err
    [line] = _error_lines(err)
    assert "interrupted (SIGTERM)" in line and "Traceback" not in err
    deadline = time.monotonic() + 15
    while session_processes(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert session_processes(proc.pid) == [], "a worker outlived the stopped build"
    assert not (root / LOCK_FILE).exists()
    assert _failed_rows(root) == 0


def test_temp_and_empty_plan_files_are_not_stages(tmp_path: Path) -> None:
    from svlight.storage.manifest_query import build_status, stage_order

    assert build(numbers_config(2), tmp_path).exit_code == 0
    (tmp_path / "plans" / ".tmp-0123-total.parquet").write_bytes(b"PAR1")  # half-written
    (tmp_path / "plans" / "ghost.parquet").write_bytes(b"")  # what a full disk leaves
    (tmp_path / "plans" / "total.parquet").write_bytes(b"PAR1 truncated")  # a damaged plan of a real stage
    store = Store(str(tmp_path))
    order = stage_order(store)
    assert "ghost" not in order and not any(".tmp-" in s for s in order)
    by_stage = {s.stage: s for s in build_status(store)}
    assert by_stage["total"].planned is None  # unreadable plan: treated as not planned, no crash
    res = run_cli("status", str(tmp_path))
    assert res.returncode == 0, res.stderr
    assert "Traceback" not in res.stderr
