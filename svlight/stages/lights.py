"""lights — one unit per scene variant: emitter rescaling, erroneous emitters, the window panorama."""

from __future__ import annotations

import json
from typing import Any, Iterable

import numpy as np

from svlight.pipeline.stage import PlanContext, Stage, UnitContext, UnitSpec
from svlight.pipeline.status import Rejected
from svlight.schemas.render import LIGHTS_FIELDS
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
    scale = np.asarray(rescale_emitters(record, ctx.rng, *cfg.scale_range), np.float32)
    removed = erroneous_emitters(record) if cfg.remove_erroneous else []
    removed_idx = sorted(i for i, _ in removed)
    scale[removed_idx] = 0.0  # the emitter goes, the floor or wall it was stays
    pool = ctx.params["pool"]
    pano_id, pano_key, rotation = "", "", 0.0
    n_windows = sum(s.is_window for s in record.shapes)
    if pool and n_windows:
        pano_id, pano_key = pool[int(ctx.rng.integers(len(pool)))]
        rotation = float(ctx.rng.uniform(0.0, 360.0))
    emitters = [i for i, s in enumerate(record.shapes) if s.is_emitter and i not in set(removed_idx)]
    if not emitters and not pano_key and record.environment is None:
        raise Rejected(f"no light left: {len(removed_idx)} erroneous emitter(s) removed, "
                       f"{n_windows} window(s), {len(pool)} panorama(s) in the pool")
    ctx.write_arrays({"emission_scale": scale},
                     {"rotation_deg": rotation, "removed_emitters": removed_idx, "window_scale": cfg.window_scale,
                      "panorama_key": pano_key},
                     item_arrays=())
    s = scale[emitters] if emitters else np.zeros(1, np.float32)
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
    }]


STAGE = Stage(
    name="lights",
    version=2,
    inputs=("ingest", "panoramas"),
    config=("lights",),
    unit="scene variant",
    schema=LIGHTS_FIELDS,
    plan=plan,
    run=run,
    doc="per-emitter scale e~U[100,500], panorama id and rotation, removed emitters with reasons",
)
