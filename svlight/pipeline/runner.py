"""The build's control loop: plan every stage in DAG order, run only the missing units.

Planning reads upstream manifests only; a unit is missing when no part file carries its
key. Stages run one after another (a stage's units are planned from its upstream rows);
within a stage, units run in parallel on the executor.
"""

from __future__ import annotations

import json
import time
from collections import Counter
from dataclasses import dataclass, field
from typing import Iterator

import pyarrow as pa
import pyarrow.compute as pc
from rich.console import Console

from svlight.storage.manifest_io import PART_PREFIX, compact, read_stage, statuses_of, write_plan
from svlight.storage.manifest_query import rows_of_units
from svlight.pipeline.cluster import open_executor, resolve_choice
from svlight.pipeline.config import config_to_dict, keyed_slice
from svlight.pipeline.config_schema import Config
from svlight.pipeline.dag import StageGraph
from svlight.pipeline.execute import UnitOutcome, UnitTask
from svlight.storage.keys import unit_key
from svlight.pipeline.progress import StageProgress
from svlight.pipeline.registry import DEFAULT_REGISTRY, load_stages
from svlight.pipeline.stage import PlanContext, Stage, UnitSpec
from svlight.pipeline.status import Status
from svlight.pipeline.errors import BuildError, EnvironmentFault
from svlight.pipeline.faults import environment_fault
from svlight.storage.lock import BuildLock
from svlight.storage.store import CONFIG_SNAPSHOT, TMP_MARK, Store
from svlight.pipeline.verify import output_dirs



MAX_FAILURE_LINES = 20
MAX_REJECTION_LINES = 3


@dataclass
class BuildOptions:
    only: str | None = None
    until: str | None = None
    retry_failed: bool = False
    workers: int | None = None
    scheduler: str | None = None
    cluster: str | None = None
    registry: str = DEFAULT_REGISTRY
    stages: tuple[str, ...] | None = None  # run exactly these stages (verify --repair), others planned only


@dataclass
class StageReport:
    name: str
    planned: int = 0
    submitted: int = 0
    counts: Counter = field(default_factory=Counter)  # final unit statuses over the plan
    failures: list[str] = field(default_factory=list)
    rejections: list[str] = field(default_factory=list)  # a few whole-unit rejection reasons, for the summary
    seconds: float = 0.0


@dataclass
class BuildReport:
    root: str
    stages: list[StageReport] = field(default_factory=list)

    @property
    def failed(self) -> int:
        return sum(s.counts.get(Status.FAILED.value, 0) for s in self.stages)

    @property
    def submitted(self) -> int:
        return sum(s.submitted for s in self.stages)

    @property
    def dead_end(self) -> StageReport | None:
        """The first stage whose every planned unit was rejected: nothing reaches the stages after it."""
        for s in self.stages:
            if s.planned and s.counts.get(Status.REJECTED.value, 0) == s.planned:
                return s
        return None

    @property
    def exit_code(self) -> int:
        # A build that yields no data is not a success, although no unit failed.
        return 1 if self.failed or self.dead_end is not None else 0


def plan_stage(stage: Stage, ctx: PlanContext, config: Config,
               upstream: set[str] | None = None) -> dict[str, UnitSpec]:
    """Key every unit a stage plans; unit ids must be unique within the stage.

    With ``upstream`` (the stages above this one), a stage with declared inputs must name every
    input after one of them: an input name is the stage whose unit it is.
    """
    cslice = keyed_slice(config, stage.config)
    code = stage.code_versions(cslice) if stage.code_versions is not None else {}
    if code:
        cslice = {**cslice, "code_versions": code}
    seed = config.build.seed
    out: dict[str, UnitSpec] = {}
    seen: set[str] = set()
    for spec in stage.plan(ctx):
        if spec.unit_id in seen:
            raise BuildError(f"stage '{stage.name}' planned unit id '{spec.unit_id}' twice")
        seen.add(spec.unit_id)
        if upstream is not None and stage.inputs:
            foreign = sorted(set(spec.inputs) - upstream)
            if foreign:
                raise BuildError(f"stage '{stage.name}' unit '{spec.unit_id}' names input(s) {foreign} that are "
                                 f"not stages above it ({', '.join(sorted(upstream))})")
        # The key hashes the keys alone (sorted), as when inputs were positional: naming them changed no key.
        out[unit_key(stage.name, stage.version, cslice, spec.inputs.flat(), seed, spec.unit_id)] = spec
    return out


def remove_temp_files(store: Store) -> int:
    """Delete half-written temp files left by a killed process (never a committed file)."""
    found = store.temp_files()
    for rel in found:
        store.rm(rel)
    return len(found)


COMPACT_THRESHOLD = 64  # part files of a stage above which the runner compacts it when the stage ends
COMPACT_EVERY = 1000  # committed units between compactions while a stage runs


def compact_if_fragmented(store: Store, stage: str, threshold: int = COMPACT_THRESHOLD) -> int:
    """Compact a stage's manifest when it holds more than ``threshold`` part files."""
    parts = [n for n in store.ls(f"manifests/{stage}") if n.startswith(PART_PREFIX) and TMP_MARK not in n]
    return compact(store, stage, parts_only=True) if len(parts) > threshold else 0


def write_snapshot(store: Store, config: Config, registry: str, stage_order: list[str]) -> None:
    from svlight import __version__

    # The DAG order is recorded so that status and reports order the stages without importing the registry.
    doc = {"config": config_to_dict(config), "registry": registry, "stage_order": list(stage_order),
           "svlight_version": __version__}
    store.put_atomic(CONFIG_SNAPSHOT, json.dumps(doc, indent=1, sort_keys=True).encode())


def current_rows(store: Store, stage: str, keys: set[str], ok_only: bool = True) -> pa.Table | None:
    """Rows of a stage whose unit is in ``keys`` (the current plan), optionally only ok rows."""
    table = read_stage(store, stage)
    if table is None:
        return None
    mask = rows_of_units(table, keys)
    if ok_only:
        mask = pc.and_(mask, pc.equal(table["status"], Status.OK.value))
    return table.filter(mask)


def run_build(config: Config, root: str, opts: BuildOptions | None = None,
              console: Console | None = None) -> BuildReport:
    """Build (or resume) every selected stage under ``root``.

    Raises :class:`EnvironmentFault` (nothing recorded for the units it hit) when the disk,
    permissions or the cluster fail; a plain re-run then resumes.
    """
    console = console or Console(stderr=True)
    try:
        return _run_build(config, root, opts or BuildOptions(), console)
    except OSError as exc:  # the runner's own writes (plans, snapshot, compaction) met the machine
        fault = environment_fault(exc, root)
        if fault is None:
            raise
        raise fault from exc


def units_without_data(store: Store, stage: str, table: pa.Table | None) -> set[str]:
    """Keys of ok units whose recorded folders, or any array recorded in their checksums, are gone.

    A cheap check of metadata only: one listing per parent folder for the unit folders, and one
    listing of each unit's Zarr group for its arrays (every array the row's checksums name must
    be there, with the group's ``zarr.json``). It catches a deleted unit group or a deleted array
    inside one, not damaged chunks (``svlight verify`` checks those, ``--repair`` re-runs them).
    """
    if table is None or table.num_rows == 0:
        return set()
    table = table.filter(pc.equal(table["status"], Status.OK.value))
    needed: dict[str, set[str]] = {}  # unit key -> folders it needs
    arrays: dict[str, dict[str, set[str]]] = {}  # unit key -> Zarr group -> array names it needs
    for key, apath, sums in zip(table["unit_key"].to_pylist(), table["array_path"].to_pylist(),
                                table["checksums"].to_pylist()):
        if key in needed:
            continue  # the unit's other rows (items) record the same data
        dirs = needed[key] = set()
        groups = arrays[key] = {}
        recorded = json.loads(sums) if sums else {}
        if apath:
            dirs.add(apath)
            names = {k for k in recorded if not k.startswith(("file:", "zarr:"))}
            if names:
                groups[apath] = names
        for k in recorded:
            if k.startswith("zarr:"):  # zarr:<group>:<array>, a Zarr store among the unit's outputs
                group, name = k[5:].rsplit(":", 1)
                groups.setdefault(group, set()).add(name)
        dirs.update(output_dirs(recorded))
    parents = {d.rsplit("/", 1)[0] for dirs in needed.values() for d in dirs}
    present = {f"{p}/{n}" for p in parents for n in store.ls(p)}
    gone = {k for k, dirs in needed.items() if dirs - present}
    for key, groups in arrays.items():
        if key in gone:
            continue
        for group, names in groups.items():
            listed = set(store.ls(group))
            if "zarr.json" not in listed or names - listed:
                gone.add(key)
                break
    return gone


def _run_build(config: Config, root: str, opts: BuildOptions, console: Console) -> BuildReport:
    store = Store(root)
    graph = StageGraph(load_stages(opts.registry))
    selected = graph.select(opts.only, opts.until) if opts.stages is None else \
        [s for s in graph.order if s in opts.stages]
    to_plan = set(selected).union(*(graph.upstream(s) for s in selected))
    report = BuildReport(root=store.url)
    choice = resolve_choice(config.cluster, workers=opts.workers, scheduler=opts.scheduler, kind=opts.cluster,
                            in_memory_root=store.url.startswith("memory://"))
    cfg_dict = config_to_dict(config)
    planned: dict[str, dict[str, UnitSpec]] = {}
    row_cache: dict[str, pa.Table | None] = {}

    def upstream(name: str) -> pa.Table | None:
        if name not in planned:
            raise BuildError(f"stage '{name}' has not been planned yet")
        if name not in row_cache:
            row_cache[name] = current_rows(store, name, set(planned[name]))
        return row_cache[name]

    with BuildLock(store, "build", say=console.print) as lock, _LazyExecutor(config, choice, console) as lazy:
        remove_temp_files(store)
        write_snapshot(store, config, opts.registry, graph.order)
        for name in graph.order:
            if name not in to_plan:
                continue
            stage = graph[name]
            specs = plan_stage(stage, PlanContext(config, store, upstream, stage), config, graph.upstream(name))
            planned[name] = specs
            write_plan(store, name, list(specs), [s.unit_id for s in specs.values()])
            if name not in selected:
                continue
            rep = StageReport(name, planned=len(specs))
            committed = read_stage(store, name, ["unit_key", "status", "array_path", "checksums"])
            statuses = statuses_of(committed)
            if committed is not None:
                committed = committed.filter(rows_of_units(committed, set(specs)))
            gone = units_without_data(store, name, committed)
            if gone:
                console.print(f"{name}: {len(gone)} unit(s) have manifest rows but their data is gone "
                              f"(a folder or an array): re-running them")
            todo = [k for k in specs if k not in statuses or k in gone
                    or (opts.retry_failed and statuses[k] == Status.FAILED.value)]
            rep.submitted = len(todo)
            t0 = time.perf_counter()
            if todo:
                executor, threads = lazy.get()
                prog = StageProgress(console, name, len(todo), len(specs) - len(todo))

                def tasks() -> Iterator[UnitTask]:
                    for k in todo:
                        yield UnitTask(opts.registry, name, k, specs[k], cfg_dict, store.url,
                                       config.render.threads or threads)

                def on_outcome(o: UnitOutcome) -> None:
                    prog.update(o.status)
                    if o.status == Status.FAILED.value and len(rep.failures) < MAX_FAILURE_LINES:
                        rep.failures.append(f"{name} {o.unit_id}: {o.message}")
                    if o.status == Status.REJECTED.value and o.message and len(rep.rejections) < MAX_REJECTION_LINES:
                        rep.rejections.append(f"{name} {o.unit_id}: {o.message}")
                    if prog.done % COMPACT_EVERY == 0:
                        # Merge while the stage runs, so no read ever meets more than this many part files
                        # (each costs ~60 KiB and ~0.5 ms to open). Parts still being written are untouched.
                        compact(store, name, parts_only=True)

                try:
                    executor.run(tasks(), on_outcome)
                finally:
                    prog.close()
            else:
                StageProgress(console, name, 0, len(specs))
            rep.seconds = time.perf_counter() - t0
            final = statuses_of(read_stage(store, name, ["unit_key", "status"])) if todo else statuses
            rep.counts = Counter(final[k] if k in final else Status.PENDING.value for k in specs)
            if rep.counts.get(Status.FAILED.value) and not rep.failures:
                rep.failures.extend(_recorded_failures(store, name, set(specs)))
            if specs and rep.counts.get(Status.REJECTED.value) == len(specs) and not rep.rejections:
                rep.rejections.extend(_recorded_rejections(store, name, set(specs)))
            row_cache.pop(name, None)
            if todo:
                # Many small part files make every later read slow: merge them once the stage is done.
                compact_if_fragmented(store, name)
            report.stages.append(rep)
            if lock.lost:  # our lease expired and another host took the root over: stop writing
                raise EnvironmentFault(f"{store.url}: the build lock was taken over by another host "
                                       f"(heartbeat older than {lock.lease_s:.0f} s): do not run two builds "
                                       f"of one root; re-run when the other is done")
    return report


def _recorded_failures(store: Store, stage: str, keys: set[str]) -> list[str]:
    table = current_rows(store, stage, keys, ok_only=False)
    if table is None:
        return []
    failed = table.filter(pc.equal(table["status"], Status.FAILED.value))
    lines = [f"{stage} {r['unit_id']}: {r['error_class']}: {r['error_message']} (recorded earlier; --retry-failed)"
             for r in failed.select(["unit_id", "error_class", "error_message"]).to_pylist()]
    return lines[:MAX_FAILURE_LINES]


def _recorded_rejections(store: Store, stage: str, keys: set[str]) -> list[str]:
    table = current_rows(store, stage, keys, ok_only=False)
    if table is None or "reason" not in table.column_names:
        return []
    rejected = table.filter(pc.equal(table["status"], Status.REJECTED.value)).select(["unit_id", "reason"])
    lines = dict.fromkeys(f"{stage} {r['unit_id']}: {r['reason']}" for r in rejected.to_pylist())  # one per item
    return list(lines)[:MAX_REJECTION_LINES]


class _LazyExecutor:
    """Starts the cluster only when some stage has work, so a no-op re-run costs no startup."""

    def __init__(self, config: Config, choice, console: Console):
        self.config, self.choice, self.console = config, choice, console
        self._cm = None
        self._value = None

    def get(self):
        if self._value is None:
            self.console.print(f"starting executor: {self.choice.kind} ({self.choice.workers} worker(s))")
            self._cm = open_executor(self.config.cluster, self.choice)
            self._value = self._cm.__enter__()
        return self._value

    def __enter__(self) -> "_LazyExecutor":
        return self

    def __exit__(self, *exc) -> None:
        if self._cm is not None:
            self._cm.__exit__(*exc)
