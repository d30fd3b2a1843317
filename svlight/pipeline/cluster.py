"""Opening the dask cluster a build runs on: embedded LocalCluster, an existing scheduler,
or render-farm workers through dask-jobqueue (SLURM / PBS)."""

from __future__ import annotations

import contextlib
import logging
import os
import sys
from dataclasses import dataclass
from typing import Any, Iterator

from svlight.pipeline.config_schema import ClusterConfig
from svlight.pipeline.executors import DaskExecutor, Executor, SyncExecutor


KINDS = ("local", "threads", "sync", "scheduler", "slurm", "pbs")
JOBQUEUE_KINDS = ("slurm", "pbs")
# The embedded scheduler's dashboard: any free port on this machine, so a second build (or any
# other dask) already holding 8787 causes no "port in use" warning, and nothing listens outside.
LOCAL_DASHBOARD = "127.0.0.1:0"


class ClusterError(ValueError):
    """A cluster that cannot be opened as asked (unknown kind, negative worker count)."""


@dataclass(frozen=True)
class ClusterChoice:
    kind: str  # local | threads | sync | scheduler | slurm | pbs
    workers: int
    scheduler: str = ""


def machine_cores() -> int:
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover
        return max(1, os.cpu_count() or 1)


def resolve_choice(cfg: ClusterConfig, *, workers: int | None = None, scheduler: str | None = None,
                   kind: str | None = None, in_memory_root: bool = False) -> ClusterChoice:
    """Command-line options win over the [cluster] section; in-memory roots stay in-process."""
    k = kind or cfg.kind
    if k not in KINDS:
        raise ClusterError(f"unknown cluster kind {k!r} (choose one of {', '.join(KINDS)})")
    if workers is not None and workers < 0:
        raise ClusterError(f"workers = {workers}: must be 0 (run in this process) or more")
    addr = scheduler if scheduler is not None else cfg.scheduler
    if addr:
        k = "scheduler"
    n = workers if workers is not None else cfg.workers
    if n == 0 and workers is not None:
        k = "sync"
    if in_memory_root and k in ("local", "scheduler", "slurm", "pbs"):
        k = "threads"  # a memory:// root exists only in this process
    if n <= 0:
        n = machine_cores()
    return ClusterChoice(kind=k, workers=n, scheduler=addr)


def jobqueue_cluster(cfg: ClusterConfig, kind: str) -> Any:
    """A dask-jobqueue cluster object for SLURM or PBS (jobs are started by ``scale``)."""
    if kind not in JOBQUEUE_KINDS:
        raise ClusterError(f"unknown job-queue cluster kind {kind!r} (choose one of {', '.join(JOBQUEUE_KINDS)})")
    import dask_jobqueue

    cls = {"slurm": dask_jobqueue.SLURMCluster, "pbs": dask_jobqueue.PBSCluster}[kind]
    kwargs: dict[str, Any] = dict(
        cores=cfg.cores,
        processes=cfg.cores if cfg.workers == 0 else cfg.workers,
        memory=cfg.memory,
        walltime=cfg.walltime,
        python=cfg.python or sys.executable,
        job_extra_directives=list(cfg.job_extra),
        worker_extra_args=["--nthreads", "1"],
        # Its scheduler runs here, beside other dask processes: any free port, no 8787 warning.
        scheduler_options={"dashboard_address": ":0"},
    )
    if cfg.queue:
        kwargs["queue"] = cfg.queue
    if cfg.account:
        kwargs["account"] = cfg.account
    return cls(**kwargs)


@contextlib.contextmanager
def open_executor(cfg: ClusterConfig, choice: ClusterChoice) -> Iterator[tuple[Executor, int]]:
    """Yield an executor and the Dr.Jit thread count to give each unit (0 = the worker decides)."""
    if choice.kind == "sync":
        yield SyncExecutor(), machine_cores()
        return
    import dask
    from distributed import Client, LocalCluster

    # A unit whose worker dies is re-run this many times before it is recorded as failed.
    # A worker holds just the unit it runs (saturation 1.0): when it dies, no queued bystander
    # is blamed and spends one of its retries.
    with dask.config.set({"distributed.scheduler.allowed-failures": cfg.retries,
                          "distributed.scheduler.worker-saturation": 1.0,
                          "distributed.worker.daemon": False}):
        if choice.kind in ("local", "threads"):
            processes = choice.kind == "local"
            cluster = LocalCluster(n_workers=choice.workers, threads_per_worker=1, processes=processes,
                                   dashboard_address=LOCAL_DASHBOARD, silence_logs=logging.ERROR)
            threads = max(1, machine_cores() // choice.workers)
            with cluster, Client(cluster) as client:
                yield DaskExecutor(client, choice.workers, cfg.max_in_flight), threads
        elif choice.kind == "scheduler":
            with Client(choice.scheduler, timeout="30s") as client:
                n = len(client.scheduler_info(n_workers=-1).get("workers", {})) or choice.workers
                yield DaskExecutor(client, n, cfg.max_in_flight), 0
        else:
            cluster = jobqueue_cluster(cfg, choice.kind)
            cluster.scale(jobs=cfg.jobs)
            per_job = max(1, cfg.workers or cfg.cores)  # worker processes per job, as in jobqueue_cluster
            with cluster, Client(cluster) as client:
                # Each worker process owns cores / processes of its job, not the whole node.
                yield DaskExecutor(client, cfg.jobs * per_job, cfg.max_in_flight), max(1, cfg.cores // per_job)
