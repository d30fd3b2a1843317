"""Kill-and-resume: a CLI build SIGKILLed (whole process group) at points of its progress, then resumed,
ends clean with the same digest as an uninterrupted build, and leaves no process behind.

The kills are placed on progress, not on the clock: the first when the first Zarr group of a
chosen stage appears (a unit killed between writing its arrays and committing its row), the
others when the root holds N committed units, with N drawn from the reference build's unit count.
Every trigger fires while the build still has a unit to commit, so every kill lands however fast
or slow the machine is. The uninterrupted reference is built in this process (sync executor): the
resumed multi-process build must match it, so the check spans executors and processes too.
"""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Callable

from pipeline_helpers import procedural_toml, quiet_console, require_scene_sources, session_processes
from svlight.pipeline.config import load_config
from svlight.pipeline.runner import BuildOptions, run_build
from svlight.storage.manifest_io import done_keys, stage_names_on_disk
from svlight.storage.store import Store
from svlight.pipeline.verify import verify

N_HOUSES = 4  # 4 ingest units: a mid-unit kill and two after N committed units
KILLS = 3
POLL_S = 0.01
PROGRESS_TIMEOUT_S = 600.0  # a build that makes no progress for this long is stuck, not slow


def _build_args(cfg: Path, root: Path, until: str | None = "ingest") -> list[str]:
    args = [sys.executable, "-m", "svlight", "build", str(cfg), "--out", str(root), "--workers", "1"]
    return args + (["--until", until] if until else [])


def _wait_gone(sid: int, timeout_s: float = 15.0) -> list:
    deadline = time.monotonic() + timeout_s
    while (left := session_processes(sid)) and time.monotonic() < deadline:
        time.sleep(0.05)
    return left


def committed_units(root: Path) -> int:
    """Units with a committed manifest row under ``root``, all stages (part files and compacted keys)."""
    store = Store(str(root))
    return sum(len(done_keys(store, s)) for s in stage_names_on_disk(store)) if root.exists() else 0


def first_group_of(stage: str) -> Callable[[Path], bool]:
    """Trigger: the stage's first unit has written (part of) its Zarr group, before its row."""
    return lambda root: any((root / "arrays" / stage).glob("*/*.zarr"))


def at_least(n: int) -> Callable[[Path], bool]:
    return lambda root: committed_units(root) >= n


def _kill_when(cmd: list[str], root: Path, trigger: Callable[[Path], bool], what: str) -> None:
    """Start the build, SIGKILL its process group as soon as ``trigger(root)`` holds."""
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    deadline = time.monotonic() + PROGRESS_TIMEOUT_S
    try:
        while not trigger(root):
            if proc.poll() is not None:  # the trigger is chosen so that this cannot happen: say why it did
                raise AssertionError(f"the build ended (exit {proc.returncode}) before {what}: "
                                     f"{proc.stderr.read()[-2000:]}")
            assert time.monotonic() < deadline, f"no progress to {what} in {PROGRESS_TIMEOUT_S:.0f} s"
            time.sleep(POLL_S)
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:  # an assertion above: leave nothing running
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=30)
        proc.stderr.close()
    assert proc.returncode == -signal.SIGKILL, f"killed at {what}, but it exited {proc.returncode}"
    assert _wait_gone(proc.pid) == [], "a process of the killed build survived"


def _kill_and_resume(tmp_path: Path, cfg_text: str, until: str | None, kills: int, seed: int,
                     first_stage: str) -> None:
    cfg = tmp_path / "cfg.toml"
    cfg.write_text(cfg_text)
    ref = run_build(load_config(cfg), str(tmp_path / "ref"), BuildOptions(cluster="sync", until=until),
                    console=quiet_console())
    assert ref.exit_code == 0, [s.failures for s in ref.stages]
    total = committed_units(tmp_path / "ref")
    assert total >= kills + 1, f"the reference build has {total} units: too few to kill {kills} times"

    root = tmp_path / "root"
    cmd = _build_args(cfg, root, until)
    # A kill mid-unit first, on the fresh root; then kills after N committed units, N < total (a unit
    # is always left to commit, so the build is still running when the count is reached).
    _kill_when(cmd, root, first_group_of(first_stage), f"the first {first_stage} group")
    rng = random.Random(seed)
    for n in sorted(rng.sample(range(1, total), kills - 1)):
        n = max(n, committed_units(root) + 1)  # the kills before may have overshot (units in flight)
        if n >= total:
            break
        _kill_when(cmd, root, at_least(n), f"{n} of {total} committed units")

    final = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True)
    _, err = final.communicate(timeout=900)
    assert final.returncode == 0, err
    assert _wait_gone(final.pid) == [], "a worker outlived the finished build"
    reference, resumed = verify(Store(str(tmp_path / "ref"))), verify(Store(str(root)))
    assert reference.clean and resumed.clean, resumed.problems
    assert resumed.digest == reference.digest


def test_kill_and_resume(tmp_path: Path) -> None:
    require_scene_sources()
    _kill_and_resume(tmp_path, procedural_toml(N_HOUSES), "ingest", KILLS, 20190615, first_stage="ingest")


def test_kill_and_resume_through_rendering(tmp_path: Path) -> None:
    """Every stage, renders included: killed units re-render to bit-identical arrays."""
    require_scene_sources()
    # Smoke sizes, two box-room houses: a third of the homes style's build time, and the same stages,
    # renders and unit commits to kill between. Adaptive probes of two rounds (not the preset's 8-16,
    # one render launch each): a killed probe unit still re-renders its rounds to the same arrays.
    tiny = ('preset = "smoke"\n' + procedural_toml(2, extra='style = "boxes"\n')
            + '[probes]\nmin_rounds = 2\nmax_spp = 8\n')
    _kill_and_resume(tmp_path, tiny, None, 3, 20191106, first_stage="render_camera")
