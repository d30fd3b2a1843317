"""The root lock: never two holders, staleness by liveness on this host, a lease across hosts."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from svlight.pipeline.errors import LockError
from svlight.storage.lock import BuildLock, process_start_time
from svlight.storage.store import LOCK_FILE, Store

N_PROCESSES = 6
ROUNDS = 60


def test_racing_processes_never_hold_it_together(tmp_path: Path) -> None:
    worker = Path(__file__).with_name("lock_race_worker.py")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    start_at = time.time() + 2.5  # after every interpreter has imported svlight
    procs = [subprocess.Popen([sys.executable, str(worker), str(tmp_path / "root"), str(tmp_path / "marker"),
                               str(ROUNDS), str(start_at)], env=env, stdout=subprocess.PIPE,
                              stderr=subprocess.PIPE, text=True) for _ in range(N_PROCESSES)]
    results = []
    for p in procs:
        out, err = p.communicate(timeout=60)
        assert p.returncode == 0, err
        results.append(tuple(int(x) for x in out.split()))
    assert [r[0] for r in results] == [ROUNDS] * N_PROCESSES, results  # everyone got its turns
    assert sum(r[1] for r in results) == 0, f"two holders at once in {results}"
    assert not (tmp_path / "root" / LOCK_FILE).exists()


def _write_holder(store: Store, **holder) -> None:
    store.put_atomic(LOCK_FILE, json.dumps(holder).encode())


def test_the_holder_record_is_complete_while_held(tmp_path: Path) -> None:
    store = Store(str(tmp_path))
    with BuildLock(store, "gc"):
        holder = json.loads(store.read_bytes(LOCK_FILE))
        assert holder["pid"] == os.getpid() and holder["purpose"] == "gc"
        assert holder["start"] == pytest.approx(process_start_time(os.getpid()))
        with pytest.raises(LockError, match=r"another gc \(pid \d+ on .*\) holds the lock"):
            BuildLock(store).__enter__()
    assert not store.exists(LOCK_FILE)


def test_a_reused_pid_is_not_a_live_holder(tmp_path: Path) -> None:
    store = Store(str(tmp_path))
    # Our own pid, but a start time that is not ours: the recorded process is gone, the pid reused.
    _write_holder(store, host=socket.gethostname(), pid=os.getpid(), start=1.0, token="old")
    said: list[str] = []
    with BuildLock(store, say=said.append):
        assert json.loads(store.read_bytes(LOCK_FILE))["token"] != "old"
    assert said and "no longer running" in said[0]


def test_another_hosts_lock_is_a_lease(tmp_path: Path) -> None:
    store = Store(str(tmp_path))
    _write_holder(store, host="farm-head-1", pid=1234, heartbeat=time.time())
    with pytest.raises(LockError, match="farm-head-1"):
        BuildLock(store, lease_s=60).__enter__()
    _write_holder(store, host="farm-head-1", pid=1234, heartbeat=time.time() - 120)
    said: list[str] = []
    with BuildLock(store, lease_s=60, say=said.append):
        pass
    assert said and "lease expired" in said[0] and "farm-head-1" in said[0]


def test_the_heartbeat_refreshes_the_lease(tmp_path: Path) -> None:
    store = Store(str(tmp_path))
    with BuildLock(store, lease_s=0.4):  # a beat every 0.1 s
        first = json.loads(store.read_bytes(LOCK_FILE))["heartbeat"]
        # Wait for the beat rather than for a fixed time, so a loaded machine cannot fail the test;
        # a heartbeat that never comes still fails it after the generous deadline.
        deadline = time.monotonic() + 30
        while json.loads(store.read_bytes(LOCK_FILE))["heartbeat"] <= first:
            assert time.monotonic() < deadline, "no heartbeat in 30 s with lease_s = 0.4"
            time.sleep(0.02)


def test_an_unreadable_lock_is_refused_with_the_fix(tmp_path: Path) -> None:
    store = Store(str(tmp_path))
    (tmp_path / LOCK_FILE).write_bytes(b"")
    with pytest.raises(LockError, match="unreadable.*delete it"):
        BuildLock(store).__enter__()


def test_object_store_roots_use_the_lease(tmp_path: Path) -> None:
    store = Store(f"memory://lock-{os.getpid()}-{time.time_ns()}")
    with BuildLock(store):
        with pytest.raises(LockError):
            BuildLock(store).__enter__()
    assert not store.exists(LOCK_FILE)
    _write_holder(store, host="farm-head-2", pid=1, heartbeat=time.time() - 10)
    with pytest.raises(LockError, match="farm-head-2"):
        BuildLock(store, lease_s=60).__enter__()
    with BuildLock(store, lease_s=5):  # expired: taken over
        assert json.loads(store.read_bytes(LOCK_FILE))["pid"] == os.getpid()
