"""Render-farm job scripts (dask-jobqueue SLURM / PBS) from the [cluster] section; no jobs are started."""

from __future__ import annotations

import sys

import pytest

from svlight.pipeline.cluster import jobqueue_cluster, resolve_choice
from svlight.pipeline.config import preset_config

pytest.importorskip("dask_jobqueue")


def _script(cluster_section: dict, kind: str) -> str:
    cfg = preset_config("paper", {"cluster": {"kind": kind, **cluster_section}})
    cluster = jobqueue_cluster(cfg.cluster, kind)
    try:
        return cluster.job_script()
    finally:
        cluster.close()


FARM = {"cores": 4, "memory": "8GB", "walltime": "01:30:00", "queue": "render", "account": "proj42"}


def _directives(script: str, prefix: str) -> list[str]:
    return [line[len(prefix):].strip() for line in script.splitlines() if line.startswith(prefix)]


def _worker_line(script: str) -> str:
    [line] = [ln for ln in script.splitlines() if "distributed.cli.dask_worker" in ln]
    return line


def test_slurm_job_script() -> None:
    script = _script({**FARM, "job_extra": ["--gres=gpu:1", "--constraint=avx2"]}, "slurm")
    d = _directives(script, "#SBATCH")
    for want in ("--cpus-per-task=4", "--mem=8G", "-t 01:30:00", "-p render", "-A proj42", "--gres=gpu:1",
                 "--constraint=avx2"):
        assert want in d, (want, d)
    worker = _worker_line(script)
    assert worker.startswith(sys.executable) and "--nthreads 1" in worker
    assert "--nworkers 4" in worker  # [cluster] workers = 0: one single-thread process per core


def test_pbs_job_script() -> None:
    script = _script({**FARM, "job_extra": ["-l place=scatter", "-m n"]}, "pbs")
    d = _directives(script, "#PBS")
    assert "-q render" in d and "-A proj42" in d and "-l walltime=01:30:00" in d
    assert "-l place=scatter" in d and "-m n" in d
    [select] = [x for x in d if x.startswith("-l select=")]
    assert "ncpus=4" in select and "mem=" in select
    assert "--nthreads 1" in _worker_line(script)


def test_workers_per_job_and_python() -> None:
    script = _script({**FARM, "workers": 2, "python": "/opt/farm/bin/python"}, "slurm")
    worker = _worker_line(script)
    assert worker.startswith("/opt/farm/bin/python") and "--nworkers 2" in worker and "--nthreads 1" in worker


def test_no_queue_or_account_when_unset() -> None:
    d = _directives(_script({"cores": 2}, "slurm"), "#SBATCH")
    assert not any(x.startswith(("-p ", "-A ")) for x in d)


@pytest.mark.parametrize("kwargs,memory_root,expected", [
    ({}, False, ("slurm", 3)),
    ({"workers": 0}, False, ("sync", 8)),  # --workers 0: run in this process
    ({"scheduler": "tcp://farm:8786"}, False, ("scheduler", 3)),
    ({"kind": "local"}, True, ("threads", 3)),  # a memory:// root exists only in this process
    ({}, True, ("threads", 3)),
])
def test_resolve_choice(kwargs: dict, memory_root: bool, expected: tuple, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr("svlight.pipeline.cluster.machine_cores", lambda: 8)
    cfg = preset_config("paper", {"cluster": {"kind": "slurm", "workers": 3}}).cluster
    choice = resolve_choice(cfg, in_memory_root=memory_root, **kwargs)
    assert (choice.kind, choice.workers) == expected


class _NoJobs:
    """Stands in for a jobqueue cluster and its client: nothing is submitted or started."""

    def __init__(self, *args, **kwargs) -> None:
        self.scaled: dict = {}

    def scale(self, **kwargs) -> None:
        self.scaled = kwargs

    def __enter__(self) -> "_NoJobs":
        return self

    def __exit__(self, *exc) -> None:
        pass


@pytest.mark.parametrize("workers,threads", [(0, 1), (2, 2), (4, 1)])
def test_farm_units_get_their_share_of_the_job_cores(workers: int, threads: int,
                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    from svlight.pipeline.cluster import ClusterChoice, open_executor

    fake = _NoJobs()
    monkeypatch.setattr("svlight.pipeline.cluster.jobqueue_cluster", lambda cfg, kind: fake)
    monkeypatch.setattr("distributed.Client", _NoJobs)
    cfg = preset_config("paper", {"cluster": {"kind": "slurm", "cores": 4, "workers": workers, "jobs": 2}}).cluster
    with open_executor(cfg, ClusterChoice("slurm", workers)) as (executor, unit_threads):
        assert fake.scaled == {"jobs": 2}
        assert unit_threads == threads  # Dr.Jit threads per unit: the job's cores over its processes
        assert executor.workers == 2 * (workers or 4)
