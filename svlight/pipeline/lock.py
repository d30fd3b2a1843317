"""One build per root at a time: a lock file naming its holder; a dead holder's lock is taken over."""

from __future__ import annotations

import json
import os
import socket

from svlight.pipeline.errors import LockError
from svlight.pipeline.store import LOCK_FILE, Store


class BuildLock:
    """A lock file naming its holder (host, pid), created exclusively on local roots.

    A lock whose holder is a dead process on this host is taken over. A lock from another
    host cannot be checked and is taken over too (a crashed farm head node must be able to
    resume), so do not start two builds of one root on different hosts.
    """

    def __init__(self, store: Store):
        self.store = store
        self.me = {"host": socket.gethostname(), "pid": os.getpid()}

    def _holder(self) -> dict:
        try:
            return json.loads(self.store.read_bytes(LOCK_FILE))
        except (ValueError, OSError):
            return {}

    def _create_exclusive(self) -> bool:
        path = self.store.path(LOCK_FILE)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        try:
            fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            return False
        with os.fdopen(fd, "w") as fh:
            json.dump(self.me, fh)
        return True

    def __enter__(self) -> "BuildLock":
        if not self.store.is_local:  # object stores have no exclusive create: best effort
            self._check(self._holder())
            self.store.put_atomic(LOCK_FILE, json.dumps(self.me).encode())
            return self
        for _ in range(3):
            if self._create_exclusive():
                return self
            self._check(self._holder())
            self.store.rm(LOCK_FILE)  # the holder is gone: take the lock over
        raise LockError(f"{self.store.url}: could not take the build lock {LOCK_FILE}")

    def _check(self, holder: dict) -> None:
        if holder.get("host") == self.me["host"] and holder.get("pid") != self.me["pid"] \
                and _pid_alive(int(holder.get("pid", -1))):
            raise LockError(f"{self.store.url}: another build (pid {holder['pid']}) is running on this root")

    def __exit__(self, *exc: object) -> None:
        if self._holder().get("pid") == self.me["pid"]:
            self.store.rm(LOCK_FILE)


def _pid_alive(pid: int) -> bool:
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True
