"""lights — one unit per scene variant: normalisation of foreign sources, emitter rescaling, erroneous emitters,
the sky (own or a pool panorama)."""

from __future__ import annotations

import json
from typing import Any, Iterable

import numpy as np

from svlight.pipeline.stage import PlanContext, Stage, UnitContext, UnitSpec
from svlight.pipeline.status import Rejected
from svlight.schemas.render import LIGHTS_FIELDS
from svlight.scenes.record import SceneRecord
from svlight.stages.scene_inputs import load_record


def plan(ctx: PlanContext) -> Iterable[UnitSpec]:
    pool = sorted((r["panorama_id"], r["unit_key"]) for r in ctx.row_dicts("panoramas"))
    for house in sorted(ctx.row_dicts("ingest"), key=lambda r: r["house_id"]):
        for v in range(ctx.config.lights.variants_per_house):
            yield UnitSpec(
                unit_id=f"{house['house_id']}-v{v}",
                inputs=(house["unit_key"], *(k for _, k in pool)),
                params={"house_id": house["house_id"], "ingest_key": house["unit_key"], "variant": v,
                        "pool": [list(p) for p in pool]},
            )


def run(ctx: UnitContext) -> list[dict[str, Any]]:
    from svlight.render.lights import erroneous_emitters, rescale_emitters

    cfg = ctx.config.lights
    record = load_record(ctx, ctx.params["ingest_key"])
    scale = np.asarray(rescale_emitters(record, ctx.rng, *cfg.scale_range), np.float64)
    removed = erroneous_emitters(record) if cfg.remove_erroneous else []
    removed_idx = sorted(i for i, _ in removed)
    scale[removed_idx] = 0.0  # the emitter goes, the floor or wall it was stays
    pool = ctx.params["pool"]
    n_windows = sum(s.is_window for s in record.shapes)
    calibration = _normalise(ctx, record, removed_idx, n_windows, len(pool))
    pano_id, pano_key, rotation = "", "", 0.0
    if calibration["sky"] == "pool":
        pano_id, pano_key = pool[int(ctx.rng.integers(len(pool)))]
        rotation = float(ctx.rng.uniform(0.0, 360.0))
    factor = calibration["factor"]
    scale[[i for i, s in enumerate(record.shapes) if s.is_emitter]] *= factor
    env_scale = 0.0
    if calibration["sky"] == "own":  # the sky is one more light: f times its own e
        env_scale = factor * float(ctx.rng.uniform(*cfg.scale_range))
    calibration.update(environment_scale=env_scale, windows=n_windows, pool=len(pool))
    emitters = [i for i, s in enumerate(record.shapes) if s.is_emitter and i not in set(removed_idx)]
    if not emitters and calibration["sky"] == "none":
        raise Rejected(f"no light left: {len(removed_idx)} erroneous emitter(s) removed, "
                       f"{n_windows} window(s), {len(pool)} panorama(s) in the pool")
    ctx.write_arrays({"emission_scale": scale.astype(np.float32)},
                     {"rotation_deg": rotation, "removed_emitters": removed_idx, "window_scale": cfg.window_scale,
                      "panorama_key": pano_key, "environment_scale": env_scale, "calibration": calibration},
                     item_arrays=())
    s = scale[emitters].astype(np.float32) if emitters else np.zeros(1, np.float32)
    return [{
        "scene_id": ctx.unit_id,
        "house_id": ctx.params["house_id"],
        "variant": int(ctx.params["variant"]),
        "panorama_id": pano_id,
        "panorama_key": pano_key,
        "rotation_deg": rotation,
        "n_emitters": len(emitters),
        "n_removed": len(removed_idx),
        "removed": json.dumps([{"shape": i, "name": record.shapes[i].name, "reason": r} for i, r in removed]),
        "scale_min": float(s.min()),
        "scale_max": float(s.max()),
        "normalisation": float(factor),
        "sky": calibration["sky"],
        "calibration": json.dumps(calibration, sort_keys=True),
    }]


def _normalise(ctx: UnitContext, record: SceneRecord, removed: list[int], n_windows: int,
               pool_size: int) -> dict[str, Any]:
    """The normalisation factor and the sky of this scene, with what the pilot found (procedural: factor 1)."""
    from svlight.render.light_normalisation import (
        Pilot, choose_sky, describe, normalisation_factor, render_pilot, survey)

    cfg = ctx.config.lights
    has_sky = record.environment is not None
    if record.source == "procedural" or not cfg.normalise_foreign:
        # The reference itself: its windows (if any) look onto the pool, as before normalisation existed.
        sky = "pool" if pool_size and n_windows else ("own" if has_sky else "none")
        why = "reference source" if record.source == "procedural" else "lights.normalise_foreign = false"
        return describe(Pilot([]), 1.0, sky, why, 0, 0)
    from svlight.render.variant import activate, choose_variant

    activate(choose_variant(ctx.config.render.variant), ctx.threads)
    # Its own generator: the e draws of ctx.rng stay what they were without normalisation.
    probe = survey(record, np.random.default_rng(ctx.seed("pilot")), cfg.pilot_views)
    sky, why = choose_sky(n_windows=n_windows, has_own_sky=has_sky, openings=probe.openings_fraction,
                          pool_size=pool_size, policy=cfg.source_sky, min_openings=cfg.min_openings_fraction)
    # A pool panorama has its own calibration (window_scale): the factor is the emitters' (and own sky's).
    render_pilot(record, probe, width=cfg.pilot_width, spp=cfg.pilot_spp, seed=ctx.seed("pilot-render"),
                 removed=removed, environment=record.environment if sky == "own" else None)
    factor = normalisation_factor(probe.median_luminance)
    out = describe(probe, factor, sky, why, cfg.pilot_spp, cfg.pilot_width)
    if not probe.poses:
        out["note"] = "no pilot view (no walkable floor, no source viewpoint): factor 1"
    elif factor == 1.0:
        out["note"] = "pilot views are black: factor 1"
    return out


STAGE = Stage(
    name="lights",
    version=3,
    inputs=("ingest", "panoramas"),
    config=("lights",),
    unit="scene variant",
    schema=LIGHTS_FIELDS,
    plan=plan,
    run=run,
    renders=True,
    doc="per-scene normalisation (pilot renders), per-emitter scale e~U[100,500], sky or panorama id and "
        "rotation, removed emitters with reasons",
)
