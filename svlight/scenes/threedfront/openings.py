"""Openings of 3D-FRONT houses: the reveals the house file holds, the panes the renderer leaves open.

In real house files the wall meshes are already cut around every opening, and a ``Window``,
``Door``, ``Hole`` or ``Pocket`` mesh holds the *reveals* of the opening (its sides, sill and
head through the wall's thickness), not a pane. They are solid ("wall", faces pointing into the
opening); a ``Window`` also gets a portal: the rectangle spanning its reveals across the
opening, half-way through the wall (label "window": the renderer leaves it open to the outdoor
panorama and samples the sky through it). So does a ``Door`` or ``Hole`` that leads outdoors
(``leads_outside``: the house's floor on one side of it only, e.g. a balcony door whose leaf,
like most door and window models, was never published).

A ``BayWindow`` mesh holds the glass *and* its frames, the sill / seat board and the header (tens
of square metres in one house). Its panes are told from the rest by their shape (``bay_panes``):
upright planar patches (connected faces in one plane) wider and taller than ``FRAME_M`` (frames
and mullions are thinner) that lie between the top of the sill and the underside of the header;
they become the window, the rest stays solid (label "wall").
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from svlight.scenes.threedfront.orient import FLAT, face_normals

REVEAL_TYPES = frozenset({"Window", "Door", "Hole", "Pocket"})
PORTAL_TYPES = frozenset({"Window"})  # always a portal
EXTERIOR_TYPES = frozenset({"Door", "Hole"})  # a portal where the opening leads out of the house
OUTSIDE_M = 0.3  # how far beyond the wall an opening's two sides are looked at
BAY_TYPE = "BayWindow"
FRAME_M = 0.15  # a patch narrower than this (either way) is a frame, mullion or board edge
MIN_OPENING_M = 0.2  # a reveal spanning less than this, across or up, makes no portal
_PLANE_M = 0.01  # faces whose planes lie this close belong to one patch


def opening_portal(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """The quad (4 vertices, 2 faces) across an opening from its reveals; None if they span no opening."""
    v = np.asarray(vertices, np.float64)[np.unique(np.asarray(faces, np.int64))]
    if len(v) < 3:
        return None
    xz = v[:, [0, 2]]
    centred = xz - xz.mean(axis=0)
    _, _, vt = np.linalg.svd(centred, full_matrices=False)
    along, across = vt[0], vt[1]  # the wall's direction; its thickness
    s, t = centred @ along, centred @ across
    y0, y1 = float(v[:, 1].min()), float(v[:, 1].max())
    if s.max() - s.min() < MIN_OPENING_M or y1 - y0 < MIN_OPENING_M:
        return None
    mid = xz.mean(axis=0) + across * 0.5 * (t.max() + t.min())
    a, b = mid + along * s.min(), mid + along * s.max()
    quad = np.array([[a[0], y0, a[1]], [b[0], y0, b[1]], [b[0], y1, b[1]], [a[0], y1, a[1]]])
    return quad, np.array([[0, 1, 2], [0, 2, 3]], np.int64)


def leads_outside(quad: np.ndarray, inside: Callable[[np.ndarray], np.ndarray]) -> bool:
    """Whether the house's floor lies on one side of a portal quad only (``inside``: points (x, z) -> bool)."""
    q = np.asarray(quad, np.float64)
    n = np.cross(q[1] - q[0], q[3] - q[0])
    n = np.array([n[0], 0.0, n[2]])
    if np.linalg.norm(n) == 0:
        return False
    n /= np.linalg.norm(n)
    c = q.mean(axis=0)
    sides = inside(np.array([(c + OUTSIDE_M * n)[[0, 2]], (c - OUTSIDE_M * n)[[0, 2]]]))
    return bool(sides[0] != sides[1])


def bay_panes(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Per face of a BayWindow mesh: is it glass (see the module notes)."""
    v = np.asarray(vertices, np.float64)
    f = np.asarray(faces, np.int64)
    n, area = face_normals(v, f)
    c = v[f].mean(axis=1)
    flat = np.abs(n[:, 1]) > FLAT
    y0, y1 = float(v[:, 1].min()), float(v[:, 1].max())
    mid = 0.5 * (y0 + y1)
    # The sill / seat board's top: the highest up-facing flat face in the lower half; the header's
    # underside: the lowest down-facing one in the upper half.
    ups = c[flat & (n[:, 1] > 0) & (c[:, 1] < mid), 1]
    downs = c[flat & (n[:, 1] < 0) & (c[:, 1] > mid), 1]
    sill = float(ups.max()) if len(ups) else y0
    header = float(downs.min()) if len(downs) else y1
    pane = np.zeros(len(f), bool)
    upright = np.flatnonzero(~flat & (area > 0))
    if not len(upright):
        return pane
    # Patches: faces sharing a plane (normal up to sign, offset within _PLANE_M).
    nu = n[upright] * np.where(n[upright, 0] + 1e-6 * n[upright, 2] < 0, -1.0, 1.0)[:, None]
    offset = np.einsum("ij,ij->i", nu, c[upright])
    key = np.round(np.column_stack([nu * 50.0, offset / _PLANE_M])).astype(np.int64)
    _, plane = np.unique(key, axis=0, return_inverse=True)
    patch = _components(v, f[upright], plane.reshape(-1))
    for p in np.unique(patch):
        idx = upright[patch == p]
        pts = v[np.unique(f[idx])]
        normal = nu[patch == p][0]
        along = np.array([-normal[2], 0.0, normal[0]])
        width = float(np.ptp(pts @ along)) if np.linalg.norm(along) > 0 else 0.0
        lo, hi = float(pts[:, 1].min()), float(pts[:, 1].max())
        if width > FRAME_M and hi - lo > FRAME_M and lo >= sill - _PLANE_M and hi <= header + _PLANE_M:
            pane[idx] = True
    return pane


def _components(v: np.ndarray, faces: np.ndarray, plane: np.ndarray) -> np.ndarray:
    """Per face: its patch, faces of one plane joined where they share a corner (to the millimetre)."""
    corner = np.round(v[faces] / 1e-3).astype(np.int64).reshape(-1, 3)
    _, point = np.unique(corner, axis=0, return_inverse=True)
    point = point.reshape(-1, 3)
    parent = np.arange(len(faces))

    def root(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = int(parent[i])
        return i

    first: dict[tuple[int, int], int] = {}
    for i in range(len(faces)):
        for q in point[i]:
            j = first.setdefault((int(plane[i]), int(q)), i)
            ri, rj = root(i), root(j)
            if ri != rj:
                parent[ri] = rj
    return np.array([root(i) for i in range(len(faces))])
