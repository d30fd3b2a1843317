"""Camera viewpoints per room, with the figures that decide whether a view is usable.

A room is the source's bounding box or, when the source gives none, a room found by
``svlight.placement.floor.find_rooms`` (its cells). A candidate stands at a uniform point of the
room's floor plan (a bounding box is kept ``min_wall_distance`` from its sides where the room is
wide enough; a found room uses its cells at least that far from every wall), ``height_range``
above the walkable floor found under that point (``svlight.placement.floor.walkable_floors``), with
uniform yaw, pitch in ``pitch_range`` and a horizontal field of view in ``fov_range``. It is
rejected when there is no walkable floor under it within the room, when it is outside the house
(fewer than ``min_inside`` of the rays in all directions hit geometry), when the ray through the
image centre hits a surface closer than ``min_wall_distance``, when one shape takes more than
``max_single_surface_fraction`` of a low-resolution grid of camera rays, when fewer than
``min_hit_fraction`` of the grid rays hit anything (a view mostly out of a window), or when the
grid sees fewer than ``min_visible_objects`` objects (a view of bare walls and floor; a room with
fewer objects than that asks for all of them; a bare room asks for none), or when lights fill the
view: more than ``max_light_fraction`` of the grid rays hit an emitter (a lamp shade, a ceiling
panel) or leave the house (the sky through a window). Such a view renders with a fifth of its
pixels blown out at any exposure that shows the room; the geometry decides what it can before
rendering, and ``probe_sampling`` judges the rendered image (pixels over 10x its median). An
object is a piece
of furniture of the source (procedural houses list them in ``meta["pieces"]``, lamps included
through their furniture-labelled parts; other sources: each shape labelled furniture); it is
seen when at least one grid ray hits one of its shapes first. Glass (dielectric
materials) is looked through: a ray hitting it counts as leaving the house, not as a surface.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import mitsuba as mi
import numpy as np

from svlight.placement.floor import FoundRoom, LEVEL_TOLERANCE_M, find_rooms, floor_under, inside_fraction, walkable_floors
from svlight.mitsuba.raycast import cast_rays
from svlight.mitsuba.sensors import pixel_directions, pose_frame
from svlight.scenes.record import SceneRecord

UP = (0.0, 1.0, 0.0)
_CEILING_MARGIN_M = 0.05


def view_direction(yaw_deg: float, pitch_deg: float) -> np.ndarray:
    """Unit forward vector: yaw about +Y from -Z (yaw 90° looks along -X), pitch up from the horizon."""
    yaw, pitch = np.radians(yaw_deg), np.radians(pitch_deg)
    return np.array([-np.cos(pitch) * np.sin(yaw), np.sin(pitch), -np.cos(pitch) * np.cos(yaw)])


OBJECT_LABELS = ("furniture",)  # lamps count through their furniture parts (pole, base, cord)


def scene_objects(record: SceneRecord) -> tuple[np.ndarray, np.ndarray]:
    """(object id per shape, -1 for architecture; see-through flag per shape) of a record."""
    ids = np.full(len(record.shapes), -1, np.int64)
    pieces = [p["name"] + "_" for p in record.meta.get("pieces", [])] if isinstance(record.meta, dict) else []
    by_prefix = {}
    for k, prefix in enumerate(pieces):
        by_prefix[prefix] = k
    next_id = len(pieces)
    for i, s in enumerate(record.shapes):
        if s.label not in OBJECT_LABELS:
            continue
        hit = next((k for prefix, k in by_prefix.items() if s.name.startswith(prefix) or s.name + "_" == prefix), None)
        if hit is None:
            hit, next_id = next_id, next_id + 1
        ids[i] = hit
    clear = np.array([s.material is not None and s.material.kind in ("dielectric", "thin_dielectric")
                      for s in record.shapes], bool)
    return ids, clear


def objects_in_room(record: SceneRecord, objects: np.ndarray, room: int) -> int:
    """Distinct objects of a room (of the house when the source has no rooms or room < 0)."""
    rooms = np.array([s.room for s in record.shapes])
    keep = objects >= 0
    if record.rooms and room >= 0:
        keep &= rooms == room
    return int(len(np.unique(objects[keep])))


def scene_emitters(record: SceneRecord) -> np.ndarray:
    """Emitter flag per shape of a record (lamp shades, ceiling panels: what a camera sees as a light).

    The source's emitters, whatever the lights stage scales them to: the cameras stage reads geometry
    only, and one emitter turned off makes the rule stricter, never looser.
    """
    return np.array([s.is_emitter for s in record.shapes], bool)


def view_figures(
    scene: mi.Scene, pose: dict[str, Any], width: int, height: int, grid: int = 16, labels: Sequence[str] | None = None,
    objects: np.ndarray | None = None, see_through: np.ndarray | None = None, emitters: np.ndarray | None = None,
) -> dict[str, Any]:
    """Centre-ray wall distance, the largest single-shape share of a ``grid``-wide ray grid, objects seen,
    and the share of the grid that sees an emitter or leaves the house (the sky through a window)."""
    rows = max(1, int(round(grid * height / width)))
    v, u = np.meshgrid((np.arange(rows) + 0.5) / rows * height, (np.arange(grid) + 0.5) / grid * width, indexing="ij")
    u = np.append(u.ravel(), width / 2.0)
    v = np.append(v.ravel(), height / 2.0)
    dirs = pixel_directions(pose_frame(pose), pose["fov_deg"], width, height, u, v)
    hits = cast_rays(scene, np.asarray(pose["origin"], np.float64)[None], dirs)
    index = hits.shape_index.copy()
    if see_through is not None and len(see_through):
        index[(index >= 0) & see_through[np.clip(index, 0, len(see_through) - 1)]] = -1
    grid_idx = index[:-1]
    total = len(grid_idx)
    shapes, counts = np.unique(grid_idx[grid_idx >= 0], return_counts=True)
    top = int(np.argmax(counts)) if len(counts) else -1
    dominant = int(shapes[top]) if top >= 0 else -1
    seen = objects[shapes[shapes < len(objects)]] if objects is not None else np.zeros(0, np.int64)
    on_emitter = np.zeros(total, bool)
    if emitters is not None and len(emitters):
        hit = grid_idx >= 0
        on_emitter[hit] = emitters[np.clip(grid_idx[hit], 0, len(emitters) - 1)]
    return {
        "emitter_fraction": float(np.mean(on_emitter)),
        "sky_fraction": float(np.mean(grid_idx < 0)),  # rays that leave the house: the sky through windows, doors
        "light_fraction": float(np.mean(on_emitter | (grid_idx < 0))),
        "visible_objects": int(len(np.unique(seen[seen >= 0]))),
        "surfaces": int(len(shapes)),
        "wall_distance_m": float(hits.t[-1]) if index[-1] >= 0 else float("inf"),  # inf: escapes (window)
        "max_surface_fraction": float(counts[top] / total) if top >= 0 else 0.0,
        "hit_fraction": float(np.mean(grid_idx >= 0)),
        "dominant_shape": dominant,
        "dominant_label": labels[dominant] if labels is not None and 0 <= dominant < len(labels) else None,
    }


def placement_reason(floor: tuple[float, float] | None, inside: float, min_inside: float) -> str | None:
    """Why a camera position is unusable (no floor under it, outside the house), or None."""
    if floor is None:
        return "no walkable floor under the camera"
    if inside < min_inside:
        return f"outside the house ({inside:.0%} of rays hit geometry < {min_inside:.0%})"
    return None


def rejection_reason(
    figures: dict[str, Any], min_wall_distance: float, max_single_surface_fraction: float,
    min_hit_fraction: float = 0.5, min_visible_objects: int = 0, max_light_fraction: float = 1.0,
) -> str | None:
    """Why a view is unusable, or None (``min_visible_objects``: already capped at the room's objects)."""
    if figures["hit_fraction"] < min_hit_fraction:
        share = f"{figures['hit_fraction']:.0%}"
        return f"the view is mostly outside ({share} of rays hit geometry < {min_hit_fraction:.0%})"
    if figures["wall_distance_m"] < min_wall_distance:
        return f"too close to a wall ({round(figures['wall_distance_m'], 2):g} m < {min_wall_distance:g} m)"
    if figures["max_surface_fraction"] > max_single_surface_fraction:
        return (
            f"one surface fills {figures['max_surface_fraction']:.0%} of the view "
            f"(> {max_single_surface_fraction:.0%})"
        )
    if figures.get("visible_objects", 0) < min_visible_objects:
        return f"sees {figures.get('visible_objects', 0)} object(s) (< {min_visible_objects})"
    if figures.get("light_fraction", 0.0) > max_light_fraction:
        return (f"lights fill {figures['light_fraction']:.0%} of the view (emitters {figures['emitter_fraction']:.0%}, "
                f"sky {figures['sky_fraction']:.0%}; > {max_light_fraction:.0%})")
    return None


def _axis_range(lo: float, hi: float, margin: float) -> tuple[float, float]:
    # A room narrower than two margins still gets candidates (on its centre line); the
    # validity checks then record why they fail.
    return (lo + margin, hi - margin) if hi - lo > 2 * margin else ((lo + hi) / 2, (lo + hi) / 2)


Region = tuple[Sequence[float], Sequence[float]] | FoundRoom


def house_rooms(scene: mi.Scene, record: SceneRecord, *, min_headroom: float = 2.0, min_inside: float = 0.7,
                min_wall_distance: float = 0.5, min_room_area: float = 1.0,
                cell_size: float = 0.25) -> list[tuple[int, Region]]:
    """``(room index, region)`` per room: the source's bounding boxes, else rooms found by ray casting."""
    if record.rooms:
        return [(r.index, (r.bbox_min, r.bbox_max)) for r in record.rooms]
    found = find_rooms(scene, record.bbox(), min_headroom=min_headroom, min_inside=min_inside,
                       min_room_area=min_room_area, core_clearance=min_wall_distance, cell_size=cell_size)
    return [(r.index, r) for r in found]


def _draw_xz(room: Region, rng: np.random.Generator, margin: float) -> np.ndarray:
    if isinstance(room, FoundRoom):
        far = np.nonzero(room.clearance >= margin)[0]
        pick = far if len(far) else np.arange(len(room.cells))
        centre = room.cells[pick[int(rng.integers(len(pick)))]]
        return centre + rng.uniform(-0.5, 0.5, size=2) * room.cell_size
    lo, hi = np.asarray(room[0], np.float64), np.asarray(room[1], np.float64)
    xr, zr = _axis_range(lo[0], hi[0], margin), _axis_range(lo[2], hi[2], margin)
    return np.array([rng.uniform(*xr), rng.uniform(*zr)])


def _floor_range(room: Region) -> tuple[float, float, float]:
    """(lowest, highest) floor height a camera of ``room`` may stand on, and the room's top."""
    if isinstance(room, FoundRoom):
        return room.floor_y - LEVEL_TOLERANCE_M, room.floor_y + LEVEL_TOLERANCE_M, room.ceiling_y
    return float(room[0][1]) - LEVEL_TOLERANCE_M, float(room[1][1]), float(room[1][1])


def sample_viewpoints(
    scene: mi.Scene,
    room_bbox: Region,
    rng: np.random.Generator,
    count: int,
    *,
    width: int = 640,
    height: int = 480,
    height_range: tuple[float, float] = (1.2, 1.8),
    pitch_range: tuple[float, float] = (-15.0, 10.0),
    fov_range: tuple[float, float] = (50.0, 70.0),
    min_wall_distance: float = 0.5,
    max_single_surface_fraction: float = 0.7,
    min_hit_fraction: float = 0.5,
    min_visible_objects: int = 0,
    max_light_fraction: float = 1.0,
    min_headroom: float = 2.0,
    min_inside: float = 0.7,
    probe_res: int = 16,
    labels: Sequence[str] | None = None,
    objects: np.ndarray | None = None,
    see_through: np.ndarray | None = None,
    emitters: np.ndarray | None = None,
) -> list[tuple[dict[str, Any] | None, dict[str, Any]]]:
    """``count`` candidate views of a room (a bounding box or a ``FoundRoom``): ``(pose or None, validity)``.

    A pose is ``{"origin", "target", "up", "fov_deg"}`` (horizontal fov, target 1 m ahead).
    ``validity`` holds ``valid``, ``reason``, the ``view_figures``, the floor and inside figures
    and the ``candidate`` pose.
    """
    floor_lo, floor_hi, top = _floor_range(room_bbox)
    draws = []
    for _ in range(count):  # draw order kept from the bounding-box sampler: height, x, z, yaw, pitch, fov
        h = rng.uniform(*height_range)
        xz = _draw_xz(room_bbox, rng, min_wall_distance)
        draws.append((h, xz, rng.uniform(0.0, 360.0), rng.uniform(*pitch_range), float(rng.uniform(*fov_range))))
    y_start = float(np.asarray(scene.bbox().min)[1]) - 1.0
    floors, ceilings = walkable_floors(scene, np.array([d[1] for d in draws]).reshape(-1, 2), y_start,
                                       min_headroom=min_headroom, min_inside=min_inside)
    out: list[tuple[dict[str, Any] | None, dict[str, Any]]] = []
    for k, (h, xz, yaw, pitch, fov) in enumerate(draws):
        floor = floor_under(floors[k], ceilings[k], floor_lo, floor_hi)
        base, ceiling = (floor[0], min(floor[1], top)) if floor else (floor_lo + LEVEL_TOLERANCE_M, top)
        origin = np.array([xz[0], min(base + h, ceiling - _CEILING_MARGIN_M), xz[1]])
        pose = {"origin": origin.tolist(), "target": (origin + view_direction(yaw, pitch)).tolist(),
                "up": list(UP), "fov_deg": fov}
        inside = float(inside_fraction(scene, origin[None])[0]) if floor else 0.0
        placed = {"floor_y": floor[0] if floor else None, "inside_fraction": inside}
        reason = placement_reason(floor, inside, min_inside)
        figures: dict[str, Any] = {}
        if reason is None:
            figures = view_figures(scene, pose, width, height, probe_res, labels, objects, see_through, emitters)
            reason = rejection_reason(figures, min_wall_distance, max_single_surface_fraction, min_hit_fraction,
                                      min_visible_objects, max_light_fraction)
        validity = {"valid": reason is None, "reason": reason, **placed, **figures, "candidate": pose}
        out.append((pose if reason is None else None, validity))
    return out


def supplied_figures(scene: mi.Scene, pose: dict[str, Any], width: int, height: int,
                     labels: Sequence[str] | None = None, objects: np.ndarray | None = None,
                     see_through: np.ndarray | None = None, emitters: np.ndarray | None = None) -> dict[str, Any]:
    """The view figures of a source's own camera plus its inside fraction (recorded, not judged)."""
    inside = float(inside_fraction(scene, np.asarray(pose["origin"], np.float64)[None])[0])
    return {"inside_fraction": inside, **view_figures(scene, pose, width, height, labels=labels, objects=objects,
                                                      see_through=see_through, emitters=emitters)}
