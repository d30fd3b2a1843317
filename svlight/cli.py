"""The command line (typer): the only place that parses argv.

Every user error (a bad option value, a missing file or folder, a bad config, checkpoint or weights
file) ends in one ``error:`` line on stderr and exit status 2, never a traceback.
"""

from __future__ import annotations

import contextlib
import json
import signal
import sys
import threading
from pathlib import Path
from typing import Any, Optional, Sequence

import typer
from rich.console import Console, ConsoleDimensions
from rich.markup import escape
from rich.table import Table
from typer._click.exceptions import NoArgsIsHelpError  # typer vendors click; its exceptions live here
from typer.core import TyperGroup

from svlight import __version__
from svlight.export import FORMAT_ADVICE as EXPORT_ADVICE
from svlight.pipeline.config import ConfigError, config_from_dict, load_config, preset_config
from svlight.pipeline.cluster import KINDS as CLUSTER_KINDS
from svlight.pipeline.cluster import ClusterError
from svlight.pipeline.config_schema import Config
from svlight.pipeline.dag import DagError
from svlight.pipeline.errors import EXIT_ENVIRONMENT, EnvironmentFault, LockError
from svlight.pipeline.faults import environment_fault
from svlight.pipeline.runner import BuildError, BuildOptions, BuildReport, run_build
from svlight.storage.store import Store
from svlight.scenes.record import SceneError

# Into a pipe or a file rich would wrap at 80 columns, splitting log lines and Markdown tables.
UNWRAPPED_WIDTH = 10_000


class _Console(Console):
    """A console that wraps at the terminal's width, and not at all when writing to a pipe or file."""

    @property
    def size(self) -> ConsoleDimensions:
        size = Console.size.fget(self)
        return size if self.is_terminal else ConsoleDimensions(UNWRAPPED_WIDTH, size.height)

    @size.setter
    def size(self, new_size: tuple[int, int]) -> None:
        Console.size.fset(self, new_size)


class _OneLineErrors(TyperGroup):
    """Usage errors (bad option values, missing arguments) as one ``error:`` line, exit status 2."""

    def main(self, args: Sequence[str] | None = None, prog_name: str | None = None,
             complete_var: str | None = None, standalone_mode: bool = True, **extra: Any) -> Any:
        if not standalone_mode:
            return super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
        try:
            rv = super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
        except NoArgsIsHelpError as exc:
            exc.show()
            sys.exit(exc.exit_code)
        except typer.TyperException as exc:  # click's usage errors, as vendored by typer
            ctx = getattr(exc, "ctx", None)
            hint = f" (see '{ctx.command_path} --help')" if ctx is not None else ""
            message = " ".join(exc.format_message().split())  # one line, whatever the validator wrote
            typer.echo(f"error: {message}{hint}", err=True)
            sys.exit(exc.exit_code)
        except typer.Abort:
            typer.echo("aborted", err=True)
            sys.exit(1)
        sys.exit(rv if isinstance(rv, int) else 0)


# The default registry's stages in DAG order, for help texts (importing the stage modules to list them
# costs ~0.7 s per command); tests/test_cli.py checks it against the registry, which validates --only/--until.
STAGE_NAMES = ("ingest", "panoramas", "lights", "cameras", "render_camera", "probe_sampling", "render_probes",
               "filter", "sh_fit", "split")


def _stage_name(value: str) -> str:
    from svlight.pipeline.registry import DEFAULT_REGISTRY, load_stages

    names = [s.name for s in load_stages(DEFAULT_REGISTRY)]
    if value not in names:
        raise typer.BadParameter(f"unknown stage {value!r} (stages: {', '.join(names)})")
    return value


def _one_of(choices: Sequence[str]):
    """A typer parser accepting exactly ``choices`` (a bad value is a one-line usage error)."""

    def parse(value: str) -> str:
        if value not in choices:
            raise typer.BadParameter(f"{value!r} is not one of {', '.join(choices)}")
        return value

    return parse


app = typer.Typer(add_completion=False, no_args_is_help=True, cls=_OneLineErrors, rich_markup_mode="markdown",
                  help="svlight: spatially-varying indoor lighting datasets (Garon et al. 2019).")
err = _Console(stderr=True)
out = _Console()

WorkersOpt = typer.Option(None, "--workers", min=0, help="worker processes (0 = run in this process)")
SchedulerOpt = typer.Option(None, "--scheduler", help="address of a running dask scheduler to join")
ClusterOpt = typer.Option(None, "--cluster", parser=_one_of(CLUSTER_KINDS), metavar="KIND",
                          help=f"{' | '.join(CLUSTER_KINDS)} (overrides the config's [cluster] kind)")
_STAGES_HELP = f"(stages: {', '.join(STAGE_NAMES)})"
OnlyOpt = typer.Option(None, "--only", parser=_stage_name, metavar="STAGE",
                       help=f"run just this stage; its inputs must be built {_STAGES_HELP}")
UntilOpt = typer.Option(None, "--until", parser=_stage_name, metavar="STAGE",
                        help=f"run the stages up to and including this one {_STAGES_HELP}")
RetryOpt = typer.Option(False, "--retry-failed", help="re-run units recorded as failed")


def _version(value: bool) -> None:
    if value:
        typer.echo(f"svlight {__version__}")
        raise typer.Exit(0)


@app.callback()
def _main(version: bool = typer.Option(False, "--version", callback=_version, is_eager=True,
                                       help="print the version and exit")) -> None:
    """svlight: spatially-varying indoor lighting datasets (Garon et al. 2019)."""


def _log(message: str) -> None:
    """A library's log line on stderr, printed as written (no markup, no highlighting)."""
    err.print(message, markup=False, highlight=False, soft_wrap=True)


def _fail(message: str, code: int = 2) -> None:
    err.print(f"[red]error:[/red] {escape(message)}", highlight=False, soft_wrap=True)
    raise typer.Exit(code)


def _need_root(root: str) -> None:
    """A local build root must exist (fsspec URLs are checked by the commands that read them)."""
    if "://" not in root and not Path(root).is_dir():
        _fail(f"{root}: folder not found")


def _need_path(path: str, what: str) -> None:
    if "://" not in path and not Path(path).exists():
        _fail(f"{path}: {what} not found")


def _print_summary(report: BuildReport) -> None:
    table = Table(title=f"build summary: {report.root}")
    for col in ("stage", "planned", "ran", "ok", "rejected", "failed", "pending", "seconds"):
        table.add_column(col, justify="right" if col != "stage" else "left")
    for s in report.stages:
        c = s.counts
        table.add_row(s.name, str(s.planned), str(s.submitted), str(c.get("ok", 0)), str(c.get("rejected", 0)),
                      str(c.get("failed", 0)), str(c.get("pending", 0)), f"{s.seconds:.1f}")
    err.print(table)
    for s in report.stages:
        for line in s.failures:
            err.print(f"[red]FAILED[/red] {escape(line)}", highlight=False, soft_wrap=True)
    if report.failed:
        err.print(f"[red]{report.failed} unit(s) failed[/red]; fix the input and re-run with --retry-failed")
    dead = report.dead_end
    if dead is not None:
        err.print(f"[red]no data:[/red] all {dead.planned} {dead.name} unit(s) were rejected, so nothing was built "
                  f"after {dead.name}", highlight=False, soft_wrap=True)
        for line in dead.rejections:
            err.print(f"[red]REJECTED[/red] {escape(line)}", highlight=False, soft_wrap=True)


def _raise_interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt(signal.Signals(signum).name)


@contextlib.contextmanager
def _engine_errors(root: str):
    """Environment faults, interrupts and a locked root become one ``error:`` line, never a traceback.

    Exit codes: 2 usage/config/locked root, 3 environment fault or interrupted (nothing recorded
    for the units it hit: a plain re-run resumes).
    """
    main = threading.current_thread() is threading.main_thread()  # only there may handlers be set
    previous = signal.signal(signal.SIGTERM, _raise_interrupt) if main else None  # SIGTERM stops like Ctrl-C
    try:
        yield
    except EnvironmentFault as exc:
        _fail(str(exc), EXIT_ENVIRONMENT)
    except KeyboardInterrupt as exc:
        _fail(f"interrupted ({exc or 'SIGINT'}) while working on {root}: re-run the same command to resume",
              EXIT_ENVIRONMENT)
    except (BuildError, LockError, ConfigError, SceneError, DagError, ClusterError) as exc:
        _fail(str(exc))
    except OSError as exc:
        fault = environment_fault(exc, root)
        _fail(str(fault) if fault else f"{exc.strerror or exc} at {exc.filename or root}: check it and re-run",
              EXIT_ENVIRONMENT)
    finally:
        if main:
            signal.signal(signal.SIGTERM, previous)


def _refuse_scalar_only_features(config: Config) -> None:
    """A machine without libLLVM >= 16 runs scalar_rgb: refuse (exit 3) what only the JIT variants run."""
    from svlight.mitsuba.variant import jit_only_settings, scalar_refusal

    settings = jit_only_settings(config.camera_render.integrator, config.probes.integrator, config.probes.portals)
    refusal = scalar_refusal(config.render.variant, settings)
    if refusal is not None:
        _fail(refusal, EXIT_ENVIRONMENT)


def _preflight(config: Config) -> None:
    """Config errors that only the file system shows, refused before the build starts."""
    from svlight.stages.panoramas import user_files

    user_files(config.panoramas.hdri_dir, config.panoramas.exclude)  # a missing hdri_dir is an error


def _build(config: Config, out_root: str, only, until, workers, scheduler, cluster, retry_failed) -> None:
    try:
        _preflight(config)
    except ConfigError as exc:
        _fail(str(exc))
    _refuse_scalar_only_features(config)
    opts = BuildOptions(only=only, until=until, retry_failed=retry_failed, workers=workers,
                        scheduler=scheduler, cluster=cluster)
    with _engine_errors(out_root):
        report = run_build(config, out_root, opts, console=err)
    _print_summary(report)
    raise typer.Exit(report.exit_code)


@app.command()
def build(config: Path = typer.Argument(..., help="TOML config file"),
          out_root: str = typer.Option(..., "--out", help="build root: a path or an fsspec URL"),
          only: Optional[str] = OnlyOpt, until: Optional[str] = UntilOpt, workers: Optional[int] = WorkersOpt,
          scheduler: Optional[str] = SchedulerOpt, cluster: Optional[str] = ClusterOpt,
          retry_failed: bool = RetryOpt) -> None:
    """Build (or resume) a dataset: only units without a manifest row are run."""
    try:
        cfg = load_config(config)
    except ConfigError as exc:
        _fail(str(exc))
    _build(cfg, out_root, only, until, workers, scheduler, cluster, retry_failed)


def smoke_config(root: str) -> Config:
    """The smoke preset on the 2-room house through the mesh path."""
    from svlight.scenes.smoke_house import write_smoke_house

    repo_copy = Path(__file__).resolve().parent.parent / "tests" / "data" / "two_room_house.toml"
    if repo_copy.exists():
        sidecar = str(repo_copy)
    else:  # installed without the repository: write the house next to the build
        scene_dir = Path(root if "://" not in root else ".") / "_smoke_scene"
        sidecar = write_smoke_house(str(scene_dir))
    return preset_config("smoke", {"scenes": {"paths": [sidecar]}})


@app.command()
def smoke(out_root: str = typer.Option("out/smoke", "--out", help="build root"),
          only: Optional[str] = OnlyOpt, until: Optional[str] = UntilOpt, workers: Optional[int] = WorkersOpt,
          scheduler: Optional[str] = SchedulerOpt, cluster: Optional[str] = ClusterOpt,
          retry_failed: bool = RetryOpt) -> None:
    """The CI smoke build on the 2-room house (tiny sizes); re-running it resumes."""
    _build(smoke_config(out_root), out_root, only, until, workers, scheduler, cluster, retry_failed)


@app.command()
def status(root: str = typer.Argument(..., help="build root"),
           as_json: bool = typer.Option(False, "--json", help="machine-readable output"),
           show_failures: bool = typer.Option(False, "--failures", help="list failed units")) -> None:
    """Per stage: units and items ok / rejected / failed / pending, stale units, and the current dataset."""
    from svlight.storage.manifest_query import build_status, dataset_status, failures, rejections

    _need_root(root)
    store = Store(root)
    stages = build_status(store)
    if not stages:
        _fail(f"{root}: no build found (no manifests or plans)")
    has_split = any(s.stage == "split" for s in stages)
    data = dataset_status(store) if has_split else None
    if as_json:
        doc: dict[str, Any] = {s.stage: {**s.as_dict(), "rejections": dict(rejections(store, s.stage))}
                               for s in stages}
        if show_failures:
            for s in stages:
                doc[s.stage]["failures"] = failures(store, s.stage)
        if data is not None:
            doc["dataset"] = data.as_dict()
        out.print_json(json.dumps(doc))
        return
    table = Table(title=f"status: {root}")
    cols = ("stage", "planned", "units ok", "units rejected", "failed", "pending", "items ok", "items rejected",
            "stale")
    for col in cols:
        table.add_column(col, justify="left" if col == "stage" else "right")
    for s in stages:
        u, i = s.units, s.items
        table.add_row(s.stage, "-" if s.planned is None else str(s.planned), str(u.get("ok", 0)),
                      str(u.get("rejected", 0)), str(u.get("failed", 0)), str(u.get("pending", 0)),
                      str(i.get("ok", 0)), str(i.get("rejected", 0)), str(s.stale))
    out.print(table)
    out.print("units: a stage's jobs (a house, an image, a probe); items: the rows a unit records "
              "(a house's candidate views, an image's probes); stale: units of older configs", highlight=False)
    for s in stages:
        for reason, n in rejections(store, s.stage, grouped=True).most_common(5):
            out.print(f"  {s.stage} rejected x{n}: {escape(str(reason))}", highlight=False)
        if show_failures or s.units.get("failed"):
            for f in failures(store, s.stage)[:20]:
                out.print(f"  [red]{s.stage} {escape(f['unit_id'])}[/red]: {f['error_class']}: "
                          f"{escape(str(f['error_message']))}", highlight=False, soft_wrap=True)
    stale = [s for s in stages if s.stale]
    if stale:
        listed = ", ".join(f"{s.stage} {s.stale}" for s in stale)
        out.print(f"stale: {sum(s.stale for s in stale)} unit(s) of older configs ({listed}); "
                  f"'svlight gc {root} --stale' removes them", highlight=False, markup=False)
    if data is not None:
        where = (f"{root.rstrip('/')}/{data.current}" if data.current
                 else "none (the split stage has no result for the current plan)")
        out.print(f"dataset (current): {where}", highlight=False, markup=False)
        for other in data.others:
            out.print(f"dataset (stale, older config): {root.rstrip('/')}/{other}", highlight=False, markup=False)


def _print_problems(report) -> None:
    for p in report.problems[:50]:
        err.print(f"[red]problem[/red] {escape(p)}", highlight=False, soft_wrap=True)
    if len(report.problems) > 50:
        err.print(f"... and {len(report.problems) - 50} more problems")


@app.command()
def verify(root: str = typer.Argument(..., help="build root"),
           repair: bool = typer.Option(False, "--repair", help="quarantine bad units under ROOT/quarantine "
                                       "and re-run exactly them"),
           workers: Optional[int] = WorkersOpt, cluster: Optional[str] = ClusterOpt) -> None:
    """Check every row's data and checksums, find orphans, print the build's content digest (rows + data)."""
    from svlight.pipeline.repair import repair as run_repair
    from svlight.pipeline.verify import verify as run_verify

    _need_root(root)
    store = Store(root)
    if repair:
        with _engine_errors(root):
            fixed = run_repair(store, BuildOptions(workers=workers, cluster=cluster), console=err)
        _print_problems(fixed.before)
        for rel in fixed.moved:
            err.print(f"quarantined {escape(rel)}", highlight=False, soft_wrap=True)
        if fixed.moved:
            err.print(f"moved to {escape(root)}/{fixed.quarantine} (nothing deleted)", highlight=False)
        if fixed.build is not None:
            _print_summary(fixed.build)
        if fixed.needs_build:
            err.print(escape(fixed.needs_build), highlight=False)
        report = fixed.after
        if not report.clean:
            err.print("after the repair:")
    else:
        report = run_verify(store)
    _print_problems(report)
    out.print(f"rows {report.rows}, arrays checked {report.arrays_checked}, files checked {report.files_checked}",
              highlight=False)
    out.print(f"digest {report.digest}", highlight=False)
    out.print("clean" if report.clean else f"NOT CLEAN: {len(report.problems)} problem(s)", highlight=False)
    if not report.clean and report.advice(root):
        err.print(f"to fix: {escape(report.advice(root))}", highlight=False, soft_wrap=True)
    raise typer.Exit(0 if report.clean else 1)


@app.command()
def gc(root: str = typer.Argument(..., help="build root"),
       stale: bool = typer.Option(False, "--stale", help="also drop units outside the last build's plan"),
       dry_run: bool = typer.Option(False, "--dry-run", help="only list what would be removed")) -> None:
    """Remove data without a manifest row (killed units, temp files); optionally stale units."""
    from svlight.pipeline.gc import gc as run_gc

    _need_root(root)
    with _engine_errors(root):
        report = run_gc(Store(root), stale=stale, dry_run=dry_run)
    for r in report.removed:
        out.print(("would remove " if dry_run else "removed ") + r, highlight=False, markup=False)
    out.print(f"{len(report.removed)} item(s) {'to remove' if dry_run else 'removed'}")


@app.command()
def compact(root: str = typer.Argument(..., help="build root")) -> None:
    """Merge each stage's manifest part files into one Parquet file."""
    from svlight.storage.manifest_io import compact as run_compact
    from svlight.storage.manifest_io import stage_names_on_disk
    from svlight.storage.lock import BuildLock

    _need_root(root)
    store = Store(root)
    with _engine_errors(root), BuildLock(store, "compact", say=err.print):
        for stage in stage_names_on_disk(store):
            n = run_compact(store, stage)
            out.print(f"{stage}: merged {n} part file(s)")


@app.command()
def report(root: str = typer.Argument(..., help="build root"),
           out_dir: Path = typer.Option(..., "--out", help="folder for index.html and its PNGs"),
           images: int = typer.Option(8, "--images", min=0, help="camera images to show (a seeded sample)")) -> None:
    """Write the visual QA report of a build: warnings, contact sheets, G-buffers with the 7x7 targets,
    galleries of rejected views and probes, histograms."""
    from svlight.report import ReportError, write_report

    _need_root(root)
    try:
        path = write_report(root, str(out_dir), max_images=images)
    except ReportError as exc:
        _fail(str(exc))
    typer.echo(path)


@app.command()
def preview(root: str = typer.Argument(..., help="build root"),
            probe: str = typer.Option(..., "--probe", help="probe id (e.g. HOUSE-v0-r0-c0-q1)"),
            out_png: Optional[Path] = typer.Option(None, "--out", help="PNG to write (default: <probe>.png)")) -> None:
    """One PNG of one probe: its cubemap cross, SH reconstruction, depth, and the image with it marked."""
    from svlight.report import ReportError, write_probe_preview

    _need_root(root)
    try:
        path = write_probe_preview(root, probe, str(out_png or f"{probe}.png"))
    except ReportError as exc:
        _fail(str(exc))
    typer.echo(path)


@app.command()
def export(root: str = typer.Argument(..., help="a build root or a dataset folder"),
           fmt: str = typer.Option(..., "--format", help="exr-cube | exr-latlong | skylibs-latlong | skylibs-cross. "
                                   "Which to pick: " + EXPORT_ADVICE),
           out_dir: Path = typer.Option(..., "--out", help="folder for the EXR files and export.json"),
           split: Optional[str] = typer.Option(None, "--split", help="train | val (default: both)"),
           limit: Optional[int] = typer.Option(None, "--limit", help="at most this many probes per split")) -> None:
    """Write probes (light RGB, depth Z) and their camera images as EXR files third-party tools open."""
    from svlight.export.dataset import export_dataset

    _need_path(root, "build root or dataset")
    try:
        doc = export_dataset(root, fmt, str(out_dir), split=split, limit=limit, log=_log)
    except (OSError, ValueError) as exc:  # no dataset, an unwritable --out, a bad option value
        _fail(str(exc))
    written = doc["written"]
    sidecars = sum(1 for f in written if f.endswith(".meta.xml"))
    probes = sum(1 for e in doc["files"] if e["kind"] == "probe")
    images = sum(1 for e in doc["files"] if e["kind"] == "image")
    parts = [f"{probes} probe(s) x light + depth", f"{images} image(s)"]
    parts += [f"{sidecars} skylibs .meta.xml"] if sidecars else []
    out.print(f"{len(written)} file(s) written to {out_dir} ({', '.join(parts)}, export.json)", highlight=False)


def _train_config(config: Optional[Path]) -> Config:
    try:
        return load_config(config) if config else preset_config("paper")
    except ConfigError as exc:
        _fail(str(exc))
        raise  # unreachable: _fail exits


DeviceOpt = typer.Option("auto", "--device", parser=_one_of(("auto", "cpu", "cuda")), metavar="DEVICE",
                         help="auto | cpu | cuda (auto: CUDA when present, else the CPU)")
JsonOpt = typer.Option(False, "--json", help="print the full result as JSON instead of a summary")


def _resumed_train_config(run_dir: str, given: Optional[Path], fresh: bool) -> tuple[Any, Optional[dict]]:
    """The [train] settings to use: the run's own when it is resumed without --config, else the given ones.

    A resumption with a --config whose settings differ is refused by the training loop, naming the keys.
    """
    from svlight.train.checkpoint import last_checkpoint
    from svlight.train.loop import CONFIG_NAME, RunConfigError, stored_run_config

    stored = None
    if not fresh and last_checkpoint(run_dir).is_file():
        try:
            stored = stored_run_config(run_dir)
        except RunConfigError as exc:
            _fail(str(exc))
    if stored is None or given is not None:
        return _train_config(given).train, stored
    try:
        return config_from_dict({"train": stored["train"]}).train, stored
    except ConfigError as exc:
        _fail(f"{Path(run_dir) / CONFIG_NAME}: {exc}")
        raise  # unreachable: _fail exits


@app.command()
def train(dataset: str = typer.Argument(..., help="a build root or a dataset folder"),
          run_dir: str = typer.Option(..., "--out", help="run folder: checkpoints, metrics log, config.json"),
          config: Optional[Path] = typer.Option(None, "--config", help="TOML whose [train] section is used "
                                                "(a resumed run keeps its own: config.json in the run folder)"),
          pretrained: Optional[str] = typer.Option(None, "--pretrained", help="torchvision densenet121 state dict"),
          real: Optional[str] = typer.Option(None, "--real", help="folder of real unlabeled images (DA loss)"),
          max_steps: Optional[int] = typer.Option(None, "--max-steps", min=0, help="stop after this many steps"),
          device: str = DeviceOpt,
          fresh: bool = typer.Option(False, "--fresh", help="start over, ignoring the run folder's checkpoint"),
          as_json: bool = JsonOpt) -> None:
    """Train the paper's network on a dataset; re-running it resumes the run with the settings it started with."""
    from svlight.train.loop import train as run_train

    _need_path(dataset, "dataset")
    if pretrained:
        _need_path(pretrained, "weights file")
    if real:
        _need_path(real, "folder of real images")
    cfg, stored = _resumed_train_config(run_dir, config, fresh)
    if stored is not None and config is None:
        _log(f"resuming {run_dir} with its own settings ({run_dir}/config.json)")
        if real is None:
            real = stored.get("real_dir") or None
    if max_steps is not None:
        cfg.max_steps = max_steps
    try:
        metrics = run_train(dataset, run_dir, cfg, pretrained=pretrained, real_dir=real, resume=not fresh,
                            device=device, log=_log)
    except (FileNotFoundError, ValueError) as exc:
        _fail(str(exc))
    if as_json:
        out.print_json(json.dumps(metrics, default=float))
        return
    val = metrics.get("val") or {}
    loss = f"train loss {metrics['train'].get('total', float('nan')):.4f}" if metrics.get("train") else "no step run"
    out.print(f"{metrics['steps']} steps (epoch {metrics['epoch']}, batch {metrics['batch']}): {loss}"
              + (f", val loss {val['total']:.4f}" if "total" in val else ", no val split")
              + f"; checkpoint {metrics['checkpoint']}", highlight=False, markup=False)


@app.command()
def evaluate(run_dir: str = typer.Argument(..., help="a training run folder (or one of its checkpoints)"),
             dataset: str = typer.Argument(..., help="a build root or a dataset folder"),
             out_dir: Optional[str] = typer.Option(None, "--out", help="results folder (default RUN/eval)"),
             config: Optional[Path] = typer.Option(None, "--config", help="TOML whose [evaluate] section is used"),
             real: Optional[str] = typer.Option(None, "--real", help="folder of real photographs with probes"),
             device: str = DeviceOpt) -> None:
    """The paper's metrics for the model and the baselines; Markdown/JSON tables and plots."""
    from svlight.evaluate.run import evaluate as run_evaluate

    _need_path(run_dir, "run folder")
    _need_path(dataset, "dataset")
    if real:
        _need_path(real, "folder of real photographs")
    cfg = _train_config(config).evaluate
    run_folder = Path(run_dir) if Path(run_dir).is_dir() else Path(run_dir).parent  # RUN may name a checkpoint
    target = out_dir or str(run_folder / "eval")
    try:
        results = run_evaluate(run_dir, dataset, target, cfg, real_dir=real, device=device, log=_log)
    except (FileNotFoundError, ValueError) as exc:
        _fail(str(exc))
    out.print(f"results written to {target}", highlight=False, markup=False)
    if isinstance(results, dict) and "markdown" in results:
        out.print(results["markdown"], highlight=False, markup=False)


@app.command()
def predict(checkpoint: str = typer.Argument(..., help="a checkpoint file or run folder"),
            image: str = typer.Argument(..., help="EXR/HDR or PNG/JPG image"),
            at: str = typer.Option(..., "--at", help="pixel U,V (from the top-left)"),
            out_png: str = typer.Option("prediction.png", "--out", help="PNG: image with the point + relit sphere"),
            device: str = DeviceOpt, as_json: bool = JsonOpt) -> None:
    """Predict the lighting at one pixel: a one-line summary (or all 36x3 SH with --json) and a relit-sphere PNG."""
    import numpy as np

    from svlight.sh.direction import dominant_direction
    from svlight.train.predict import predict as run_predict

    try:
        u, v = (int(x) for x in at.split(","))
    except ValueError:
        _fail(f"--at must be U,V in pixels, got {at!r}")
    _need_path(checkpoint, "checkpoint or run folder")
    _need_path(image, "image")
    try:
        sh = run_predict(checkpoint, image, u, v, out_png, device=device)
    except (FileNotFoundError, ValueError) as exc:
        _fail(str(exc))
    if as_json:
        out.print_json(json.dumps({"light_sh": [[float(c) for c in row] for row in sh], "png": out_png}))
        return
    # The mean radiance over the sphere is c00 * Y00, Y00 = 1 / (2 sqrt(pi)).
    mean = np.asarray(sh[0], np.float64) / (2.0 * np.sqrt(np.pi))
    d = dominant_direction(np.asarray(sh))
    out.print(f"{image} at ({u}, {v}): mean radiance RGB ({mean[0]:.4g}, {mean[1]:.4g}, {mean[2]:.4g}), "
              f"dominant light direction ({d[0]:+.2f}, {d[1]:+.2f}, {d[2]:+.2f}) in the camera frame "
              f"(x right, y up, z backward); {sh.shape[0]} SH coefficients per channel (--json prints them); "
              f"picture {out_png}", highlight=False, markup=False)


def main() -> None:  # pragma: no cover - console entry
    app()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(app())
