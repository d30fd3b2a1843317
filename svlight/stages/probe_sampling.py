"""probe_sampling — one unit per image: one probe per quadrant (paper §3.2)."""

from __future__ import annotations

from typing import Any, Iterable

from svlight.pipeline.stage import PlanContext, Stage, UnitContext, UnitSpec
from svlight.schemas.render import PROBE_SAMPLING_FIELDS
from svlight.stages.scene_inputs import load_record


def plan(ctx: PlanContext) -> Iterable[UnitSpec]:
    cams = {r["image_id"]: r for r in ctx.row_dicts("cameras")}
    for img in sorted(ctx.row_dicts("render_camera"), key=lambda r: r["image_id"]):
        cam = cams.get(img["image_id"])
        if cam is None:
            continue
        keys = dict(zip(("cameras", "lights", "ingest"), img["input_keys"]))
        yield UnitSpec(
            unit_id=img["image_id"],
            inputs=(img["unit_key"], cam["unit_key"]),
            params={"pose": {"origin": list(cam["origin"]), "target": list(cam["target"]), "up": list(cam["up"]),
                             "fov_deg": float(cam["fov_deg"])},
                    "width": img["width"], "height": img["height"], "keys": keys},
        )


def run(ctx: UnitContext) -> list[dict[str, Any]]:
    from svlight.render.probe_sampling import sample_probes
    from svlight.render.scene_builder import build_scene
    from svlight.render.variant import activate, choose_variant

    cfg = ctx.config.probe_sampling
    activate(choose_variant(ctx.config.render.variant), ctx.threads)
    record = load_record(ctx, ctx.params["keys"]["ingest"])
    scene = build_scene(record)
    samples = sample_probes(scene, ctx.params["pose"], int(ctx.params["width"]), int(ctx.params["height"]),
                            ctx.rng, border=cfg.border, offset=cfg.offset_m, max_tries=cfg.max_tries,
                            labels=[s.label for s in record.shapes])
    rows = []
    for s in samples:
        probe_id = f"{ctx.unit_id}-q{s.quadrant}"
        row: dict[str, Any] = {"item_id": probe_id, "probe_id": probe_id, "image_id": ctx.unit_id,
                               "quadrant": s.quadrant, "tries": s.tries, "status": s.status, "reason": s.reason}
        if s.status == "ok":
            row.update(u=int(s.pixel[0]), v=int(s.pixel[1]), u_norm=float(s.pixel_norm[0]),
                       v_norm=float(s.pixel_norm[1]), hit_point=[float(x) for x in s.hit_point],
                       normal=[float(x) for x in s.normal], position=[float(x) for x in s.position],
                       hit_label=s.label)
        rows.append(row)
    return rows


STAGE = Stage(
    name="probe_sampling",
    version=1,
    inputs=("render_camera", "cameras"),
    config=("probe_sampling",),
    unit="image",
    schema=PROBE_SAMPLING_FIELDS,
    plan=plan,
    run=run,
    renders=True,
    doc="4 probe records per image: pixel, hit point, normal, probe position",
)
