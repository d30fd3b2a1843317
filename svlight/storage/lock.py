"""One writer per root at a time: builds, ``gc``, ``compact`` and ``verify --repair`` hold ROOT/.lock.

Local roots (and shared file systems with working ``flock``):

- The lock file is complete before it counts: the holder record (host, pid, process start time,
  a token, a heartbeat) is written to a temp file and ``link()``-ed to ``.lock``, which fails if
  the lock exists. Every change to ``.lock`` (take, take over, heartbeat, release) happens while
  holding an ``flock`` on ``.lock.guard``, a file that is never deleted, so two contenders can
  never both see a lock as stale and both take it.
- A lock held by a process on this host is stale only when that process is gone: no such pid, or
  a pid whose start time differs from the recorded one (the pid was reused).
- A lock held on another host cannot be checked; it is a lease: the holder refreshes its
  heartbeat every ``lease_s / 4`` seconds, and the lock is taken over only when the heartbeat
  is older than ``lease_s`` (a head node that crashed), with a printed message.

Object stores (no exclusive create, no flock): best effort. The same lease applies; a contender
writes its record and re-reads it after a short settle to detect a simultaneous start. Do not
start two builds of one object-store root at once.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import socket
import threading
import time
import uuid
from typing import Callable, Iterator

import psutil

from svlight.storage.errors import LockError
from svlight.storage.store import LOCK_FILE, TMP_MARK, Store

GUARD_FILE = LOCK_FILE + ".guard"
LEASE_S = 300.0  # a lock whose heartbeat is older than this may be taken over from another host
OBJECT_STORE_SETTLE_S = 1.0


def process_start_time(pid: int) -> float | None:
    """Start time of a live process (seconds since the epoch), None when there is no such process."""
    try:
        return psutil.Process(pid).create_time()
    except (psutil.NoSuchProcess, psutil.ZombieProcess):
        return None
    except psutil.AccessDenied:  # alive, but not ours to inspect
        return -1.0


def holder_alive(holder: dict) -> bool:
    """Whether a holder on this host still runs (same pid and, when recorded, same start time)."""
    try:
        pid = int(holder.get("pid", -1))
    except (TypeError, ValueError):
        return False
    if pid <= 0:
        return False
    started = process_start_time(pid)
    if started is None:
        return False
    recorded = holder.get("start")
    if recorded is None or started < 0:
        return True
    return abs(float(recorded) - started) < 1.0


def describe(holder: dict) -> str:
    since = holder.get("since")
    when = time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime(since)) if isinstance(since, (int, float)) else "?"
    what = holder.get("purpose", "build")
    return f"{what} (pid {holder.get('pid')} on {holder.get('host')}, since {when})"


class BuildLock:
    """The root's exclusive lock; ``purpose`` (build, gc, compact, repair) is shown to contenders."""

    def __init__(self, store: Store, purpose: str = "build", lease_s: float = LEASE_S,
                 say: Callable[[str], None] | None = None):
        self.store = store
        self.lease_s = lease_s
        self.say = say or (lambda msg: None)
        pid = os.getpid()
        self.me = {"host": socket.gethostname(), "pid": pid, "start": process_start_time(pid),
                   "token": uuid.uuid4().hex, "purpose": purpose, "since": time.time()}
        self._stop = threading.Event()
        self._beat: threading.Thread | None = None
        self.lost = False  # set when the heartbeat found the lock taken over (after our lease expired)

    # -- reading ---------------------------------------------------------------------
    def _holder(self) -> dict | None:
        """The current holder record; None when there is no lock; {} when it is unreadable."""
        try:
            data = self.store.read_bytes(LOCK_FILE)
        except FileNotFoundError:
            return None
        try:
            holder = json.loads(data)
        except ValueError:
            return {}
        return holder if isinstance(holder, dict) else {}

    def _stale(self, holder: dict) -> bool:
        if holder.get("host") == self.me["host"]:
            return not holder_alive(holder)
        beat = holder.get("heartbeat", holder.get("since"))
        return isinstance(beat, (int, float)) and time.time() - beat > self.lease_s

    def _refuse(self, holder: dict) -> LockError:
        path = self.store.path(LOCK_FILE)
        if not holder:
            return LockError(f"{path}: lock file unreadable; if no build, gc or repair runs on this root, "
                             f"delete it and re-run")
        return LockError(f"{self.store.url}: another {describe(holder)} holds the lock {path}; "
                         f"wait for it to finish")

    # -- local roots ---------------------------------------------------------------------
    @contextlib.contextmanager
    def _guard(self) -> Iterator[None]:
        path = self.store.path(GUARD_FILE)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX)  # held for milliseconds: blocking is fine
            yield
        finally:
            os.close(fd)  # closing releases the flock

    def _record(self) -> bytes:
        return json.dumps({**self.me, "heartbeat": time.time()}).encode()

    def _write_temp(self) -> str:
        tmp = self.store.path(f"{TMP_MARK}{uuid.uuid4().hex}-{LOCK_FILE}")
        with open(tmp, "wb") as fh:
            fh.write(self._record())
            fh.flush()
            os.fsync(fh.fileno())
        return tmp

    def _acquire_local(self) -> None:
        lock = self.store.path(LOCK_FILE)
        with self._guard():
            holder = self._holder()
            if holder is not None:
                if not holder or not self._stale(holder):
                    raise self._refuse(holder)
                self._announce_takeover(holder)
            tmp = self._write_temp()
            try:
                if holder is None:
                    os.link(tmp, lock)  # fails if a lock appeared (a contender without flock)
                else:
                    os.replace(tmp, lock)  # the stale lock, replaced in one step
            except FileExistsError:
                raise self._refuse(self._holder() or {}) from None
            finally:
                with contextlib.suppress(FileNotFoundError):
                    os.unlink(tmp)

    def _announce_takeover(self, holder: dict) -> None:
        if holder.get("host") == self.me["host"]:
            self.say(f"taking over the lock of a {describe(holder)} that is no longer running")
        else:
            self.say(f"taking over the lock of a {describe(holder)}: its heartbeat is older than "
                     f"{self.lease_s:.0f} s (lease expired)")

    def _mine(self) -> bool:
        holder = self._holder()
        return bool(holder) and holder.get("token") == self.me["token"]

    # -- object stores -------------------------------------------------------------------
    def _acquire_object_store(self) -> None:
        holder = self._holder()
        if holder is not None:
            if not holder or not self._stale(holder):
                raise self._refuse(holder)
            self._announce_takeover(holder)
        self.store.put_atomic(LOCK_FILE, self._record())
        if self.store.url.startswith("memory://"):
            return  # lives in this process only: no other process can contend
        time.sleep(OBJECT_STORE_SETTLE_S)  # a simultaneous contender's put lands by now
        if not self._mine():
            raise self._refuse(self._holder() or {})

    # -- heartbeat -------------------------------------------------------------------------
    def _heartbeat(self) -> None:
        while not self._stop.wait(self.lease_s / 4):
            try:
                if self.store.is_local:
                    with self._guard():
                        if not self._mine():
                            self.lost = True
                            return
                        os.replace(self._write_temp(), self.store.path(LOCK_FILE))
                else:
                    if not self._mine():
                        self.lost = True
                        return
                    self.store.put_atomic(LOCK_FILE, self._record())
            except OSError:  # a full or flaky disk: the build itself will meet it and stop
                continue

    # -- context -------------------------------------------------------------------------
    def __enter__(self) -> "BuildLock":
        if self.store.is_local:
            self._acquire_local()
        else:
            self._acquire_object_store()
        self._beat = threading.Thread(target=self._heartbeat, name="svlight-lock-heartbeat", daemon=True)
        self._beat.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        if self._beat is not None:
            self._beat.join()
        if self.store.is_local:
            with self._guard():
                if self._mine():
                    os.unlink(self.store.path(LOCK_FILE))
        elif self._mine():
            self.store.rm(LOCK_FILE)
