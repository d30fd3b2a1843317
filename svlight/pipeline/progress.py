"""Live per-stage progress (rich) with throughput and ETA, and plain lines when not on a terminal."""

from __future__ import annotations

import time
from collections import Counter

from rich.console import Console
from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn,
                           TimeRemainingColumn)


class StageProgress:
    """Counts outcomes of one stage and shows them."""

    def __init__(self, console: Console, stage: str, total: int, already_done: int, log_every_s: float = 10.0):
        self.console = console
        self.stage = stage
        self.total = total
        self.counts: Counter[str] = Counter()
        self.t0 = time.perf_counter()
        self.last_log = self.t0
        self.log_every_s = log_every_s
        self.live = console.is_terminal
        self.progress: Progress | None = None
        if self.live and total:
            self.progress = Progress(
                TextColumn(f"[bold]{stage:<15}"), BarColumn(), MofNCompleteColumn(),
                TextColumn("{task.fields[rate]}"), TextColumn("{task.fields[counts]}"),
                TimeElapsedColumn(), TextColumn("ETA"), TimeRemainingColumn(), console=console, transient=False)
            self.task = self.progress.add_task(stage, total=total, rate="", counts="")
            self.progress.start()
        msg = f"{stage}: {total} unit(s) to run, {already_done} already done"
        console.print(msg if total else f"{stage}: nothing to run ({already_done} done)")

    @property
    def done(self) -> int:
        return sum(self.counts.values())

    def rate(self) -> float:
        dt = time.perf_counter() - self.t0
        return self.done / dt if dt > 0 else 0.0

    def _counts_text(self) -> str:
        return " ".join(f"{k}={v}" for k, v in sorted(self.counts.items()))

    def update(self, status: str) -> None:
        self.counts[status] += 1
        if self.progress is not None:
            self.progress.update(self.task, advance=1, rate=f"{self.rate():.2f} u/s", counts=self._counts_text())
        else:
            now = time.perf_counter()
            if now - self.last_log >= self.log_every_s or self.done == self.total:
                self.last_log = now
                r = self.rate()
                eta = (self.total - self.done) / r if r > 0 else float("nan")
                self.console.print(f"{self.stage}: {self.done}/{self.total} {r:.2f} units/s "
                                   f"ETA {eta:.0f}s [{self._counts_text()}]", markup=False)

    def close(self) -> None:
        if self.progress is not None:
            self.progress.stop()
