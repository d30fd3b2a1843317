"""Face orientation of 3D-FRONT house meshes, derived from their geometry and what they are.

The ``normal`` arrays of real house files cannot be trusted (on the 12 published houses measured
they disagree with the winding on half of the Ceiling and 9% of the WallInner faces, and some are
5-9 long; in other houses no floor or ceiling normal pointed the way its geometry does). So the
loader gives house meshes no shading normals and fixes the triangles' winding instead:

- ``up`` (Floor): every flat face's normal points +Y; ``down`` (Ceiling): -Y; their upright faces
  (the steps of a coffered or dropped ceiling) face into the room as walls do;
- ``into_room`` (walls): an upright face points to the side of it that lies over its room's
  floor (a point ``PROBE_M`` in front of the face inside the room's floor triangles, the one
  behind it not); where both or neither side does (a free-standing wall, an outer face) it
  points towards the room's floor centre (``WallOuter``: away from it). A flat face of a wall
  (a wall top, a beam's underside) points up below the room's mid-height, down above it;
- ``inward`` (the reveals of an opening: sides, sill and head of a window, door or hole): every
  face points towards the opening's centre, the side it is seen from.
"""

from __future__ import annotations

import numpy as np

PROBE_M = 0.05  # how far in front of / behind a wall face its room is looked for
# Meshes mounted on the shell's surfaces. Real files lay them coplanar with the wall, floor or
# ceiling behind them (per published house, 3-90 m² of Ceiling under CustomizedCeiling, walls
# under CustomizedFeatureWall, Pocket and Baseboard within 2 mm): rendered as they are, the two
# surfaces z-fight into speckle. Lifted by ``OVERLAY_M`` off the shell, the overlay is in front
# (the loader lifts an opening's reveals, Pocket included, the same way, into the opening).
OVERLAY_TYPES = frozenset({
    "Baseboard", "Cabinet", "Cornice", "CustomizedFeatureWall", "CustomizedCeiling",
    "SmartCustomizedCeiling", "ExtrusionCustomizedCeilingModel", "ExtrusionCustomizedBackgroundWall",
    "CustomizedPersonalizedModel", "LightBand"})
OVERLAY_M = 0.002
FLAT = 0.7  # |normal.y| above this: a horizontal face
_CHUNK = 4096


def face_normals(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit geometric normals by the winding (zero for degenerate faces) and face areas."""
    v = np.asarray(vertices, np.float64)
    tri = v[np.asarray(faces, np.int64)]
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    length = np.linalg.norm(cross, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        n = np.where(length[:, None] > 0, cross / np.maximum(length, 1e-30)[:, None], 0.0)
    return n, 0.5 * length


class Footprint:
    """A room's floor triangles seen from above (x, z): which points lie over the floor."""

    def __init__(self, triangles_xz: np.ndarray, keep_degenerate: bool = False) -> None:
        self.tris = np.asarray(triangles_xz, np.float64).reshape(-1, 3, 2)
        if not keep_degenerate:  # upright faces seen from above are lines: they hold no point
            a, b, c = self.tris[:, 0], self.tris[:, 1], self.tris[:, 2]
            area2 = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
            self.tris = self.tris[np.abs(area2) > 1e-12]
        self.centre = self.tris.reshape(-1, 2).mean(axis=0) if len(self.tris) else np.zeros(2)

    @classmethod
    def of_floors(cls, floors: list[tuple[np.ndarray, np.ndarray]]) -> "Footprint":
        tris = [np.asarray(v, np.float64)[np.asarray(f, np.int64)][:, :, [0, 2]] for v, f in floors if len(f)]
        return cls(np.concatenate(tris) if tris else np.zeros((0, 3, 2)))

    def __bool__(self) -> bool:
        return bool(len(self.tris))

    def each_containing(self, point_xz: np.ndarray) -> np.ndarray:
        """Per triangle: does it hold the point (degenerate triangles hold none)."""
        q = np.asarray(point_xz, np.float64).reshape(1, 1, 2)
        a, b, c = (self.tris[None, :, i] for i in range(3))
        d = np.stack([_edge(q, a, b), _edge(q, b, c), _edge(q, c, a)])[:, 0]
        eps = 1e-9
        area2 = np.abs(_edge(a, b, c))[0] if len(self.tris) else np.zeros(0)
        return ~(np.any(d < -eps, axis=0) & np.any(d > eps, axis=0)) & (area2 > 1e-12)

    def contains(self, points_xz: np.ndarray) -> np.ndarray:
        """Per point: inside (or on the edge of) any floor triangle."""
        p = np.asarray(points_xz, np.float64).reshape(-1, 2)
        out = np.zeros(len(p), bool)
        if not len(self.tris):
            return out
        a, b, c = (self.tris[None, :, i] for i in range(3))
        for s in range(0, len(p), _CHUNK):
            q = p[s:s + _CHUNK, None, :]
            d1 = _edge(q, a, b)
            d2 = _edge(q, b, c)
            d3 = _edge(q, c, a)
            eps = 1e-9
            neg = (d1 < -eps) | (d2 < -eps) | (d3 < -eps)
            pos = (d1 > eps) | (d2 > eps) | (d3 > eps)
            out[s:s + _CHUNK] = np.any(~(neg & pos), axis=1)
        return out


def _edge(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return (p[..., 0] - b[..., 0]) * (a[..., 1] - b[..., 1]) - (a[..., 0] - b[..., 0]) * (p[..., 1] - b[..., 1])


def wall_sides(vertices: np.ndarray, faces: np.ndarray, footprint: Footprint) -> tuple[np.ndarray, np.ndarray]:
    """Per face: is the point in front of it over the floor, is the point behind it."""
    n, _ = face_normals(vertices, faces)
    return _sides(n, np.asarray(vertices, np.float64)[faces].mean(axis=1), footprint)


def _sides(n: np.ndarray, c: np.ndarray, footprint: Footprint) -> tuple[np.ndarray, np.ndarray]:
    """Per face of normal ``n`` and centre ``c``: the point ``PROBE_M`` in front of it over the floor, the one behind."""
    return footprint.contains((c + PROBE_M * n)[:, [0, 2]]), footprint.contains((c - PROBE_M * n)[:, [0, 2]])


def orient_faces(vertices: np.ndarray, faces: np.ndarray, rule: str, footprint: Footprint | None = None,
                 height: tuple[float, float] | None = None, outward: bool = False) -> tuple[np.ndarray, int]:
    """The faces with their winding set by ``rule`` (see the module notes); also how many were flipped."""
    f = np.asarray(faces, np.int64).copy()
    if not len(f):
        return f, 0
    v = np.asarray(vertices, np.float64)
    n, _ = face_normals(v, f)
    c = v[f].mean(axis=1)
    flat = np.abs(n[:, 1]) > FLAT
    if rule in ("up", "down"):
        # The steps of a coffered or dropped ceiling (about half the faces of real Ceiling
        # meshes) are upright: seen from the room like a wall's, so they face into it.
        flip = (n[:, 1] < 0 if rule == "up" else n[:, 1] > 0) & flat
        flip |= ~flat & _away_from_room(n, c, v, footprint, outward)
    elif rule == "inward":
        centre = 0.5 * (v[np.unique(f)].min(axis=0) + v[np.unique(f)].max(axis=0))
        flip = np.einsum("ij,ij->i", n, centre - c) < 0
    elif rule == "into_room":
        lo, hi = height if height is not None else (float(v[:, 1].min()), float(v[:, 1].max()))
        mid = 0.5 * (lo + hi)
        flip = np.where(c[:, 1] < mid, n[:, 1] < 0, n[:, 1] > 0) & flat
        flip |= ~flat & _away_from_room(n, c, v, footprint, outward)
    else:
        raise ValueError(f"unknown orientation rule {rule!r}")
    f[flip] = f[flip][:, ::-1]
    return f, int(flip.sum())


def _away_from_room(n: np.ndarray, c: np.ndarray, v: np.ndarray, footprint: Footprint | None,
                    outward: bool) -> np.ndarray:
    """Per face: does it face away from its room (``outward``: towards it)?

    The side over the room's floor decides where exactly one side is; else the direction to the
    floor's centre (the box centre of the vertices without a floor)."""
    if footprint:
        front, back = _sides(n, c, footprint)
        centre = footprint.centre
    else:
        front = back = np.zeros(len(n), bool)
        centre = 0.5 * (v[:, [0, 2]].min(axis=0) + v[:, [0, 2]].max(axis=0))
    towards = np.einsum("ij,ij->i", n[:, [0, 2]], centre[None, :] - c[:, [0, 2]]) > 0
    if outward:
        towards = ~towards
    return np.where(front != back, back, ~towards)


def lift(vertices: np.ndarray, faces: np.ndarray, distance: float) -> np.ndarray:
    """The vertices moved ``distance`` along their area-weighted normals (the faces' winding):
    a flat overlay moves off the surface it lies on; a closed one grows by about ``distance``."""
    v = np.asarray(vertices, np.float64)
    f = np.asarray(faces, np.int64)
    cross = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])  # |cross| = 2 x area
    acc = np.zeros_like(v)
    for k in range(3):
        np.add.at(acc, f[:, k], cross)
    length = np.linalg.norm(acc, axis=1, keepdims=True)
    n = np.where(length > 1e-12, acc / np.maximum(length, 1e-30), 0.0)
    return v + distance * n


def ceiling_over(ceilings: list[tuple[np.ndarray, np.ndarray]], xz: np.ndarray) -> float | None:
    """The height of the lowest ceiling face over a point (x, z), else of the lowest ceiling; None without one."""
    best = None
    for v, f in ceilings:
        tri = np.asarray(v, np.float64)[np.asarray(f, np.int64)]
        over = Footprint(tri[:, :, [0, 2]], keep_degenerate=True).each_containing(xz)
        if over.any():
            y = float(tri[over][:, :, 1].mean(axis=1).min())
            best = y if best is None else min(best, y)
    if best is None and ceilings:
        best = min(float(np.asarray(v)[np.unique(f), 1].min()) for v, f in ceilings)
    return best
