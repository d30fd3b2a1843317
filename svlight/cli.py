"""The command line (typer): the only place that parses argv."""

from __future__ import annotations

import contextlib
import json
import signal
import sys
import threading
from pathlib import Path
from typing import Optional

import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from svlight.pipeline.config import ConfigError, load_config, preset_config
from svlight.pipeline.config_schema import Config
from svlight.pipeline.errors import EXIT_ENVIRONMENT, EnvironmentFault
from svlight.pipeline.faults import environment_fault
from svlight.pipeline.runner import BuildError, BuildOptions, BuildReport, run_build
from svlight.pipeline.store import Store
from svlight.scenes.record import SceneError

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="svlight: spatially-varying indoor lighting datasets (Garon et al. 2019).")
err = Console(stderr=True)
out = Console()

WorkersOpt = typer.Option(None, "--workers", help="worker processes (0 = run in this process)")
SchedulerOpt = typer.Option(None, "--scheduler", help="address of a running dask scheduler to join")
ClusterOpt = typer.Option(None, "--cluster", help="local | threads | sync | slurm | pbs (overrides [cluster].kind)")
OnlyOpt = typer.Option(None, "--only", help="run just this stage (its inputs must be built)")
UntilOpt = typer.Option(None, "--until", help="run the stages up to and including this one")
RetryOpt = typer.Option(False, "--retry-failed", help="re-run units recorded as failed")


def _fail(message: str, code: int = 2) -> None:
    err.print(f"[red]error:[/red] {escape(message)}", highlight=False, soft_wrap=True)
    raise typer.Exit(code)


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
    except (BuildError, ConfigError, SceneError) as exc:
        _fail(str(exc))
    except OSError as exc:
        fault = environment_fault(exc, root)
        _fail(str(fault) if fault else f"{exc.strerror or exc} at {exc.filename or root}: check it and re-run",
              EXIT_ENVIRONMENT)
    finally:
        if main:
            signal.signal(signal.SIGTERM, previous)


def _build(config: Config, out_root: str, only, until, workers, scheduler, cluster, retry_failed) -> None:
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
    """Per stage: ok / rejected / failed / pending units, read from manifests and plans only."""
    from svlight.data_manifests.query import build_status, failures, rejections

    store = Store(root)
    stages = build_status(store)
    if not stages:
        _fail(f"{root}: no build found (no manifests or plans)")
    if as_json:
        doc = {s.stage: {**s.as_dict(), "rejections": dict(rejections(store, s.stage))} for s in stages}
        if show_failures:
            for s in stages:
                doc[s.stage]["failures"] = failures(store, s.stage)
        out.print_json(json.dumps(doc))
        return
    table = Table(title=f"status: {root}")
    for col in ("stage", "planned", "ok", "rejected", "failed", "pending", "items ok", "stale"):
        table.add_column(col, justify="left" if col == "stage" else "right")
    for s in stages:
        u = s.units
        table.add_row(s.stage, "-" if s.planned is None else str(s.planned), str(u.get("ok", 0)),
                      str(u.get("rejected", 0)), str(u.get("failed", 0)), str(u.get("pending", 0)),
                      str(s.items.get("ok", 0)), str(s.stale))
    out.print(table)
    for s in stages:
        for reason, n in rejections(store, s.stage, grouped=True).most_common(5):
            out.print(f"  {s.stage} rejected x{n}: {escape(str(reason))}", highlight=False)
        if show_failures or s.units.get("failed"):
            for f in failures(store, s.stage)[:20]:
                out.print(f"  [red]{s.stage} {escape(f['unit_id'])}[/red]: {f['error_class']}: {escape(str(f['error_message']))}",
                          highlight=False, soft_wrap=True)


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

    with _engine_errors(root):
        report = run_gc(Store(root), stale=stale, dry_run=dry_run)
    for r in report.removed:
        out.print(("would remove " if dry_run else "removed ") + r, highlight=False, markup=False)
    out.print(f"{len(report.removed)} item(s) {'to remove' if dry_run else 'removed'}")


@app.command()
def compact(root: str = typer.Argument(..., help="build root")) -> None:
    """Merge each stage's manifest part files into one Parquet file."""
    from svlight.data_manifests.io import compact as run_compact
    from svlight.data_manifests.io import stage_names_on_disk
    from svlight.pipeline.lock import BuildLock

    store = Store(root)
    with _engine_errors(root), BuildLock(store, "compact", say=err.print):
        for stage in stage_names_on_disk(store):
            n = run_compact(store, stage)
            out.print(f"{stage}: merged {n} part file(s)")


@app.command()
def report(root: str = typer.Argument(..., help="build root"),
           out_dir: Path = typer.Option(..., "--out", help="folder for index.html and its PNGs"),
           images: int = typer.Option(8, "--images", min=0, help="camera images to show (a seeded sample)")) -> None:
    """Write the visual QA report of a build: contact sheets, histograms and tables in one HTML page."""
    from svlight.report import ReportError, write_report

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

    try:
        path = write_probe_preview(root, probe, str(out_png or f"{probe}.png"))
    except ReportError as exc:
        _fail(str(exc))
    typer.echo(path)


@app.command()
def export(root: str = typer.Argument(..., help="a build root or a dataset folder"),
           fmt: str = typer.Option(..., "--format", help="exr-cube | exr-latlong | skylibs-cross"),
           out_dir: Path = typer.Option(..., "--out", help="folder for the EXR files and export.json"),
           split: Optional[str] = typer.Option(None, "--split", help="train | val (default: both)"),
           limit: Optional[int] = typer.Option(None, "--limit", help="at most this many probes per split")) -> None:
    """Write probes (light RGB, depth Z) and their camera images as EXR files third-party tools open."""
    from svlight.export.dataset import export_dataset

    try:
        doc = export_dataset(root, fmt, str(out_dir), split=split, limit=limit,
                             log=lambda line: err.print(line, markup=False, highlight=False))
    except (OSError, ValueError) as exc:  # no dataset, an unwritable --out, a bad option value
        _fail(str(exc))
    out.print(f"{len(doc['files'])} file(s) written to {out_dir}", highlight=False)


def _train_config(config: Optional[Path]) -> Config:
    try:
        return load_config(config) if config else preset_config("paper")
    except ConfigError as exc:
        _fail(str(exc))
        raise  # unreachable: _fail exits


@app.command()
def train(dataset: str = typer.Argument(..., help="a build root or a dataset folder"),
          run_dir: str = typer.Option(..., "--out", help="run folder: checkpoints, metrics log"),
          config: Optional[Path] = typer.Option(None, "--config", help="TOML whose [train] section is used"),
          pretrained: Optional[str] = typer.Option(None, "--pretrained", help="torchvision densenet121 state dict"),
          real: Optional[str] = typer.Option(None, "--real", help="folder of real unlabeled images (DA loss)"),
          max_steps: Optional[int] = typer.Option(None, "--max-steps", help="stop after this many steps"),
          device: str = typer.Option("auto", "--device", help="auto | cpu | cuda"),
          fresh: bool = typer.Option(False, "--fresh", help="ignore an existing checkpoint in the run folder")) -> None:
    """Train the paper's network on a dataset (resumes from the run folder's checkpoint)."""
    from svlight.train.loop import train as run_train

    cfg = _train_config(config).train
    if max_steps is not None:
        cfg.max_steps = max_steps
    try:
        metrics = run_train(dataset, run_dir, cfg, pretrained=pretrained, real_dir=real, resume=not fresh,
                            device=device, log=err.print)
    except (FileNotFoundError, ValueError) as exc:
        _fail(str(exc))
    out.print_json(json.dumps(metrics, default=float))


@app.command()
def evaluate(run_dir: str = typer.Argument(..., help="a training run folder"),
             dataset: str = typer.Argument(..., help="a build root or a dataset folder"),
             out_dir: Optional[str] = typer.Option(None, "--out", help="results folder (default RUN/eval)"),
             config: Optional[Path] = typer.Option(None, "--config", help="TOML whose [evaluate] section is used"),
             real: Optional[str] = typer.Option(None, "--real", help="folder of real photographs with probes"),
             device: str = typer.Option("auto", "--device", help="auto | cpu | cuda")) -> None:
    """The paper's metrics for the model and the baselines; Markdown/JSON tables and plots."""
    from svlight.evaluate.run import evaluate as run_evaluate

    cfg = _train_config(config).evaluate
    target = out_dir or str(Path(run_dir) / "eval")
    try:
        results = run_evaluate(run_dir, dataset, target, cfg, real_dir=real, device=device, log=err.print)
    except (FileNotFoundError, ValueError) as exc:
        _fail(str(exc))
    out.print(f"results written to {target}", highlight=False)
    if isinstance(results, dict) and "markdown" in results:
        out.print(results["markdown"], highlight=False)


@app.command()
def predict(checkpoint: str = typer.Argument(..., help="a checkpoint file or run folder"),
            image: str = typer.Argument(..., help="EXR/HDR or PNG/JPG image"),
            at: str = typer.Option(..., "--at", help="pixel U,V (from the top-left)"),
            out_png: str = typer.Option("prediction.png", "--out", help="PNG: image with the point + relit sphere"),
            device: str = typer.Option("auto", "--device")) -> None:
    """Predict the lighting at one pixel: print its SH and write a relit-sphere PNG."""
    from svlight.train.predict import predict as run_predict

    try:
        u, v = (int(x) for x in at.split(","))
    except ValueError:
        _fail(f"--at must be U,V in pixels, got {at!r}")
    try:
        sh = run_predict(checkpoint, image, u, v, out_png, device=device)
    except (FileNotFoundError, ValueError) as exc:
        _fail(str(exc))
    out.print_json(json.dumps({"light_sh": [[float(c) for c in row] for row in sh], "png": out_png}))


def main() -> None:  # pragma: no cover - console entry
    app()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(app())
