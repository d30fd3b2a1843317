"""The render_probes *stage* (inputs read, scene built, 4 probes rendered, arrays and manifest
committed) against a bare ``mi.render`` of the same scene, sensors, spp and integrator, measured
in one run, stage and bare interleaved (their order alternates per repeat).

    python benchmarks/bench_probe_stage.py [--spp 1024] [--face 64] [--repeats 3] [--breakdown] [--profile]

Prints the median wall and process-CPU seconds per image of both and the pipeline overhead of
each (target ≤ 5% at paper size, 1,024 spp and 64² faces); on a shared machine the CPU figure is
the steadier one (other processes' load stretches wall time, not this process's CPU time). ``--breakdown`` adds the median seconds of each phase of the
stage (read inputs, build scene, depth pass, radiance render, bookkeeping, array writes,
manifest commit); ``--profile`` prints cProfile's top entries of the last stage run.

Measured 2026-12-20 on the shared 2-core machine (load 4–10), figures in docs/render_calibration.md
("Rendering cost"): paper size, 3 repeats, +11.5% wall (per repeat +11.5, −6.1, +15.0: load swings)
and −6.2% CPU; 128 spp, 6×32², 4 repeats, +1.5% wall, −2.8% CPU. The stage's own phases add
~0.55 s per unit (scene build ~0.4 s of it), 0.1% of a paper-size unit.
"""

from __future__ import annotations

import argparse
import contextlib
import cProfile
import io
import os
import pstats
import statistics
import tempfile
import time
from collections import defaultdict
from collections.abc import Callable, Iterator
from typing import Any

import drjit as dr
import mitsuba as mi
import numpy as np

import svlight.mitsuba.probe_render as probe_render_module
import svlight.stages.render_probes as stage_module
from svlight.storage.manifest_io import write_part
from svlight.storage.manifest_query import current_table
from svlight.pipeline.config import preset_config
from svlight.pipeline.execute import UnitTask, rows_to_table
from svlight.pipeline.runner import BuildOptions, run_build
from svlight.pipeline.stage import PlanContext, UnitContext
from svlight.storage.store import Store
from svlight.mitsuba.integrators import integrator_dict, resolve_integrator
from svlight.mitsuba.scene_builder import build_scene
from svlight.mitsuba.sensors import cubemap_sensor, pose_frame
from svlight.stages import render_probes
from svlight.stages.scene_inputs import load_scene_inputs

# The phases --breakdown times: (label, module, function) the stage calls through a module global.
PHASES = (
    ("read inputs", stage_module, "load_scene_inputs"),
    ("build scene", probe_render_module, "build_scene"),
    ("depth pass", probe_render_module, "probe_depths"),
    ("radiance render", probe_render_module, "render_cubemap"),
    ("array writes", Store, "write_arrays"),
)


def _config(spp: int, face: int):
    return preset_config("paper", {
        "scenes": {"n_houses": 1, "procedural": {"n_rooms": 2}},
        "panoramas": {"count": 1, "height": 64, "width": 128},
        "cameras": {"per_room": 1},
        "camera_render": {"width": 64, "height": 48, "spp": 4},
        "probes": {"face_size": face, "spp": spp},
    })


def bare_seconds(ctx: UnitContext, spp: int, face: int) -> tuple[float, float]:
    """mi.render of every probe sensor of one image, scene built once (not timed), like the stage."""
    inputs = load_scene_inputs(ctx, {"ingest": ctx.input("ingest"), "lights": ctx.input("lights")})
    frame = pose_frame(ctx.read_attrs("render_camera", ctx.params["pose_key"])["pose"])
    sensors = [cubemap_sensor(np.asarray(p, float), frame, face, spp, i) for i, (_, p) in enumerate(ctx.params["probes"])]
    # The integrator the stage resolves for this scene (volpath behind glass, else path).
    lighting = inputs.lighting.with_portals(ctx.config.probes.portals)
    name = resolve_integrator(ctx.config.probes.integrator, inputs.record, lighting)
    scene = build_scene(inputs.record, lighting, integrator_dict(name, ctx.config.probes.max_depth), sensors)
    t0, c0 = time.perf_counter(), time.process_time()
    for i in range(len(sensors)):
        img = mi.render(scene, sensor=i, spp=spp, seed=i)
        dr.eval(img)
        np.asarray(img)
    return time.perf_counter() - t0, time.process_time() - c0


@contextlib.contextmanager
def timed_phases(totals: dict[str, float]) -> Iterator[None]:
    """Wrap each of ``PHASES`` so that its seconds add up in ``totals`` (restored on exit)."""
    saved: list[tuple[Any, str, Callable[..., Any]]] = []

    def wrap(label: str, fn: Callable[..., Any]) -> Callable[..., Any]:
        def timed(*args: Any, **kwargs: Any) -> Any:
            t0 = time.perf_counter()
            try:
                return fn(*args, **kwargs)
            finally:
                totals[label] += time.perf_counter() - t0
        return timed

    for label, owner, attr in PHASES:
        fn = getattr(owner, attr)
        saved.append((owner, attr, fn))
        setattr(owner, attr, wrap(label, fn))
    try:
        yield
    finally:
        for owner, attr, fn in saved:
            setattr(owner, attr, fn)


def stage_seconds(ctx: UnitContext, spec: Any, root: str, phases: dict[str, float] | None = None,
                  profile: cProfile.Profile | None = None) -> tuple[float, float]:
    """One render_probes unit as the engine runs it: renderer started, run, arrays and part file committed."""
    totals: dict[str, float] = defaultdict(float)
    with timed_phases(totals) if phases is not None else contextlib.nullcontext():
        if profile is not None:
            profile.enable()
        t0, c0 = time.perf_counter(), time.process_time()
        ctx.start_renderer()  # what the engine does before a rendering stage's run
        rows = render_probes.run(ctx)
        t_run = time.perf_counter()
        task = UnitTask("svlight.stages.registry:STAGES", "render_probes", ctx.key, spec, {}, root)
        write_part(ctx.store, "render_probes", ctx.key, rows_to_table(
            render_probes.STAGE, task, rows, array_path=ctx.array_path, checksums=ctx.checksums,
            duration_s=0.0))
        t1, c1 = time.perf_counter(), time.process_time()
        if profile is not None:
            profile.disable()
    if phases is not None:
        for label, s in totals.items():
            phases[label] = s
        phases["manifest commit"] = t1 - t_run
        phases["bookkeeping (rest)"] = (t_run - t0) - sum(totals.values())
    return t1 - t0, c1 - c0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--spp", type=int, default=1024)
    ap.add_argument("--face", type=int, default=64)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--breakdown", action="store_true", help="median seconds of each phase of the stage")
    ap.add_argument("--profile", action="store_true", help="cProfile top entries of the last stage run")
    args = ap.parse_args()
    load_start = os.getloadavg()[0]
    cfg = _config(args.spp, args.face)
    with tempfile.TemporaryDirectory() as tmp:
        run_build(cfg, tmp, BuildOptions(cluster="sync", until="probe_sampling"))
        store = Store(tmp)
        specs = {s.unit_id: s for s in render_probes.plan(_plan_ctx(cfg, store))}
        stage_s, bare_s = [], []
        phase_s: dict[str, list[float]] = defaultdict(list)
        profile = cProfile.Profile() if args.profile else None
        for rep in range(args.repeats):
            for image_id, spec in specs.items():
                ctx = UnitContext(render_probes.STAGE, f"bench{rep:02d}{image_id}"[:32].ljust(32, "0"), spec, cfg,
                                  store, threads=0)
                last = rep == args.repeats - 1
                phases: dict[str, float] | None = {} if args.breakdown else None
                run_stage = lambda: stage_s.append(stage_seconds(ctx, spec, tmp, phases, profile if last else None))
                run_bare = lambda: bare_s.append(bare_seconds(ctx, args.spp, args.face))
                for step in ((run_stage, run_bare) if rep % 2 == 0 else (run_bare, run_stage)):
                    step()
                for label, s in (phases or {}).items():
                    phase_s[label].append(s)
                (sw, sc), (bw, bc) = stage_s[-1], bare_s[-1]
                print(f"repeat {rep}: stage {sw:.2f} s wall {sc:.2f} s CPU, bare {bw:.2f} s wall {bc:.2f} s CPU: "
                      f"{100 * (sw / bw - 1):+.1f}% wall, {100 * (sc / bc - 1):+.1f}% CPU, "
                      f"load {os.getloadavg()[0]:.1f}", flush=True)
        n_probes = len(next(iter(specs.values())).params["probes"])
        samples = n_probes * 6 * args.face**2 * args.spp
        print(f"render_probes stage vs bare mi.render: {n_probes} probes of 6x{args.face}x{args.face} at {args.spp} spp"
              f" per image, {len(specs)} image(s) x {args.repeats} repeats, interleaved")
        print(f"{'':8}{'wall s/image':>14}{'CPU s/image':>14}{'M samples/s':>14}  (medians)")
        med = {name: [statistics.median(t[k] for t in runs) for k in (0, 1)]
               for name, runs in (("stage", stage_s), ("bare", bare_s))}
        for name, (wall, cpu) in med.items():
            print(f"{name:8}{wall:14.2f}{cpu:14.2f}{samples / wall / 1e6:14.3f}")
        for k, what in ((0, "wall"), (1, "CPU")):
            ratios = " ".join(f"{100 * (s[k] / b[k] - 1):+.1f}%" for s, b in zip(stage_s, bare_s))
            print(f"pipeline overhead, {what}: {100 * (med['stage'][k] / med['bare'][k] - 1):+.1f}% of medians "
                  f"(per repeat {ratios}; target <= 5% at 1024 spp, 64²)")
        print(f"load average {load_start:.1f} at the start, {os.getloadavg()[0]:.1f} at the end ({os.cpu_count()} CPUs)")
        if args.breakdown:
            print(f"stage phases (median wall s/image; bare render {med['bare'][0]:.3f} s):")
            for label, values in phase_s.items():
                print(f"  {label:20}{statistics.median(values):10.3f}")
        if profile is not None:
            out = io.StringIO()
            pstats.Stats(profile, stream=out).sort_stats("cumulative").print_stats(30)
            print(out.getvalue())


def _plan_ctx(cfg, store: Store) -> PlanContext:
    def upstream(name: str):
        return current_table(store, name)

    return PlanContext(cfg, store, upstream)


if __name__ == "__main__":
    main()
