"""probe_sampling — one unit per image: one probe per quadrant (paper §3.2), none for a black, blown-out or
light-dominated image; probes outside the house, below the floor, on or inside an emitter are redrawn, then rejected."""

from __future__ import annotations

from typing import Any, Iterable

import numpy as np

from svlight.pipeline.inputs import row_inputs
from svlight.pipeline.stage import PlanContext, Stage, UnitContext, UnitSpec
from svlight.schemas.render import PROBE_SAMPLING_FIELDS
from svlight.stages.scene_inputs import load_record


def plan(ctx: PlanContext) -> Iterable[UnitSpec]:
    cams = {r["image_id"]: r for r in ctx.row_dicts("cameras")}
    for img in sorted(ctx.row_dicts("render_camera"), key=lambda r: r["image_id"]):
        cam = cams.get(img["image_id"])
        if cam is None:
            continue
        # The house and lights are read through the image's own inputs (they key this unit through it).
        upstream = row_inputs(img)
        keys = {"ingest": upstream.key("ingest"), "lights": upstream.key("lights")}
        yield UnitSpec(
            unit_id=img["image_id"],
            inputs={"render_camera": img["unit_key"], "cameras": cam["unit_key"]},
            params={"pose": {"origin": list(cam["origin"]), "target": list(cam["target"]), "up": list(cam["up"]),
                             "fov_deg": float(cam["fov_deg"])},
                    "width": img["width"], "height": img["height"], "keys": keys},
        )


LUMINANCE = np.array([0.2126, 0.7152, 0.0722])  # Rec. 709 / linear sRGB


def bright_fraction(rgb: np.ndarray, factor: float) -> float:
    """Share of pixels whose luminance exceeds ``factor`` x the image's median luminance."""
    lum = np.asarray(rgb, np.float32).reshape(-1, 3) @ LUMINANCE.astype(np.float32)
    median = float(np.median(lum))
    return float(np.mean(lum > factor * median)) if median > 0 else 0.0  # all-black: the black rule's case


def image_reason(rgb: np.ndarray, max_black: float, max_clipped: float, max_bright: float = 1.0,
                 bright_factor: float = 10.0) -> str | None:
    """Why a camera image is unusable (black or blown out at exposure 1, a light filling it), or None."""
    from svlight.imaging.tonemap import exposure_stats

    stats = exposure_stats(np.asarray(rgb, np.float32))
    if stats["black_fraction"] > max_black:
        return f"black image ({stats['black_fraction']:.0%} of pixels black at exposure 1 > {max_black:.0%})"
    if stats["clipped_fraction"] > max_clipped:
        return f"blown-out image ({stats['clipped_fraction']:.0%} of pixels >= 1 at exposure 1 > {max_clipped:.0%})"
    # A lamp shade or a window filling a fifth of the frame is blown out at any exposure that shows the
    # room: such an image teaches little about the room (the cameras stage rejects what geometry tells).
    bright = bright_fraction(rgb, bright_factor)
    if bright > max_bright:
        return (f"light-dominated image ({bright:.1%} of pixels over {bright_factor:g}x the median "
                f"> {max_bright:.1%})")
    return None


def _rows(ctx: UnitContext, samples: list[Any]) -> list[dict[str, Any]]:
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


def run(ctx: UnitContext) -> list[dict[str, Any]]:
    from svlight.placement.floor import scaled_floor_rules
    from svlight.placement.probe_points import PlacementChecks, ProbeSample, sample_probes
    from svlight.mitsuba.scene_builder import build_scene

    cfg, fcfg, ccfg = ctx.config.probe_sampling, ctx.config.filter, ctx.config.cameras
    keys = ctx.params["keys"]
    rgb = ctx.read_arrays("render_camera", ctx.input("render_camera"), ["rgb"])["rgb"][0]
    bad_image = image_reason(rgb, fcfg.max_black_fraction, fcfg.max_clipped_fraction, cfg.max_bright_fraction,
                             cfg.bright_factor)
    if bad_image is not None:  # no probe of it is worth rendering
        return _rows(ctx, [ProbeSample(q, "rejected", bad_image, 0) for q in range(4)])
    record = load_record(ctx, keys["ingest"])
    scale = np.asarray(ctx.read_arrays("lights", keys["lights"], ["emission_scale"])["emission_scale"])
    emitters = frozenset(i for i, s in enumerate(record.shapes) if s.is_emitter and scale[i] > 0.0)
    # Walkable floor by the same scaled rules as the cameras' (a 2 m box has a floor).
    headroom = scaled_floor_rules(record.bbox(), min_headroom=ccfg.min_headroom_m).min_headroom
    checks = PlacementChecks(emitters, min_inside=fcfg.min_probe_inside, min_headroom=headroom,
                             floor_min_inside=ccfg.min_inside_fraction)
    scene = build_scene(record)
    samples = sample_probes(scene, ctx.params["pose"], int(ctx.params["width"]), int(ctx.params["height"]),
                            ctx.rng, border=cfg.border, offset=cfg.offset_m, max_tries=cfg.max_tries,
                            labels=[s.label for s in record.shapes], checks=checks)
    return _rows(ctx, samples)


STAGE = Stage(
    name="probe_sampling",
    version=4,  # 4: light-dominated images (probe_sampling.max_bright_fraction) rejected
    inputs=("render_camera", "cameras"),
    config=("probe_sampling", "filter.min_probe_inside", "filter.max_black_fraction", "filter.max_clipped_fraction",
            "cameras.min_headroom_m", "cameras.min_inside_fraction"),
    unit="image",
    schema=PROBE_SAMPLING_FIELDS,
    plan=plan,
    run=run,
    renders=True,
    doc="4 probe records per image: pixel, hit point, normal, probe position; sanity rejections with reasons",
)
