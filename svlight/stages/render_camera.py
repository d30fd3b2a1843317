"""render_camera — one unit per camera: HDR RGB plus albedo, depth and shading-normal AOVs."""

from __future__ import annotations

import time
from typing import Any, Iterable

import numpy as np

from svlight.mitsuba.integrators import integrator_code_versions
from svlight.pipeline.inputs import row_inputs
from svlight.pipeline.stage import PlanContext, Stage, UnitContext, UnitSpec
from svlight.imaging.tonemap import luminance
from svlight.schemas.render import RENDER_CAMERA_FIELDS
from svlight.stages.scene_inputs import load_scene_inputs, pose_of

FLOAT16_MAX = float(np.finfo(np.float16).max)


def plan(ctx: PlanContext) -> Iterable[UnitSpec]:
    lights = {r["scene_id"]: r for r in ctx.row_dicts("lights")}
    for cam in sorted(ctx.row_dicts("cameras"), key=lambda r: r["image_id"]):
        light = lights.get(cam["scene_id"])
        if light is None:
            continue
        yield UnitSpec(
            unit_id=cam["image_id"],
            inputs={"cameras": cam["unit_key"], "lights": light["unit_key"], "ingest": row_inputs(light).key("ingest")},
            params={"pose": pose_of(cam), "scene_id": cam["scene_id"], "house_id": cam["house_id"]},
        )


def to_half(x: np.ndarray) -> tuple[np.ndarray, int]:
    """float16 for storage (docs/pipeline.md, storage layout), clamping what exceeds its range; returns the clamp count."""
    over = int(np.count_nonzero(x > FLOAT16_MAX))
    return np.minimum(x, FLOAT16_MAX).astype(np.float16), over


def run(ctx: UnitContext) -> list[dict[str, Any]]:
    from svlight.mitsuba.camera_render import render_camera
    from svlight.mitsuba.denoise import denoise, device_for_variant
    from svlight.mitsuba.integrators import resolve_integrator

    cfg = ctx.config.camera_render
    inputs = load_scene_inputs(ctx, {"ingest": ctx.input("ingest"), "lights": ctx.input("lights")})
    t0 = time.perf_counter()
    out = render_camera(inputs.record, ctx.params["pose"], width=cfg.width, height=cfg.height, spp=cfg.spp,
                        seed=ctx.seed("camera"), integrator=cfg.integrator, max_depth=cfg.max_depth,
                        lighting=inputs.lighting, aov_spp=cfg.aov_spp)
    seconds = time.perf_counter() - t0
    arrays = {"albedo": out["albedo"].astype(np.float16)[None], "depth": out["depth"].astype(np.float32)[None],
              "normal": out["normal"].astype(np.float16)[None]}
    denoiser, skipped, denoise_s, raw_clamped = "", "", 0.0, 0
    rgb = out["rgb"]
    if cfg.denoise == "oidn":
        result = denoise(out["rgb"], out["albedo"], out["normal"], device=device_for_variant(ctx.variant),
                         threads=ctx.threads)
        denoiser, skipped, denoise_s = result.denoiser, result.skipped, result.seconds
        if result.rgb is not None:
            rgb = np.maximum(result.rgb, 0.0)  # OIDN can undershoot by ~1e-7 next to black pixels
            if cfg.keep_raw:
                raw, raw_clamped = to_half(out["rgb"])
                arrays["rgb_raw"] = raw[None]
    half, clamped = to_half(rgb)
    arrays["rgb"] = half[None]
    ctx.write_arrays(arrays, {"pose": ctx.params["pose"]})
    return [{
        "image_id": ctx.unit_id, "scene_id": ctx.params["scene_id"], "house_id": ctx.params["house_id"],
        "width": cfg.width, "height": cfg.height, "spp": cfg.spp, "aov_spp": cfg.aov_spp,
        "integrator": resolve_integrator(cfg.integrator, inputs.record, inputs.lighting), "median_luminance": float(np.median(luminance(rgb))),
        "clamped_pixels": clamped + raw_clamped, "denoiser": denoiser if not skipped else "",
        "denoise_skipped": skipped, "raw_stored": "rgb_raw" in arrays, "render_s": seconds, "denoise_s": denoise_s,
    }]


STAGE = Stage(
    name="render_camera",
    version=2,
    inputs=("cameras", "lights"),
    config=("camera_render",),
    unit="camera",
    schema=RENDER_CAMERA_FIELDS,
    plan=plan,
    run=run,
    renders=True,
    code_versions=lambda cslice: integrator_code_versions(cslice["camera_render"]["integrator"]),
    doc="HDR RGB (float16; denoised, raw beside it), albedo, depth and shading normal per camera",
)
