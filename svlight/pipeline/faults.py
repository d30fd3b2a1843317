"""Telling an environment fault (the machine, the cluster) from a unit's own error.

A unit's error (its input, its numbers) is recorded as a ``failed`` row. An environment fault
is not the unit's: recording it would make a re-run after the fix exit 1 with another digest,
so it records nothing, stops the build and becomes one :class:`EnvironmentFault` line.
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import errno
import os
import posixpath

from svlight.pipeline.errors import EnvironmentFault

# errno -> (what happened, what to do)
ENVIRONMENT_ERRNOS: dict[int, tuple[str, str]] = {
    errno.ENOSPC: ("no space left on device", "free space and re-run"),
    errno.EDQUOT: ("disk quota exceeded", "free space or raise the quota and re-run"),
    errno.EACCES: ("permission denied", "fix the permissions and re-run"),
    errno.EPERM: ("operation not permitted", "fix the permissions and re-run"),
    errno.EIO: ("I/O error", "check the disk and re-run"),
    errno.EROFS: ("read-only file system", "make it writable and re-run"),
    errno.ESTALE: ("stale file handle (network file system)", "check the mount and re-run"),
    errno.EMFILE: ("too many open files", "raise the open-file limit (ulimit -n) and re-run"),
    errno.ENFILE: ("too many open files in the system", "raise the open-file limit and re-run"),
}


def _chain(exc: BaseException) -> list[BaseException]:
    """The exception and what caused it (``raise ... from`` and implicit context), without loops."""
    out: list[BaseException] = []
    cur: BaseException | None = exc
    while cur is not None and cur not in out and len(out) < 16:
        out.append(cur)
        cur = cur.__cause__ or cur.__context__
    return out


def _is_lost_cluster(exc: BaseException) -> bool:
    try:
        from distributed.comm.core import CommClosedError
    except ImportError:  # pragma: no cover - distributed is a dependency
        CommClosedError = ()  # type: ignore[assignment]
    return isinstance(exc, (asyncio.CancelledError, concurrent.futures.CancelledError, CommClosedError))


def _where(filename: str | None, root: str) -> str:
    """``under ROOT/<top folder>`` for paths inside a local root, else ``at PATH``."""
    if not filename:
        return f"under {root}"
    path = os.fspath(filename)
    if "://" not in root:
        base = os.path.abspath(root)
        absolute = os.path.abspath(path) if not os.path.isabs(path) else path
        if absolute == base or absolute.startswith(base + os.sep):
            rel = os.path.relpath(absolute, base)
            top = rel.split(os.sep)[0]
            return f"under {posixpath.join(root, top)}" if top not in (".", "") else f"under {root}"
    return f"at {path}"


def environment_fault(exc: BaseException, root: str) -> EnvironmentFault | None:
    """The :class:`EnvironmentFault` ``exc`` stands for, or None when it is the unit's own error."""
    for e in _chain(exc):
        if isinstance(e, EnvironmentFault):
            return e
        if isinstance(e, OSError) and e.errno in ENVIRONMENT_ERRNOS:
            cause, advice = ENVIRONMENT_ERRNOS[e.errno]
            return EnvironmentFault(f"{cause} {_where(e.filename, root)}: {advice}")
        if _is_lost_cluster(e):
            return EnvironmentFault(f"lost the dask cluster ({type(e).__name__}: {' '.join(str(e).split())}"
                                    f"): restart the scheduler and workers and re-run")
    return None
