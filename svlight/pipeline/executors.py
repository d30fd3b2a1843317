"""Where units run: in this process (``sync``) or on a dask.distributed cluster.

Both keep a bounded number of units in flight, so the runner's memory stays flat however
many units a stage has. Both stop at the first environment fault (:class:`EnvironmentFault`):
units still in flight are cancelled and nothing is recorded for them.
"""

from __future__ import annotations

import time
from typing import Callable, Iterable, Iterator, Protocol

from svlight.pipeline.errors import EnvironmentFault
from svlight.pipeline.execute import UnitOutcome, UnitTask, commit_lost_unit, execute_unit
from svlight.pipeline.faults import environment_fault

OnOutcome = Callable[[UnitOutcome], None]

POLL_S = 1.0  # how often the runner looks at the cluster's health while it waits for units
RESULT_WAIT_S = 5.0  # fetching a finished unit's result: longer than this, the cluster's health is checked
LOST_GRACE_S = 5.0  # a scheduler unreachable this long (or all workers gone this long) stops the build


class Executor(Protocol):
    workers: int

    def run(self, tasks: Iterable[UnitTask], on_outcome: OnOutcome) -> None: ...


class SyncExecutor:
    """Runs units one after another in this process (debugging, in-memory roots)."""

    workers = 1

    def run(self, tasks: Iterable[UnitTask], on_outcome: OnOutcome) -> None:
        for task in tasks:
            on_outcome(execute_unit(task))


def execute_remote(task: UnitTask) -> UnitOutcome | EnvironmentFault:
    """``execute_unit`` on a dask worker: an environment fault comes back as a value.

    Raised there, the worker would log it as a failed computation with a traceback; returned,
    the runner stops the build with its one line.
    """
    try:
        return execute_unit(task)
    except EnvironmentFault as fault:
        return fault


class DaskExecutor:
    """Submits units to a dask.distributed client, at most ``max_in_flight`` at a time.

    ``KilledWorker`` (the unit's worker died ``[cluster] retries + 1`` times, each time with only
    this unit on it) is the unit's fault, e.g. it runs out of memory: it is recorded as failed.
    When no worker is left at that moment, the workers vanished (a node lost, a job ended): that
    is an environment fault, as are a lost scheduler and cancelled futures.
    """

    def __init__(self, client, workers: int, max_in_flight: int = 0, lost_grace_s: float = LOST_GRACE_S):
        self.client = client
        self.workers = max(1, workers)
        self.max_in_flight = max_in_flight or 4 * self.workers
        self.lost_grace_s = lost_grace_s

    def _live_workers(self) -> int | None:
        """Workers the scheduler knows of now; None when the scheduler cannot be asked."""
        if self.client.status != "running":
            return None
        try:
            info = self.client.scheduler_info(n_workers=1)  # totals only: cheap on a big farm
        except Exception:  # the scheduler is unreachable: judged by the caller's grace period
            return None
        return int(info.get("n_workers", len(info.get("workers", {}))))

    def _workers_come_back(self) -> bool:
        """Whether some worker is alive now or within the grace period (a nanny restarts a dead one)."""
        deadline = time.monotonic() + self.lost_grace_s
        while True:
            if self._live_workers():
                return True
            if time.monotonic() > deadline:
                return False
            time.sleep(0.1)

    def _lost(self, root: str) -> EnvironmentFault:
        where = getattr(self.client, "scheduler", None)
        addr = getattr(where, "address", "") or "the scheduler"
        return EnvironmentFault(f"lost the dask cluster at {addr} (no scheduler or no workers for "
                                f"{self.lost_grace_s:.0f} s) while building {root}: restart it and re-run")

    def run(self, tasks: Iterable[UnitTask], on_outcome: OnOutcome) -> None:
        from distributed import KilledWorker, wait

        it: Iterator[UnitTask] = iter(tasks)
        pending: dict[str, tuple[object, UnitTask]] = {}
        unhealthy_since: float | None = None
        seen_workers = False  # batch-queue workers may take long to arrive; only vanishing ones count

        def submit_next() -> bool:
            task = next(it, None)
            if task is None:
                return False
            fut = self.client.submit(execute_remote, task, key=f"{task.stage}-{task.key}", pure=False)
            pending[fut.key] = (fut, task)
            return True

        def stop(fault: EnvironmentFault, cause: BaseException | None = None) -> None:
            futs = [f for f, _ in pending.values()]
            pending.clear()
            try:
                self.client.cancel(futs)
            except Exception:  # the cluster may be gone already
                pass
            raise fault from cause

        def result_of(fut, task: UnitTask):
            # A finished unit's result stays on its worker until fetched: when that worker dies first, result()
            # waits for a recomputation no worker may be left to do. Fetch with a timeout, judging the cluster
            # between tries, so a build whose workers all vanished stops instead of hanging.
            while True:
                try:
                    return fut.result(timeout=RESULT_WAIT_S)
                except TimeoutError:
                    if not self._workers_come_back():
                        stop(self._lost(task.root))

        for _ in range(self.max_in_flight):
            if not submit_next():
                break
        while pending:
            futs = [f for f, _ in pending.values()]
            try:
                done = wait(futs, timeout=POLL_S, return_when="FIRST_COMPLETED").done
            except TimeoutError:
                done = set()
            except Exception as exc:  # the client itself broke
                root = next(iter(pending.values()))[1].root
                stop(environment_fault(exc, root) or self._lost(root), exc)
            if not done:
                live = self._live_workers()
                seen_workers = seen_workers or bool(live)
                if live or (live == 0 and not seen_workers):
                    unhealthy_since = None
                else:
                    unhealthy_since = unhealthy_since or time.monotonic()
                    if time.monotonic() - unhealthy_since > self.lost_grace_s:
                        stop(self._lost(next(iter(pending.values()))[1].root))
                continue
            unhealthy_since = None
            seen_workers = True  # some worker ran these
            for fut in done:
                fut, task = pending.pop(fut.key)
                if fut.status == "cancelled":
                    # Dropped by the cluster (its workers vanished, or the scheduler forgot it): there is no
                    # result, and ``result()`` may wait for one forever. An environment fault, as documented.
                    stop(self._lost(task.root) if not self._workers_come_back() else
                         EnvironmentFault(f"the dask cluster cancelled unit {task.stage} {task.spec.unit_id} while "
                                          f"building {task.root}: re-run"))
                try:
                    outcome = result_of(fut, task)
                except KilledWorker as exc:
                    if not self._workers_come_back():
                        stop(self._lost(task.root), exc)
                    outcome = commit_lost_unit(task, exc)  # the unit killed every worker it ran on
                except Exception as exc:
                    fault = environment_fault(exc, task.root)
                    if fault is not None:
                        stop(fault, exc)
                    outcome = commit_lost_unit(task, exc)  # the task could not run (e.g. not picklable)
                fut.release()
                if isinstance(outcome, EnvironmentFault):
                    stop(outcome)
                on_outcome(outcome)
                submit_next()
