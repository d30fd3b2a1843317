"""Kill-and-resume: a CLI build SIGKILLed (whole process group) at random points, then resumed,
ends clean with the same digest as an uninterrupted build, and leaves no process behind."""

from __future__ import annotations

import os
import random
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

from pipeline_helpers import procedural_toml, require_scene_sources, run_cli, session_processes
from svlight.storage.store import Store
from svlight.pipeline.verify import verify

N_HOUSES = 8
KILLS = 3


def _build_args(cfg: Path, root: Path, until: str | None = "ingest") -> list[str]:
    args = [sys.executable, "-m", "svlight", "build", str(cfg), "--out", str(root), "--workers", "1"]
    return args + (["--until", until] if until else [])


def _digest(root: Path) -> str:
    res = run_cli("verify", str(root))
    assert res.returncode == 0, res.stdout + res.stderr
    return re.search(r"^digest ([0-9a-f]{64})$", res.stdout, re.M).group(1)


def _wait_gone(sid: int, timeout_s: float = 15.0) -> list:
    deadline = time.monotonic() + timeout_s
    while (left := session_processes(sid)) and time.monotonic() < deadline:
        time.sleep(0.05)
    return left


def _kill_and_resume(tmp_path: Path, cfg_text: str, until: str | None, kills: int, seed: int) -> None:
    cfg = tmp_path / "cfg.toml"
    cfg.write_text(cfg_text)

    t0 = time.monotonic()
    ref = subprocess.run(_build_args(cfg, tmp_path / "ref", until), capture_output=True, text=True, timeout=600)
    uninterrupted_s = time.monotonic() - t0
    assert ref.returncode == 0, ref.stderr

    root = tmp_path / "root"
    rng = random.Random(seed)
    killed = 0
    for when in sorted(rng.uniform(0.5, uninterrupted_s) for _ in range(kills)):
        proc = subprocess.Popen(_build_args(cfg, root, until), stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL, start_new_session=True)
        try:
            proc.wait(timeout=when)  # finished before its kill time: nothing to kill
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=30)
            killed += 1
        assert _wait_gone(proc.pid) == [], "a process of the killed build survived"
    assert killed >= 1

    final = subprocess.Popen(_build_args(cfg, root, until), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True, start_new_session=True)
    _, err = final.communicate(timeout=600)
    assert final.returncode == 0, err
    assert _wait_gone(final.pid) == [], "a worker outlived the finished build"
    reference = verify(Store(str(tmp_path / "ref")))
    assert reference.clean and _digest(root) == reference.digest


def test_kill_and_resume(tmp_path: Path) -> None:
    require_scene_sources()
    _kill_and_resume(tmp_path, procedural_toml(N_HOUSES), "ingest", KILLS, 20190615)


def test_kill_and_resume_through_rendering(tmp_path: Path) -> None:
    """Every stage, renders included: killed units re-render to bit-identical arrays."""
    require_scene_sources()
    tiny = 'preset = "smoke"\n' + procedural_toml(3)  # smoke sizes, procedural houses
    _kill_and_resume(tmp_path, tiny, None, 3, 20191106)
