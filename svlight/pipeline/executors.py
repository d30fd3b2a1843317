"""Where units run: in this process (``sync``) or on a dask.distributed cluster.

Both keep a bounded number of units in flight, so the runner's memory stays flat however
many units a stage has.
"""

from __future__ import annotations

from typing import Callable, Iterable, Iterator, Protocol

from svlight.pipeline.execute import UnitOutcome, UnitTask, commit_lost_unit, execute_unit

OnOutcome = Callable[[UnitOutcome], None]


class Executor(Protocol):
    workers: int

    def run(self, tasks: Iterable[UnitTask], on_outcome: OnOutcome) -> None: ...


class SyncExecutor:
    """Runs units one after another in this process (debugging, in-memory roots)."""

    workers = 1

    def run(self, tasks: Iterable[UnitTask], on_outcome: OnOutcome) -> None:
        for task in tasks:
            on_outcome(execute_unit(task))


class DaskExecutor:
    """Submits units to a dask.distributed client, at most ``max_in_flight`` at a time."""

    def __init__(self, client, workers: int, max_in_flight: int = 0):
        self.client = client
        self.workers = max(1, workers)
        self.max_in_flight = max_in_flight or 4 * self.workers

    def run(self, tasks: Iterable[UnitTask], on_outcome: OnOutcome) -> None:
        from distributed import as_completed

        it: Iterator[UnitTask] = iter(tasks)
        pending: dict[str, UnitTask] = {}
        ac = as_completed()

        def submit_next() -> bool:
            task = next(it, None)
            if task is None:
                return False
            fut = self.client.submit(execute_unit, task, key=f"{task.stage}-{task.key}", pure=False)
            pending[fut.key] = task
            ac.add(fut)
            return True

        for _ in range(self.max_in_flight):
            if not submit_next():
                break
        for fut in ac:
            task = pending.pop(fut.key)
            try:
                outcome = fut.result()
            except Exception as exc:  # the worker died (KilledWorker) or the task could not run
                outcome = commit_lost_unit(task, exc)
            fut.release()
            on_outcome(outcome)
            submit_next()
