"""One build per root at a time: a lock file naming its holder; a dead holder's lock is taken over."""

from __future__ import annotations

import json
import os
import socket

from svlight.pipeline.errors import LockError
from svlight.pipeline.store import LOCK_FILE, Store


class BuildLock:
    """One build per root at a time: a lock file naming the holder; stale locks are taken over."""

    def __init__(self, store: Store):
        self.store = store

    def __enter__(self) -> "BuildLock":
        me = {"host": socket.gethostname(), "pid": os.getpid()}
        if self.store.exists(LOCK_FILE):
            try:
                holder = json.loads(self.store.read_bytes(LOCK_FILE))
            except (ValueError, OSError):
                holder = {}
            if holder.get("host") == me["host"] and _pid_alive(int(holder.get("pid", -1))) \
                    and holder.get("pid") != me["pid"]:
                raise LockError(f"{self.store.url}: another build (pid {holder['pid']}) is running on this root")
        self.store.put_atomic(LOCK_FILE, json.dumps(me).encode())
        return self

    def __exit__(self, *exc: object) -> None:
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
