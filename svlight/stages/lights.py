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
                inputs={"ingest": house["unit_key"], "panoramas": [k for _, k in pool]},
                params={"house_id": house["house_id"], "variant": v,
                        "pool": [list(p) for p in pool]},
            )


def run(ctx: UnitContext) -> list[dict[str, Any]]:
    from svlight.lighting.emitter_scales import erroneous_emitters, rescale_emitters
    from svlight.lighting.value import window_sky_scale

    cfg = ctx.config.lights
    record = load_record(ctx, ctx.input("ingest"))
    scale = np.asarray(rescale_emitters(record, ctx.rng, *cfg.scale_range), np.float64)
    removed = erroneous_emitters(record) if cfg.remove_erroneous else []
    removed_idx = sorted(i for i, _ in removed)
    scale[removed_idx] = 0.0  # the emitter goes, the floor or wall it was stays
    pool = ctx.params["pool"]
    n_windows = sum(s.is_window for s in record.shapes)
    calibration = _normalise(ctx, record, removed_idx, n_windows, pool)
    pano_id, pano_key, rotation = calibration.pop("panorama", ("", "", 0.0))
    factor = calibration["factor"]
    scale[[i for i, s in enumerate(record.shapes) if s.is_emitter]] *= factor
    # The panorama through windows/openings is measured by the pilot too, so it takes the factor as well.
    window_scale = window_sky_scale(cfg.window_scale, factor)
    env_scale = 0.0
    if calibration["sky"] == "own":  # the sky is one more light: f times its own e
        env_scale = factor * float(ctx.rng.uniform(*cfg.scale_range))
    calibration.update(environment_scale=env_scale, windows=n_windows, pool=len(pool))
    emitters = [i for i, s in enumerate(record.shapes) if s.is_emitter and i not in set(removed_idx)]
    if not emitters and calibration["sky"] == "none":
        raise Rejected(f"no light left: {len(removed_idx)} erroneous emitter(s) removed, "
                       f"{n_windows} window(s), {len(pool)} panorama(s) in the pool")
    # The layout svlight.lighting.value.lighting_from_unit reads back into the renders' Lighting.
    ctx.write_arrays({"emission_scale": scale.astype(np.float32)},
                     {"rotation_deg": rotation, "removed_emitters": removed_idx, "window_scale": window_scale,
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
               pool: list[list[str]]) -> dict[str, Any]:
    """The normalisation factor and the sky of this scene, with what the pilot found (procedural: factor 1).

    When the sky is a pool panorama, ``"panorama"`` holds ``(id, key, rotation)``, drawn from ``ctx.rng``
    (the e draws come first, so they stay what they were without normalisation).
    """
    from svlight.lighting.normalisation import (
        REFERENCE_E, Pilot, choose_sky, describe, normalisation_factor, pilot_lighting, render_pilot, survey)
    from svlight.lighting.value import own_sky, pool_sky, window_sky_scale

    cfg = ctx.config.lights
    has_sky = record.environment is not None

    def draw_panorama() -> tuple[str, str, float]:
        pano_id, pano_key = pool[int(ctx.rng.integers(len(pool)))]
        return pano_id, pano_key, float(ctx.rng.uniform(0.0, 360.0))

    if record.source == "procedural" or not cfg.normalise_foreign:
        # The reference itself: its windows (if any) look onto the pool, as before normalisation existed.
        sky = "pool" if pool and n_windows else ("own" if has_sky else "none")
        why = "reference source" if record.source == "procedural" else "lights.normalise_foreign = false"
        out = describe(Pilot([]), 1.0, sky, why, 0, 0)
        if sky == "pool":
            out["panorama"] = draw_panorama()
        return out

    # Its own generator: the e draws of ctx.rng stay what they were without normalisation.
    cams = ctx.config.cameras
    probe = survey(record, np.random.default_rng(ctx.seed("pilot")), cfg.pilot_views,
                   rules=_floor_rules(ctx, record), height_range=tuple(cams.height_m),
                   pitch_range=tuple(cams.pitch_deg), fov_range=tuple(cams.fov_deg),
                   min_hit_fraction=cams.min_hit_fraction,
                   max_single_surface_fraction=cams.max_single_surface_fraction)
    sky, why = choose_sky(n_windows=n_windows, has_own_sky=has_sky, openings=probe.openings_fraction,
                          pool_size=len(pool), policy=cfg.source_sky, min_openings=cfg.min_openings_fraction)
    # The pilot sees the scene with its final sky: the own sky at scale 1, or the drawn pool panorama at
    # window_scale relative to emitters at the reference e; the one factor then scales emitters and sky.
    environment, panorama = None, None
    if sky == "own":
        environment = own_sky(record)
    elif sky == "pool":
        panorama = draw_panorama()
        latlong = ctx.read_arrays("panoramas", panorama[1], ["latlong"])["latlong"]
        environment = pool_sky(panorama[1], latlong, panorama[2],
                               window_sky_scale(cfg.window_scale, emitters_at=REFERENCE_E))
    render_pilot(record, probe, pilot_lighting(removed, environment), width=cfg.pilot_width, spp=cfg.pilot_spp,
                 seed=ctx.seed("pilot-render"))
    factor = normalisation_factor(probe.median_luminance)
    out = describe(probe, factor, sky, why, cfg.pilot_spp, cfg.pilot_width)
    if panorama is not None:
        out["panorama"] = panorama
    if not probe.poses:
        out["note"] = "no pilot view (no walkable floor, no source viewpoint inside): factor 1"
    elif factor == 1.0:
        out["note"] = "pilot views are black: factor 1"
    return out


def _floor_rules(ctx: UnitContext, record: SceneRecord):
    """The cameras stage's floor rules, scaled to this scene, so the pilot looks from where cameras will."""
    from svlight.placement.floor import scaled_floor_rules

    c = ctx.config.cameras
    return scaled_floor_rules(record.bbox(), min_headroom=c.min_headroom_m, min_wall_distance=c.min_wall_distance,
                              min_room_area=c.min_room_area_m2, min_inside=c.min_inside_fraction)


STAGE = Stage(
    name="lights",
    version=4,
    inputs=("ingest", "panoramas"),
    # The pilot looks from where the cameras stage will: its floor rules and heights are inputs too.
    config=("lights", "cameras.height_m", "cameras.pitch_deg", "cameras.fov_deg", "cameras.min_hit_fraction",
            "cameras.max_single_surface_fraction", "cameras.min_headroom_m", "cameras.min_wall_distance",
            "cameras.min_room_area_m2", "cameras.min_inside_fraction"),
    unit="scene variant",
    schema=LIGHTS_FIELDS,
    plan=plan,
    run=run,
    renders=True,
    doc="per-scene normalisation (pilot renders), per-emitter scale e~U[100,500], sky or panorama id and "
        "rotation, removed emitters with reasons",
)
