"""Light rescaling and removal of erroneous emitters (paper §3.1-3.2).

Every emitter's radiance is multiplied by e ~ U[low, high] (paper: U[100, 500]).

An emitter is erroneous (SUNCG has floors and walls that glow) when
  * its label is wall, floor or ceiling, or
  * by geometry: it is planar (every vertex within ``PLANE_TOLERANCE_M`` of its best-fit
    plane), that plane is axis-aligned (normal within ``AXIS_TOLERANCE_DEG`` of a world
    axis), lies within ``SIDE_DISTANCE_M`` of the matching side of its room's bounding box
    (the whole scene's box when the shape has no room), and the emitter's area is at least
    ``coverage`` (default half) of that side's area.
Removing an erroneous emitter is meant as dropping its emission (scale 0), not its geometry.
"""

from __future__ import annotations

import numpy as np

from svlight.scenes.record import SceneRecord, Shape

ROOM_SIDE_LABELS = ("wall", "floor", "ceiling")
PLANE_TOLERANCE_M = 0.01
AXIS_TOLERANCE_DEG = 5.0
SIDE_DISTANCE_M = 0.05
DEFAULT_COVERAGE = 0.5


def rescale_emitters(
    record: SceneRecord, rng: np.random.Generator, low: float = 100.0, high: float = 500.0
) -> np.ndarray:
    """Per-shape emission multipliers, float64 ``[n_shapes]``: e ~ U[low, high] for emitters, 1 elsewhere."""
    scale = np.ones(len(record.shapes))
    for i, shape in enumerate(record.shapes):
        if shape.is_emitter:
            scale[i] = rng.uniform(low, high)
    return scale


def mesh_area(shape: Shape) -> float:
    v = np.asarray(shape.vertices, np.float64)
    f = np.asarray(shape.faces).reshape(-1, 3)
    return float(0.5 * np.linalg.norm(np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]), axis=1).sum())


def _room_box(record: SceneRecord, shape: Shape) -> tuple[np.ndarray, np.ndarray]:
    for room in record.rooms:
        if room.index == shape.room:
            return np.asarray(room.bbox_min, np.float64), np.asarray(room.bbox_max, np.float64)
    lo, hi = record.bbox()
    return np.asarray(lo, np.float64), np.asarray(hi, np.float64)


def _side_name(axis: int, at_max: bool) -> str:
    if axis == 1:
        return "ceiling" if at_max else "floor"
    return f"{'+' if at_max else '-'}{'XYZ'[axis]} wall"


def room_side_coverage(record: SceneRecord, shape: Shape) -> tuple[str, float] | None:
    """(side name, area fraction) when ``shape`` is a planar, axis-aligned sheet lying on a side of its room."""
    v = np.asarray(shape.vertices, np.float64)
    if len(v) < 3 or len(shape.faces) == 0:
        return None
    centred = v - v.mean(axis=0)
    _, sing, vt = np.linalg.svd(centred, full_matrices=False)
    normal = vt[-1]
    if np.abs(centred @ normal).max() > PLANE_TOLERANCE_M:
        return None
    axis = int(np.argmax(np.abs(normal)))
    if np.degrees(np.arccos(min(1.0, abs(normal[axis])))) > AXIS_TOLERANCE_DEG:
        return None
    lo, hi = _room_box(record, shape)
    level = float(v[:, axis].mean())
    others = [a for a in range(3) if a != axis]
    side_area = float(np.prod(hi[others] - lo[others]))
    for at_max, plane in ((False, lo[axis]), (True, hi[axis])):
        if abs(level - plane) <= SIDE_DISTANCE_M and side_area > 0:
            return _side_name(axis, at_max), mesh_area(shape) / side_area
    return None


def erroneous_emitters(record: SceneRecord, coverage: float = DEFAULT_COVERAGE) -> list[tuple[int, str]]:
    """Emitters that are really floors, walls or ceilings: ``[(shape_index, reason), ...]``."""
    found = []
    for i, shape in enumerate(record.shapes):
        if not shape.is_emitter:
            continue
        if shape.label in ROOM_SIDE_LABELS:
            found.append((i, f"emissive {shape.label} (label)"))
            continue
        side = room_side_coverage(record, shape)
        if side is not None and side[1] >= coverage:
            found.append((i, f"emitter covers {side[1]:.0%} of the room's {side[0]} (>= {coverage:.0%})"))
    return found
