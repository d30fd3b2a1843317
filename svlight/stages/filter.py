"""filter — one unit per probe: keep it, or reject it as enclosed (its depth cubemap is within a few cm all
round: inside an object) or dark / behind a surface (paper §3.2)."""

from __future__ import annotations

from typing import Any, Iterable

import numpy as np

from svlight.geometry.cubemap import mean_intensity, texel_solid_angles
from svlight.pipeline.stage import PlanContext, Stage, UnitContext, UnitSpec
from svlight.pipeline.status import Rejected
from svlight.schemas.render import FILTER_FIELDS


def plan(ctx: PlanContext) -> Iterable[UnitSpec]:
    for r in sorted(ctx.row_dicts("render_probes"), key=lambda r: r["probe_id"]):
        yield UnitSpec(unit_id=r["probe_id"], inputs={"render_probes": r["unit_key"]},
                       params={"image_id": r["image_id"], "key": r["unit_key"], "index": r["index"]})


ENCLOSED_SHARE = 0.95


def near_share(depth: np.ndarray, distance: float) -> float:
    """Solid-angle share of a depth cubemap ``[6, N, N]`` nearer than ``distance`` metres."""
    d = np.asarray(depth, np.float64)
    w = texel_solid_angles(d.shape[-1])
    return float((w * (d < distance)).sum() / w.sum())


def run(ctx: UnitContext) -> list[dict[str, Any]]:
    cfg = ctx.config.filter
    threshold = cfg.min_mean_intensity
    arrays = ctx.read_arrays("render_probes", ctx.params["key"], ["light", "depth"])
    light, depth = arrays["light"][ctx.params["index"]], arrays["depth"][ctx.params["index"]]
    if cfg.enclosed_m > 0.0:
        near = near_share(depth, cfg.enclosed_m)
        if near >= ENCLOSED_SHARE:
            raise Rejected(f"enclosed: {near:.0%} of the depth cubemap nearer than {cfg.enclosed_m:g} m "
                           f"(>= {ENCLOSED_SHARE:.0%})")
    m = mean_intensity(light)
    if m < threshold:
        raise Rejected(f"dark / behind a surface: mean intensity {m:.4g} < {threshold:g}")
    return [{"probe_id": ctx.unit_id, "image_id": ctx.params["image_id"], "mean_intensity": m,
             "threshold": threshold}]


STAGE = Stage(
    name="filter",
    version=2,
    inputs=("render_probes",),
    config=("filter",),
    unit="probe",
    schema=FILTER_FIELDS,
    plan=plan,
    run=run,
    doc="kept / rejected (enclosed by its depth cubemap, dark / behind a surface) per probe",
)
