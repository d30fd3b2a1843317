"""render_probes — one unit per image: its probes' light cubemaps (RGB) and depth cubemaps."""

from __future__ import annotations

import time
from collections import defaultdict
from typing import Any, Iterable

import numpy as np

from svlight.geometry.cubemap import mean_intensity
from svlight.mitsuba.integrators import integrator_code_versions
from svlight.pipeline.inputs import row_inputs
from svlight.pipeline.stage import PlanContext, Stage, UnitContext, UnitSpec
from svlight.schemas.render import RENDER_PROBES_FIELDS
from svlight.stages.scene_inputs import load_scene_inputs


def plan(ctx: PlanContext) -> Iterable[UnitSpec]:
    images = {r["image_id"]: r for r in ctx.row_dicts("render_camera")}
    by_image: dict[str, list[dict[str, Any]]] = defaultdict(list)
    for r in ctx.row_dicts("probe_sampling"):
        by_image[r["image_id"]].append(r)
    for image_id in sorted(by_image):
        img = images.get(image_id)
        if img is None:
            continue
        probes = sorted(by_image[image_id], key=lambda r: r["quadrant"])
        upstream = row_inputs(img)
        yield UnitSpec(
            unit_id=image_id,
            inputs={"probe_sampling": probes[0]["unit_key"], "lights": upstream.key("lights"),
                    "ingest": upstream.key("ingest")},
            # The camera image keys this unit through its probe_sampling unit; its pose is read from it.
            params={"probes": [[p["probe_id"], list(p["position"])] for p in probes], "pose_key": img["unit_key"]},
        )


def run(ctx: UnitContext) -> list[dict[str, Any]]:
    from svlight.mitsuba.probe_render import render_probes, render_probes_adaptive
    from svlight.mitsuba.integrators import resolve_integrator
    from svlight.mitsuba.sensors import pose_frame
    from svlight.sh.convergence import StopRule

    cfg = ctx.config.probes
    inputs = load_scene_inputs(ctx, {"ingest": ctx.input("ingest"), "lights": ctx.input("lights")})
    pose = ctx.read_attrs("render_camera", ctx.params["pose_key"])["pose"]
    frame = pose_frame(pose)  # probe axes = camera axes (translation only)
    probes = [(np.asarray(pos, np.float64), frame) for _, pos in ctx.params["probes"]]
    seeds = [ctx.seed("probe", pid) for pid, _ in ctx.params["probes"]]
    scene_args = dict(n=cfg.face_size, seed=seeds, integrator=cfg.integrator, max_depth=cfg.max_depth,
                      far=cfg.far_m, lighting=inputs.lighting.with_portals(cfg.portals))
    t0 = time.perf_counter()
    if cfg.sampling == "adaptive":
        rule = StopRule(round_spp=cfg.round_spp, min_rounds=cfg.min_rounds, max_spp=cfg.max_spp,
                        tol_l2=cfg.tol_l2, tol_l5=cfg.tol_l5, confidence=cfg.confidence)
        adaptive = render_probes_adaptive(inputs.record, probes, rule, **scene_args)
        out = [(a.light, depth) for a, depth in adaptive]
        stats = [(a.spp, a.error_l2, a.error_l5, a.converged, a.heavy_tail) for a, _ in adaptive]
    else:
        out = render_probes(inputs.record, probes, spp=cfg.spp, **scene_args)
        stats = [(cfg.spp, None, None, True, None)] * len(out)  # no error estimate at a fixed spp (null)
    seconds = (time.perf_counter() - t0) / max(1, len(probes))
    light = np.stack([o[0] for o in out]).astype(np.float32)
    depth = np.stack([o[1] for o in out]).astype(np.float32)
    for name, arr in (("light", light), ("depth", depth)):
        if not np.all(np.isfinite(arr)):
            raise FloatingPointError(f"NaN/Inf in probe {name} cubemap of image {ctx.unit_id}")
    ctx.write_arrays({"light": light, "depth": depth})
    integrator = resolve_integrator(cfg.integrator, inputs.record, inputs.lighting)  # once: it walks every shape
    rows = []
    for i, (pid, _) in enumerate(ctx.params["probes"]):
        spp, err_l2, err_l5, converged, heavy_tail = stats[i]
        rows.append({
            "item_id": pid, "probe_id": pid, "image_id": ctx.unit_id, "index": i, "face_size": cfg.face_size,
            "spp": spp, "sampling": cfg.sampling, "sh_error_l2": err_l2, "sh_error_l5": err_l5,
            "converged": converged, "heavy_tail": heavy_tail, "integrator": integrator,
            "mean_intensity": mean_intensity(light[i]),
            "depth_min": float(depth[i].min()), "far_fraction": float(np.mean(depth[i] >= cfg.far_m)),
            "render_s": seconds,
        })
    return rows


STAGE = Stage(
    name="render_probes",
    version=3,  # 3: heavy-tail flag, adaptive stop rule not fooled by a dominant round
    inputs=("probe_sampling", "render_camera", "lights"),
    config=("probes",),
    unit="image (its probes)",
    schema=RENDER_PROBES_FIELDS,
    plan=plan,
    run=run,
    renders=True,
    code_versions=lambda cslice: integrator_code_versions(cslice["probes"]["integrator"]),
    doc="light cubemaps 6xNxNx3 and depth cubemaps 6xNxN (float32) per probe",
)
