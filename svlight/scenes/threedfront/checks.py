"""Figures of a loaded 3D-FRONT record that say whether it renders right (tests, benchmarks, reports).

All are measured on the record as the renderer gets it (its triangles' winding and, where a
shape has them, its shading normals):
- ``floor_up`` / ``ceiling_down``: fraction of the flat floor (ceiling) faces facing +Y (-Y);
- ``walls_into_room``: of the upright faces of ``WallInner`` shapes with a room, those that have
  the room's floor on exactly one side: the fraction facing that side;
- ``steps_into_room``: the upright faces of ceilings and floors (a coffered or dropped ceiling's
  steps), all over their room's floor: the fraction facing the floor's centre (convex rooms);
- ``lamps_below_ceiling``: emitting shapes of furniture whose top is under the ceiling above them;
- ``outside_envelope``: shapes reaching past the house's floors, walls and ceilings by over 0.5 m;
- ``oversized``: furniture shapes larger than any furnishing (``units.MAX_OBJECT_M``), i.e. a
  centimetre model left unscaled.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from svlight.scenes.record import SceneRecord, Shape
from svlight.scenes.threedfront.orient import FLAT, Footprint, ceiling_over, face_normals, wall_sides
from svlight.scenes.threedfront.units import MAX_OBJECT_M

ENVELOPE_M = 0.5


def _facing(shape: Shape, sign: float) -> tuple[int, int]:
    n, area = face_normals(shape.vertices, shape.faces)
    ok = (area > 0) & (np.abs(n[:, 1]) > FLAT)  # a step's upright faces are counted with the walls
    good = n[:, 1] * sign > 0
    if shape.normals is not None:  # shading normals must agree too
        good &= np.asarray(shape.normals, np.float64)[shape.faces].mean(axis=1)[:, 1] * sign > 0
    return int(np.sum(good & ok)), int(ok.sum())


def house_checks(record: SceneRecord) -> dict[str, Any]:
    """The figures above (fractions in [0, 1], NaN where there is nothing to measure) and counts."""
    floors = [s for s in record.shapes if s.label == "floor"]
    ceilings = [s for s in record.shapes if s.label == "ceiling"]
    up = np.sum([_facing(s, 1.0) for s in floors], axis=0) if floors else np.zeros(2)
    down = np.sum([_facing(s, -1.0) for s in ceilings], axis=0) if ceilings else np.zeros(2)
    rooms = sorted({s.room for s in record.shapes if s.room >= 0})
    prints = {r: Footprint.of_floors([(s.vertices, s.faces) for s in floors if s.room == r]) for r in rooms}
    over = {r: [(s.vertices, s.faces) for s in ceilings if s.room == r] for r in rooms}
    good = bad = 0
    for s in record.shapes:
        if s.label != "wall" or "/WallInner/" not in s.name or s.room < 0 or not prints.get(s.room):
            continue
        n, _ = face_normals(s.vertices, s.faces)
        upright = np.abs(n[:, 1]) <= FLAT
        front, back = wall_sides(s.vertices, s.faces, prints[s.room])
        good += int(np.sum(upright & front & ~back))
        bad += int(np.sum(upright & back & ~front))
    steps = [0, 0]
    for s in floors + ceilings:
        if s.room < 0 or not prints.get(s.room):
            continue
        n, area = face_normals(s.vertices, s.faces)
        c = s.vertices.astype(np.float64)[s.faces].mean(axis=1)
        upright = (np.abs(n[:, 1]) <= FLAT) & (area > 0)
        towards = np.einsum("ij,ij->i", n[:, [0, 2]], prints[s.room].centre[None, :] - c[:, [0, 2]]) > 0
        steps[0] += int(np.sum(upright & towards))
        steps[1] += int(upright.sum())
    lamps = [s for s in record.shapes if s.label == "light" and s.room >= 0 and "/furniture/" in s.name]
    below = 0
    for s in lamps:
        v = s.vertices.astype(np.float64)
        c = ceiling_over(over.get(s.room, []), 0.5 * (v.min(0) + v.max(0))[[0, 2]])
        below += int(c is None or v[:, 1].max() <= c + 1e-4)
    shell = [s.vertices for s in record.shapes if s.label in ("floor", "ceiling", "wall")]
    outside = oversized = 0
    if shell:
        pts = np.concatenate(shell).astype(np.float64)
        lo, hi = pts.min(0) - ENVELOPE_M, pts.max(0) + ENVELOPE_M
        for s in record.shapes:
            if len(s.vertices) and (np.any(s.vertices.min(0) < lo) or np.any(s.vertices.max(0) > hi)):
                outside += 1
    for s in record.shapes:
        big = len(s.vertices) and float(np.ptp(s.vertices, axis=0).max()) > MAX_OBJECT_M
        oversized += int(s.label in ("furniture", "light") and bool(big))
    return {
        "floor_up": float(up[0] / up[1]) if up[1] else float("nan"), "floor_faces": int(up[1]),
        "ceiling_down": float(down[0] / down[1]) if down[1] else float("nan"), "ceiling_faces": int(down[1]),
        "walls_into_room": float(good / (good + bad)) if good + bad else float("nan"), "wall_faces": good + bad,
        "steps_into_room": float(steps[0] / steps[1]) if steps[1] else float("nan"), "step_faces": steps[1],
        "lamps": len(lamps), "lamps_below_ceiling": below, "outside_envelope": outside, "oversized": oversized,
    }
