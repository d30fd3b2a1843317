"""filter — one unit per probe: keep it, or reject it as dark / behind a surface (paper §3.2)."""

from __future__ import annotations

from typing import Any, Iterable

from svlight.geometry.cubemap import mean_intensity
from svlight.pipeline.stage import PlanContext, Stage, UnitContext, UnitSpec
from svlight.pipeline.status import Rejected
from svlight.schemas.render import FILTER_FIELDS


def plan(ctx: PlanContext) -> Iterable[UnitSpec]:
    for r in sorted(ctx.row_dicts("render_probes"), key=lambda r: r["probe_id"]):
        yield UnitSpec(unit_id=r["probe_id"], inputs=(r["unit_key"],),
                       params={"image_id": r["image_id"], "key": r["unit_key"], "index": r["index"]})


def run(ctx: UnitContext) -> list[dict[str, Any]]:
    threshold = ctx.config.filter.min_mean_intensity
    light = ctx.read_arrays("render_probes", ctx.params["key"], ["light"])["light"][ctx.params["index"]]
    m = mean_intensity(light)
    if m < threshold:
        raise Rejected(f"dark / behind a surface: mean intensity {m:.4g} < {threshold:g}")
    return [{"probe_id": ctx.unit_id, "image_id": ctx.params["image_id"], "mean_intensity": m,
             "threshold": threshold}]


STAGE = Stage(
    name="filter",
    version=1,
    inputs=("render_probes",),
    config=("filter",),
    unit="probe",
    schema=FILTER_FIELDS,
    plan=plan,
    run=run,
    doc="kept / rejected (dark, behind a surface) per probe",
)
