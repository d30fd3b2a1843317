"""Pipeline-engine benchmarks on the testing DAG (numbers → squares → total) and procedural ingest.

Sections (all by default; each stays under ~2 minutes on 2 cores):

- ``noop``: a re-run over a completed build (``--noop-units`` numbers, so 2n+1 units): the first
  build, then the median of 5 re-runs that submit nothing, from part files and after ``compact``.
- ``overhead``: engine cost per unit of the trivial numbers stage over ``--units`` units
  (``until="numbers"``), sync executor and a local dask cluster of 2 process workers, against the
  bare cost of calling the stage's run function in a loop. The same builds (each in a fresh
  process) sample the runner's RSS (psutil, in a thread) against the units done: it stays flat.
- ``query``: manifest reads over ``--rows`` rows in 100 part files, and in one compacted file.
- ``ingest``: procedural houses per second through the real ingest stage (sync executor).

    python benchmarks/bench_engine.py [noop overhead query ingest] [--units 10000] [--noop-units 1000]
"""

from __future__ import annotations

import argparse
import io
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import psutil
import pyarrow as pa
from rich.console import Console

from svlight.storage.manifest_io import compact, done_keys, read_stage, unit_statuses, write_part, write_plan
from svlight.storage.manifest_query import stage_status
from svlight.pipeline.config import config_from_dict, config_to_dict, preset_config
from svlight.pipeline.config_schema import Config
from svlight.pipeline.execute import UnitTask, rows_to_table
from svlight.storage.keys import unit_key
from svlight.pipeline.runner import BuildOptions, BuildReport, run_build
from svlight.pipeline.stage import UnitContext, UnitSpec
from svlight.storage.store import Store
from svlight.pipeline.testing import REGISTRY, STAGES

MIB = 2**20


def _build(cfg: Config, root: Path, **opts) -> tuple[float, BuildReport]:
    console = Console(file=io.StringIO())
    t0 = time.perf_counter()
    report = run_build(cfg, str(root), BuildOptions(registry=REGISTRY, **opts), console=console)
    return time.perf_counter() - t0, report


def _median_time(fn: Callable[[], object], repeats: int = 5) -> float:
    samples = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        samples.append(time.perf_counter() - t0)
    return statistics.median(samples)


def _table(title: str, header: list[str], rows: list[list[str]]) -> None:
    widths = [max(len(str(x)) for x in col) for col in zip(header, *rows)]
    print(f"\n{title}")
    print("  ".join(h.ljust(w) for h, w in zip(header, widths)))
    print("  ".join("-" * w for w in widths))
    for row in rows:
        print("  ".join(str(x).ljust(w) for x, w in zip(row, widths)))


# -- (1) no-op re-run --------------------------------------------------------------------
def bench_noop(workdir: Path, n: int) -> None:
    cfg = preset_config("paper", {"scenes": {"n_houses": n}})
    root = workdir / "noop"
    first, report = _build(cfg, root, cluster="sync")
    units = report.submitted
    rerun = _median_time(lambda: _build(cfg, root, cluster="sync"))
    store = Store(str(root))
    for stage in ("numbers", "squares", "total"):
        compact(store, stage)
    rerun_compacted = _median_time(lambda: _build(cfg, root, cluster="sync"))
    _table(f"(1) no-op re-run over {units} completed units (sync; median of 5)",
           ["build", "seconds", "µs / unit", "vs first"],
           [["first (runs everything)", f"{first:.2f}", f"{first / units * 1e6:.0f}", "1.00"],
            ["re-run, part files", f"{rerun:.3f}", f"{rerun / units * 1e6:.0f}", f"{rerun / first:.3f}"],
            ["re-run, compacted", f"{rerun_compacted:.3f}", f"{rerun_compacted / units * 1e6:.0f}",
             f"{rerun_compacted / first:.3f}"]])


# -- (2) per-unit overhead and (3) runner memory -----------------------------------------
class RssSampler:
    """Samples this process's RSS and the number of committed numbers parts, every ``period_s``."""

    def __init__(self, manifest_dir: Path, period_s: float = 0.2):
        self.manifest_dir, self.period_s = manifest_dir, period_s
        self.samples: list[tuple[int, float]] = []  # (units done, RSS MiB)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._loop, daemon=True)
        self._proc = psutil.Process()

    def _done(self) -> int:
        # Committed units: part files plus the rows the runner has already compacted.
        try:
            return len(done_keys(Store(str(self.manifest_dir.parent.parent)), self.manifest_dir.name))
        except (FileNotFoundError, OSError, ValueError):
            return 0

    def _loop(self) -> None:
        while not self._stop.is_set():
            self.samples.append((self._done(), self._proc.memory_info().rss / MIB))
            self._stop.wait(self.period_s)

    def __enter__(self) -> "RssSampler":
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join()
        self.samples.append((self._done(), self._proc.memory_info().rss / MIB))

    def rss_at(self, done: int) -> float:
        """RSS at the first sample with at least ``done`` units committed."""
        return next((r for d, r in self.samples if d >= done), float("nan"))

    def running(self, total: int) -> list[tuple[int, float]]:
        """Samples taken while units were still committing (before the stage's final manifest read)."""
        return [(d, r) for d, r in self.samples if d < total]

    def slope_per_1k(self, start: int, total: int) -> float:
        """Least-squares RSS growth per 1,000 committed units, from ``start`` units on, while running."""
        pts = np.array([(d, r) for d, r in self.running(total) if d >= start], float)
        if len(pts) < 3 or np.ptp(pts[:, 0]) == 0:
            return float("nan")
        return float(np.polyfit(pts[:, 0], pts[:, 1], 1)[0] * 1000)


def _bare_loop_seconds(cfg: Config, root: Path, n: int) -> float:
    """Calling the numbers stage's run function directly, with the context the engine would give it."""
    stage, store = STAGES[0], Store(str(root))
    specs = [UnitSpec(f"n{i:06d}", params={"i": i}) for i in range(n)]
    keys = [unit_key(stage.name, stage.version, {}, (), 0, s.unit_id) for s in specs]
    t0 = time.perf_counter()
    for key, spec in zip(keys, specs):
        stage.run(UnitContext(stage, key, spec, cfg, store))
    return time.perf_counter() - t0


EXECUTORS = {"sync": ("sync", {"cluster": "sync"}), "local": ("local dask, 2 workers", {"cluster": "local", "workers": 2})}


def child_build(executor: str, n: int, root: Path) -> None:
    """One numbers-only build in this (fresh) process, sampled; prints its figures as one JSON line."""
    cfg = preset_config("paper", {"scenes": {"n_houses": n}})
    with RssSampler(root / "manifests" / "numbers") as rss:
        wall, report = _build(cfg, root, until="numbers", **EXECUTORS[executor][1])
    running = rss.running(n)
    print(json.dumps({
        "wall": wall, "units": report.submitted,
        "rss": [rss.rss_at(1000), rss.rss_at(n // 2), running[-1][1] if running else float("nan")],
        "peak_running": max((r for _, r in running), default=float("nan")),
        "peak": max(r for _, r in rss.samples),
        "slope": rss.slope_per_1k(1000, n),
    }))


def bench_overhead_and_memory(workdir: Path, n: int) -> None:
    cfg = preset_config("paper", {"scenes": {"n_houses": n}})
    bare = _bare_loop_seconds(cfg, workdir / "bare", n)
    cfg_dict = config_to_dict(cfg)
    parse_s = _median_time(lambda: [config_from_dict(cfg_dict) for _ in range(200)]) / 200
    rows, mem_rows = [], []
    for executor, (label, _) in EXECUTORS.items():
        # A fresh interpreter per build, so earlier sections' memory does not hide or inflate growth.
        root = workdir / f"overhead-{executor}"
        out = subprocess.run([sys.executable, __file__, "--child", executor, "--units", str(n), "--root", str(root)],
                             capture_output=True, text=True, check=True)
        fig = json.loads(out.stdout.strip().splitlines()[-1])
        wall, units = fig["wall"], fig["units"]
        rows.append([label, units, f"{wall:.1f}", f"{wall / units * 1e6:.0f}", f"{wall / bare:.0f}"])
        mem_rows.append([label] + [f"{r:.0f}" for r in fig["rss"]]
                        + [f"{fig['peak_running']:.0f}", f"{fig['peak']:.0f}", f"{fig['slope']:+.2f}"])
        shutil.rmtree(root)
    rows.append(["bare run() loop", n, f"{bare:.2f}", f"{bare / n * 1e6:.1f}", "1"])
    _table(f"(2) engine overhead per unit, numbers stage only, {n} units "
           f"(of which config_from_dict per unit: {parse_s * 1e6:.0f} µs)",
           ["executor", "units", "wall s", "µs / unit", "vs bare"], rows)
    _table(f"(3) runner RSS (MiB) as units commit, {n} units, fresh process per build",
           ["executor", "at 1k", f"at {n // 2 // 1000}k", f"last before {n // 1000}k", "peak running",
            "peak incl. final read", "slope MiB/1k units"], mem_rows)


# -- (4) manifest queries ----------------------------------------------------------------
def _manifest_rows(n_files: int, rows_per_file: int) -> list[pa.Table]:
    """``n_files`` tables of distinct units in the numbers stage's full manifest schema."""
    stage = STAGES[0]
    task = UnitTask(REGISTRY, stage.name, "0" * 32, UnitSpec("u"), {}, "unused")
    template = rows_to_table(stage, task, [{"item_id": "0", "value": i, "noise": 0.5} for i in range(rows_per_file)],
                             array_path=None, checksums={}, duration_s=0.0)
    out = []
    for f in range(n_files):
        t = template
        ids = [f"u{f:04d}-{i:05d}" for i in range(rows_per_file)]
        keys = [f"{f:08x}{i:024x}" for i in range(rows_per_file)]
        statuses = ["failed" if i % 97 == 0 else "rejected" if i % 13 == 0 else "ok" for i in range(rows_per_file)]
        for name, values in (("unit_key", keys), ("unit_id", ids), ("status", statuses)):
            fld = t.schema.field(name)
            t = t.set_column(t.schema.get_field_index(name), fld, pa.array(values, fld.type))
        out.append(t)
    return out


def bench_query(workdir: Path, n_rows: int) -> None:
    n_files = 100
    store = Store(str(workdir / "query"))
    tables = _manifest_rows(n_files, n_rows // n_files)
    for i, t in enumerate(tables):
        write_part(store, "numbers", f"{i:032x}", t)
    keys = [k for t in tables for k in t["unit_key"].to_pylist()]
    write_plan(store, "numbers", keys, [u for t in tables for u in t["unit_id"].to_pylist()])
    results = []
    for layout in (f"{n_files} part files", "1 compacted file"):
        if layout.startswith("1"):
            compact(store, "numbers")
        counts = stage_status(store, "numbers").units
        row = [layout]
        for fn in (lambda: read_stage(store, "numbers"), lambda: unit_statuses(store, "numbers"),
                   lambda: stage_status(store, "numbers"), lambda: done_keys(store, "numbers")):
            row.append(f"{_median_time(fn) * 1e3:.0f}")
        results.append(row + [" ".join(f"{k}={v}" for k, v in sorted(counts.items()))])
    _table(f"(4) manifest queries over {len(keys)} rows (ms, median of 5)",
           ["layout", "read_stage", "unit_statuses", "status count", "done_keys", "counts"], results)


# -- (5) procedural ingest -----------------------------------------------------------------
def bench_ingest(workdir: Path, n_houses: int = 20) -> None:
    try:
        import svlight.scenes.sources  # noqa: F401
    except ImportError:
        print("\n(5) procedural ingest: skipped (svlight.scenes.sources missing)")
        return
    cfg = preset_config("paper", {"scenes": {"source": "procedural", "n_houses": n_houses}})
    root = workdir / "ingest"
    console = Console(file=io.StringIO())
    t0 = time.perf_counter()
    report = run_build(cfg, str(root), BuildOptions(until="ingest", cluster="sync"), console=console)
    wall = time.perf_counter() - t0
    ingest = next(s for s in report.stages if s.name == "ingest")
    rows = read_stage(Store(str(root)), "ingest")
    faces = int(np.sum(rows["n_faces"].to_numpy()))
    _table(f"(5) procedural ingest, {n_houses} houses, sync executor",
           ["houses ok", "faces", "stage s", "build s", "houses / s"],
           [[ingest.counts.get("ok", 0), faces, f"{ingest.seconds:.2f}", f"{wall:.2f}",
             f"{n_houses / ingest.seconds:.1f}"]])


SECTIONS = ("noop", "overhead", "query", "ingest")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("sections", nargs="*", help=f"any of {', '.join(SECTIONS)} (default: all)")
    ap.add_argument("--units", type=int, default=10_000, help="units for the overhead/memory section")
    ap.add_argument("--noop-units", type=int, default=1000, help="numbers for the no-op section")
    ap.add_argument("--rows", type=int, default=100_000, help="manifest rows for the query section")
    ap.add_argument("--child", choices=sorted(EXECUTORS), help=argparse.SUPPRESS)
    ap.add_argument("--root", type=Path, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        child_build(args.child, args.units, args.root)
        return
    unknown = set(args.sections) - set(SECTIONS)
    if unknown:
        ap.error(f"unknown section(s) {', '.join(sorted(unknown))}")
    args.sections = args.sections or list(SECTIONS)
    print(f"machine: {psutil.cpu_count()} cores, load {os.getloadavg()[0]:.1f}")
    with tempfile.TemporaryDirectory(prefix="svlight-bench-") as tmp:
        work = Path(tmp)
        if "noop" in args.sections:
            bench_noop(work, args.noop_units)
        if "overhead" in args.sections:
            bench_overhead_and_memory(work, args.units)
        if "query" in args.sections:
            bench_query(work, args.rows)
        if "ingest" in args.sections:
            bench_ingest(work)


if __name__ == "__main__":  # the local dask cluster spawns processes that import this module
    main()
