"""Opening clusters: unknown kinds and negative worker counts are refused; the embedded cluster's
dashboard never competes for port 8787."""

from __future__ import annotations

import socket
import warnings

import pytest

from svlight.pipeline.cluster import ClusterChoice, ClusterError, jobqueue_cluster, open_executor, resolve_choice
from svlight.pipeline.config_schema import ClusterConfig


def test_unknown_kind_and_negative_workers_are_refused() -> None:
    with pytest.raises(ClusterError, match="unknown cluster kind 'bogus' .*slurm"):
        resolve_choice(ClusterConfig(), kind="bogus")
    with pytest.raises(ClusterError, match="workers = -3"):
        resolve_choice(ClusterConfig(), workers=-3)
    with pytest.raises(ClusterError, match="unknown job-queue cluster kind 'local'"):
        jobqueue_cluster(ClusterConfig(), "local")
    assert isinstance(ClusterError("x"), ValueError)  # the CLI reports ValueErrors as one line


def test_embedded_cluster_leaves_port_8787_alone() -> None:
    holder = socket.socket()
    try:
        holder.bind(("127.0.0.1", 8787))
        holder.listen()
    except OSError:
        pass  # already taken by something else: the condition under test holds anyway
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            with open_executor(ClusterConfig(), ClusterChoice(kind="threads", workers=1)) as (executor, _):
                info = executor.client.scheduler_info()
        messages = [str(w.message) for w in caught]
        assert not any("8787" in m or "already in use" in m for m in messages), messages
        dashboard = info.get("services", {}).get("dashboard")
        assert dashboard != 8787
    finally:
        holder.close()
