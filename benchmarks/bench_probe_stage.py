"""The render_probes *stage* (inputs read, scene built, 4 probes rendered, arrays and manifest
committed) against a bare ``mi.render`` of the same scene, sensors and spp, measured in one run.

    python benchmarks/bench_probe_stage.py [--spp 256] [--face 64] [--repeats 3]

Prints the median seconds per image of both and the pipeline overhead (target ≤ 10% at 256 spp).
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time

import drjit as dr
import mitsuba as mi
import numpy as np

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


def _config(spp: int, face: int):
    return preset_config("paper", {
        "scenes": {"n_houses": 1, "procedural": {"n_rooms": 2}},
        "panoramas": {"count": 1, "height": 64, "width": 128},
        "cameras": {"per_room": 1},
        "camera_render": {"width": 64, "height": 48, "spp": 4},
        "probes": {"face_size": face, "spp": spp},
    })


def bare_seconds(ctx: UnitContext, spp: int, face: int) -> float:
    """mi.render of every probe sensor of one image, scene built once (not timed), like the stage."""
    inputs = load_scene_inputs(ctx, ctx.params["keys"])
    frame = pose_frame(ctx.read_attrs("render_camera", ctx.params["pose_key"])["pose"])
    sensors = [cubemap_sensor(np.asarray(p, float), frame, face, spp, i) for i, (_, p) in enumerate(ctx.params["probes"])]
    # The integrator the stage resolves for this scene (volpath behind glass, else path).
    lighting = inputs.lighting.with_portals(ctx.config.probes.portals)
    name = resolve_integrator(ctx.config.probes.integrator, inputs.record, lighting)
    scene = build_scene(inputs.record, lighting, integrator_dict(name, ctx.config.probes.max_depth), sensors)
    t0 = time.perf_counter()
    for i in range(len(sensors)):
        img = mi.render(scene, sensor=i, spp=spp, seed=i)
        dr.eval(img)
        np.asarray(img)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--spp", type=int, default=256)
    ap.add_argument("--face", type=int, default=64)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    cfg = _config(args.spp, args.face)
    with tempfile.TemporaryDirectory() as tmp:
        run_build(cfg, tmp, BuildOptions(cluster="sync", until="probe_sampling"))
        store = Store(tmp)
        specs = {s.unit_id: s for s in render_probes.plan(_plan_ctx(cfg, store))}
        stage_s, bare_s = [], []
        for rep in range(args.repeats):
            for image_id, spec in specs.items():
                ctx = UnitContext(render_probes.STAGE, f"bench{rep:02d}{image_id}"[:32].ljust(32, "0"), spec, cfg,
                                  store, threads=0)
                t0 = time.perf_counter()
                ctx.start_renderer()  # what the engine does before a rendering stage's run
                rows = render_probes.run(ctx)
                task = UnitTask("svlight.stages.registry:STAGES", "render_probes", ctx.key, spec, {}, tmp)
                write_part(store, "render_probes", ctx.key, rows_to_table(
                    render_probes.STAGE, task, rows, array_path=ctx.array_path, checksums=ctx.checksums,
                    duration_s=0.0))
                stage_s.append(time.perf_counter() - t0)
                bare_s.append(bare_seconds(ctx, args.spp, args.face))
        n_probes = len(next(iter(specs.values())).params["probes"])
        samples = n_probes * 6 * args.face**2 * args.spp
        st, ba = statistics.median(stage_s), statistics.median(bare_s)
        print(f"render_probes stage vs bare mi.render: {n_probes} probes of 6x{args.face}x{args.face} at {args.spp} spp"
              f" per image, {len(specs)} image(s) x {args.repeats} repeats")
        print(f"{'':8}{'median s/image':>16}{'M samples/s':>14}")
        print(f"{'stage':8}{st:16.2f}{samples / st / 1e6:14.3f}")
        print(f"{'bare':8}{ba:16.2f}{samples / ba / 1e6:14.3f}")
        print(f"pipeline overhead: {100 * (st / ba - 1):+.1f}% (target <= 10%)")


def _plan_ctx(cfg, store: Store) -> PlanContext:
    def upstream(name: str):
        return current_table(store, name)

    return PlanContext(cfg, store, upstream)


if __name__ == "__main__":
    main()
