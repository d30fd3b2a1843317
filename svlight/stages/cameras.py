"""cameras — one unit per scene variant: viewpoints per room (found when the source has none), plus the
source's own viewpoints, with validity figures and reasons."""

from __future__ import annotations

import json
from collections import Counter
from typing import Any, Iterable

from svlight.pipeline.inputs import row_inputs
from svlight.pipeline.stage import PlanContext, Stage, UnitContext, UnitSpec
from svlight.pipeline.status import Rejected
from svlight.schemas.render import CAMERAS_FIELDS
from svlight.stages.scene_inputs import load_record


def plan(ctx: PlanContext) -> Iterable[UnitSpec]:
    for row in sorted(ctx.row_dicts("lights"), key=lambda r: r["scene_id"]):
        yield UnitSpec(unit_id=row["scene_id"],
                       inputs={"lights": row["unit_key"], "ingest": row_inputs(row).key("ingest")},
                       params={"scene_id": row["scene_id"], "house_id": row["house_id"]})


def _row(ctx: UnitContext, image_id: str, room: int, pose: dict[str, Any], supplied: bool,
         figures: dict[str, Any]) -> dict[str, Any]:
    return {"item_id": image_id, "image_id": image_id, "scene_id": ctx.unit_id, "house_id": ctx.params["house_id"],
            "room": room, "origin": [float(x) for x in pose["origin"]], "target": [float(x) for x in pose["target"]],
            "up": [float(x) for x in pose["up"]], "fov_deg": float(pose["fov_deg"]), "supplied": supplied,
            "figures": json.dumps(figures, sort_keys=True, default=float)}


def run(ctx: UnitContext) -> list[dict[str, Any]]:
    from svlight.placement.viewpoints import house_rooms, objects_in_room, sample_viewpoints, scene_emitters, scene_objects
    from svlight.placement.floor import scaled_floor_rules
    from svlight.mitsuba.scene_builder import build_scene
    from svlight.placement.source_views import source_view_check

    cfg, rcfg = ctx.config.cameras, ctx.config.camera_render
    record = load_record(ctx, ctx.input("ingest"))
    scene = build_scene(record)
    labels = [s.label for s in record.shapes]
    objects, see_through = scene_objects(record)
    emitters = scene_emitters(record)
    # A scene smaller than a house (a 2 m Cornell box) gets rules scaled to it; the config values are caps.
    rules = scaled_floor_rules(record.bbox(), min_headroom=cfg.min_headroom_m, min_wall_distance=cfg.min_wall_distance,
                               min_room_area=cfg.min_room_area_m2, min_inside=cfg.min_inside_fraction)
    rooms = house_rooms(scene, record, min_headroom=rules.min_headroom, min_inside=rules.min_inside,
                        min_wall_distance=rules.min_wall_distance, min_room_area=rules.min_room_area,
                        cell_size=rules.cell_size)
    height_range = (cfg.height_m[0] * rules.height_scale, cfg.height_m[1] * rules.height_scale)
    rows: list[dict[str, Any]] = []
    reasons: Counter[str] = Counter()
    for room, region in rooms:
        kept = 0
        wanted_objects = min(cfg.min_visible_objects, objects_in_room(record, objects, room))
        for attempt in range(cfg.max_tries):
            (pose, validity), = sample_viewpoints(
                scene, region, ctx.rng, 1, width=rcfg.width, height=rcfg.height, height_range=height_range,
                pitch_range=cfg.pitch_deg, fov_range=cfg.fov_deg, min_wall_distance=rules.min_wall_distance,
                max_single_surface_fraction=cfg.max_single_surface_fraction,
                min_hit_fraction=cfg.min_hit_fraction, min_visible_objects=wanted_objects,
                max_light_fraction=cfg.max_light_fraction,
                min_headroom=rules.min_headroom, min_inside=rules.min_inside, labels=labels,
                objects=objects, see_through=see_through, emitters=emitters)
            figures = {k: v for k, v in validity.items() if k not in ("candidate", "valid", "reason")}
            if pose is None:
                reasons[_reason_kind(validity["reason"])] += 1
                row = _row(ctx, f"{ctx.unit_id}-r{room}-x{attempt}", room, validity["candidate"], False, figures)
                row.update(status="rejected", reason=validity["reason"])
                rows.append(row)
                continue
            rows.append(_row(ctx, f"{ctx.unit_id}-r{room}-c{kept}", room, pose, False, figures))
            kept += 1
            if kept == cfg.per_room:
                break
    # A source's own cameras are added to the sampled views when they stand inside the house over its
    # floor and look into it (svlight.placement.source_views); others are rejected with the reason.
    for i, v in enumerate(record.viewpoints):
        pose = {"origin": v.origin, "target": v.target, "up": v.up, "fov_deg": v.fov_deg}
        reason, figures = source_view_check(scene, pose, rules, width=rcfg.width, height=rcfg.height,
                                            min_hit_fraction=cfg.min_hit_fraction, labels=labels,
                                            objects=objects, see_through=see_through)
        row = _row(ctx, f"{ctx.unit_id}-s{i}", -1, pose, True, figures)
        if reason is not None:
            reasons[_reason_kind(reason)] += 1
            row.update(status="rejected", reason=reason)
        rows.append(row)
    if not any(r.get("status", "ok") == "ok" for r in rows):
        summary = ", ".join(f"{n}x {k}" for k, n in reasons.most_common()) or "no walkable floor found"
        raise Rejected(f"no valid view in {len(rows)} candidate(s) over {len(rooms)} room(s): {summary}")
    return rows


def _reason_kind(reason: str) -> str:
    return reason.split("(")[0].strip()


STAGE = Stage(
    name="cameras",
    version=4,  # 4: light-dominated views (emitters or sky) rejected; emitter/sky/light_fraction figures
    inputs=("lights",),
    config=("cameras", "camera_render.width", "camera_render.height"),
    unit="scene variant",
    schema=CAMERAS_FIELDS,
    plan=plan,
    run=run,
    renders=True,
    doc="camera poses with validity figures; rejected candidates keep their reason",
)
