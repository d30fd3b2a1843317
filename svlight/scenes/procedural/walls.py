"""Triangle-mesh helpers for architecture: boxes, rectangles and walls with openings.

A mesh here is a pair ``(vertices float32 [V, 3], faces int32 [F, 3])`` with
counter-clockwise winding around the outward / facing normal. Walls with holes are
cut into the cells of the grid spanned by the hole edges, so neighbouring cells share
exact edges (no T-junctions, no cracks a ray could slip through).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

Mesh = tuple[np.ndarray, np.ndarray]
Rect2 = tuple[float, float, float, float]  # (u0, v0, u1, v1) in a wall's own 2D frame

_EPS = 1e-9


def rectangle(origin: Sequence[float], u: Sequence[float], v: Sequence[float]) -> Mesh:
    """Quad origin, origin+u, origin+u+v, origin+v; faces along u x v."""
    o, u, v = (np.asarray(a, np.float64) for a in (origin, u, v))
    verts = np.stack([o, o + u, o + u + v, o + v]).astype(np.float32)
    return verts, np.array([[0, 1, 2], [0, 2, 3]], np.int32)


def box_mesh(lo: Sequence[float], hi: Sequence[float]) -> Mesh:
    """Axis-aligned closed box with outward faces; 4 vertices per face so normals stay flat."""
    x0, y0, z0 = (float(a) for a in lo)
    x1, y1, z1 = (float(a) for a in hi)
    dx, dy, dz = x1 - x0, y1 - y0, z1 - z0
    if min(dx, dy, dz) <= 0:
        raise ValueError(f"box has a non-positive extent: lo={tuple(lo)} hi={tuple(hi)}")
    quads = [
        rectangle((x1, y0, z0), (0, dy, 0), (0, 0, dz)),  # +X
        rectangle((x0, y0, z0), (0, 0, dz), (0, dy, 0)),  # -X
        rectangle((x0, y1, z0), (0, 0, dz), (dx, 0, 0)),  # +Y
        rectangle((x0, y0, z0), (dx, 0, 0), (0, 0, dz)),  # -Y
        rectangle((x0, y0, z1), (dx, 0, 0), (0, dy, 0)),  # +Z
        rectangle((x0, y0, z0), (0, dy, 0), (dx, 0, 0)),  # -Z
    ]
    return merge_meshes(quads)


def merge_meshes(meshes: Iterable[Mesh]) -> Mesh:
    """Concatenate meshes into one, offsetting face indices."""
    verts, faces, offset = [], [], 0
    for v, f in meshes:
        verts.append(np.asarray(v, np.float32))
        faces.append(np.asarray(f, np.int64) + offset)
        offset += len(v)
    if not verts:
        return np.zeros((0, 3), np.float32), np.zeros((0, 3), np.int32)
    return np.concatenate(verts), np.concatenate(faces).astype(np.int32)


def _check_holes(length: float, height: float, holes: Sequence[Rect2]) -> None:
    for h in holes:
        u0, v0, u1, v1 = h
        if not (-_EPS <= u0 < u1 <= length + _EPS and -_EPS <= v0 < v1 <= height + _EPS):
            raise ValueError(f"hole {tuple(h)} is empty or outside the {length} x {height} wall")
    for i, a in enumerate(holes):
        for b in holes[i + 1 :]:
            if a[0] < b[2] - _EPS and b[0] < a[2] - _EPS and a[1] < b[3] - _EPS and b[1] < a[3] - _EPS:
                raise ValueError(f"holes {tuple(a)} and {tuple(b)} overlap")


def grid_cells(length: float, height: float, holes: Sequence[Rect2]) -> list[tuple[Rect2, int]]:
    """Cells of the grid spanned by the wall and hole edges, each with the hole it lies in (-1: solid)."""
    _check_holes(length, height, holes)
    us = sorted({0.0, float(length), *(c for h in holes for c in (h[0], h[2]))})
    vs = sorted({0.0, float(height), *(c for h in holes for c in (h[1], h[3]))})
    cells: list[tuple[Rect2, int]] = []
    for u0, u1 in zip(us[:-1], us[1:]):
        for v0, v1 in zip(vs[:-1], vs[1:]):
            if u1 - u0 <= _EPS or v1 - v0 <= _EPS:
                continue
            cu, cv = 0.5 * (u0 + u1), 0.5 * (v0 + v1)
            inside = [k for k, h in enumerate(holes) if h[0] < cu < h[2] and h[1] < cv < h[3]]
            cells.append(((u0, v0, u1, v1), inside[0] if inside else -1))
    return cells


def wall_cells(length: float, height: float, holes: Sequence[Rect2]) -> list[Rect2]:
    """Solid cells of a length x height wall once the rectangular holes are cut out."""
    return [cell for cell, hole in grid_cells(length, height, holes) if hole < 0]


def wall_frame(
    start_xz: Sequence[float], end_xz: Sequence[float], y0: float, facing: Sequence[float]
) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    """(origin, unit u along the wall, unit v = +Y, flip) of a vertical wall from start to end.

    ``flip`` tells whether u x v points away from ``facing`` (the side the wall should face).
    """
    origin = np.array([start_xz[0], y0, start_xz[1]], np.float64)
    u = np.array([end_xz[0] - start_xz[0], 0.0, end_xz[1] - start_xz[1]], np.float64)
    u /= np.linalg.norm(u)
    v = np.array([0.0, 1.0, 0.0])
    flip = float(np.dot(np.cross(u, v), np.asarray(facing, np.float64))) < 0
    return origin, u, v, flip


def hole_footprints(walls: Iterable, room: int, door_depth: float, window_depth: float,
                    gap: float) -> list[tuple[float, float, float, float]]:
    """Plan footprints (x0, z0, x1, z1) in front of ``room``'s doors and windows that furniture keeps clear of.

    ``walls`` have ``owner``/``other`` rooms, ``start``/``end`` (x, z), ``facing`` (the owner's side),
    ``holes`` (a0, b0, a1, b1) and ``hole_kinds``; a footprint is ``gap`` wider than its hole on each
    side and reaches ``door_depth`` or ``window_depth`` into the room.
    """
    zones = []
    for wall in walls:
        if room not in (wall.owner, wall.other):
            continue
        into = np.array(wall.facing)[[0, 2]] * (1.0 if room == wall.owner else -1.0)
        origin, u, _, _ = wall_frame(wall.start, wall.end, 0.0, wall.facing)
        u2 = u[[0, 2]]
        for (a0, _, a1, _), kind in zip(wall.holes, wall.hole_kinds):
            depth = door_depth if kind == "door" else window_depth
            p0 = origin[[0, 2]] + (a0 - gap) * u2
            p1 = origin[[0, 2]] + (a1 + gap) * u2
            pts = np.stack([p0, p1, p0 + depth * into, p1 + depth * into])
            lo, hi = pts.min(axis=0), pts.max(axis=0)
            zones.append((float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])))
    return zones


def wall_point(origin: np.ndarray, u: np.ndarray, v: np.ndarray, a: float, b: float) -> np.ndarray:
    """The 3D point at wall coordinates (a along u, b along v)."""
    return origin + a * u + b * v


def _cells_mesh(start_xz, end_xz, y0: float, cells: Iterable[Rect2], facing) -> Mesh:
    origin, u, v, flip = wall_frame(start_xz, end_xz, y0, facing)
    quads = []
    for a0, b0, a1, b1 in cells:
        p = wall_point(origin, u, v, a0, b0)
        du, dv = (a1 - a0) * u, (b1 - b0) * v
        quads.append(rectangle(p, dv, du) if flip else rectangle(p, du, dv))
    return merge_meshes(quads)


def _length(start_xz: Sequence[float], end_xz: Sequence[float]) -> float:
    return float(np.hypot(end_xz[0] - start_xz[0], end_xz[1] - start_xz[1]))


def wall_mesh(
    start_xz: Sequence[float],
    end_xz: Sequence[float],
    y0: float,
    height: float,
    holes: Sequence[Rect2] = (),
    facing: Sequence[float] = (0.0, 0.0, 1.0),
) -> Mesh:
    """A vertical wall from start to end (x, z), y0..y0+height, with holes, facing ``facing``.

    Hole rectangles are (u0, v0, u1, v1) in metres along the wall from ``start`` and up from y0.
    """
    cells = wall_cells(_length(start_xz, end_xz), height, holes)
    return _cells_mesh(start_xz, end_xz, y0, cells, facing)


def opening_mesh(
    start_xz: Sequence[float],
    end_xz: Sequence[float],
    y0: float,
    height: float,
    holes: Sequence[Rect2],
    which: int,
    facing: Sequence[float],
) -> Mesh:
    """The planar patch exactly filling hole ``which`` of the same ``wall_mesh``.

    It is cut along the same grid lines as the wall, so wall and patch share edges exactly.
    """
    cells = [c for c, k in grid_cells(_length(start_xz, end_xz), height, holes) if k == which]
    return _cells_mesh(start_xz, end_xz, y0, cells, facing)


def mesh_area(verts: np.ndarray, faces: np.ndarray) -> float:
    """Total triangle area."""
    v = np.asarray(verts, np.float64)[np.asarray(faces)]
    return float(0.5 * np.linalg.norm(np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]), axis=1).sum())


def face_normals(verts: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Unit normals of the faces (winding order), float64 [F, 3]."""
    v = np.asarray(verts, np.float64)[np.asarray(faces)]
    n = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)


def planar_uvs(verts: np.ndarray, faces: np.ndarray, metres_per_repeat: float = 1.0) -> np.ndarray:
    """Texture coordinates by projecting each vertex on the plane its face is most parallel to.

    Meant for meshes whose faces do not share vertices across planes (``box_mesh``, walls): every
    vertex takes the dominant axis of the last face using it; u, v are world metres divided by
    ``metres_per_repeat`` (floors: x, z; walls: along the wall, y up).
    """
    v = np.asarray(verts, np.float64)
    axis = np.zeros(len(v), np.int64)
    axis[np.asarray(faces).reshape(-1)] = np.repeat(np.argmax(np.abs(face_normals(v, faces)), axis=1), 3)
    u = np.where(axis == 0, v[:, 2], v[:, 0])
    w = np.where(axis == 1, v[:, 2], v[:, 1])
    return (np.stack([u, w], axis=1) / float(metres_per_repeat)).astype(np.float32)
