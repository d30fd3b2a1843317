"""Walkable floor, an inside test and rooms, found by ray casting (for scenes that give none).

Rules (docs/pipeline.md, "Floor, inside, rooms"):

* **Crossings**: a vertical line at (x, z) is followed upward from below the scene; every surface
  it passes is a crossing, *horizontal* when its normal is within ``FLOOR_SLOPE_DEG`` of vertical.
* **Inside**: a point is inside the house when at least ``min_inside`` of ``INSIDE_DIRECTIONS`` rays
  cast in all directions (a Fibonacci sphere) hit geometry; windows are holes, so a room with
  windows still passes while a point outside, or under the floor, sees the open sky sideways.
* **Walkable floor**: a horizontal crossing with another crossing (the ceiling) at least
  ``min_headroom`` above it and the point between them (``TEST_HEIGHT_M`` above the floor, or
  half-way up a lower room) inside. Outlier geometry below the house is a horizontal surface too,
  but the point above it is outside; a table top has too little headroom.
* **Rooms** (when the source has none): the scene's footprint is cut into square cells; walkable
  (cell, floor) nodes join when neighbours have floor and ceiling heights within ``LEVEL_TOLERANCE_M``
  and horizontal rays between their centres ``LINK_HEIGHT_M`` above the floor and ``LINTEL_GAP_M``
  below the ceiling are unobstructed: walls block both, a door's lintel the upper one.
  Only cells at least ``core_clearance`` from every wall (horizontally) take part, so openings
  narrower than twice that split rooms even in thick walls without a lintel. Connected components of
  at least ``min_room_area`` are the rooms; cameras stand on their cells.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mitsuba as mi
import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from svlight.mitsuba.raycast import cast_rays

FLOOR_SLOPE_DEG = 20.0
INSIDE_DIRECTIONS = 256  # a 64-ray estimate moved by ±6% and flipped points at open fronts across the threshold
TEST_HEIGHT_M = 1.2
LINK_HEIGHT_M = 1.2
LINTEL_GAP_M = 0.15  # below the ceiling: a door's lintel blocks a link there, an open-plan room does not
LEVEL_TOLERANCE_M = 0.25
MAX_CROSSINGS = 12
STEP_M = 1e-4  # restart a followed ray this far past its last hit
MAX_CELLS_PER_AXIS = 48
CLEARANCE_DIRECTIONS = 16


def sphere_directions(count: int = INSIDE_DIRECTIONS) -> np.ndarray:
    """``count`` near-uniform unit directions (Fibonacci sphere), float64 ``[count, 3]``."""
    i = np.arange(count) + 0.5
    y = 1.0 - 2.0 * i / count
    r = np.sqrt(np.maximum(0.0, 1.0 - y * y))
    phi = np.pi * (3.0 - np.sqrt(5.0)) * i
    return np.stack([r * np.cos(phi), y, r * np.sin(phi)], axis=1)


def inside_fraction(scene: mi.Scene, points: np.ndarray, directions: int = INSIDE_DIRECTIONS) -> np.ndarray:
    """Per point, the fraction of rays in all directions that hit geometry, float64 ``[N]``."""
    p = np.asarray(points, np.float64).reshape(-1, 3)
    if len(p) == 0:
        return np.zeros(0)
    d = sphere_directions(directions)
    hits = cast_rays(scene, np.repeat(p, len(d), axis=0), np.tile(d, (len(p), 1)))
    return hits.hit.reshape(len(p), len(d)).mean(axis=1)


def horizontal_clearance(scene: mi.Scene, points: np.ndarray, directions: int = CLEARANCE_DIRECTIONS) -> np.ndarray:
    """Per point, the distance to the nearest surface along ``directions`` horizontal rays (inf if none)."""
    p = np.asarray(points, np.float64).reshape(-1, 3)
    if len(p) == 0:
        return np.zeros(0)
    a = 2.0 * np.pi * np.arange(directions) / directions
    d = np.stack([np.cos(a), np.zeros_like(a), np.sin(a)], axis=1)
    hits = cast_rays(scene, np.repeat(p, len(d), axis=0), np.tile(d, (len(p), 1)))
    return hits.t.reshape(len(p), len(d)).min(axis=1)


def vertical_crossings(scene: mi.Scene, xz: np.ndarray, y_start: float,
                       max_crossings: int = MAX_CROSSINGS) -> tuple[np.ndarray, np.ndarray]:
    """Heights of the surfaces above ``(x, y_start, z)`` in rising order and whether each is horizontal.

    Returns ``y`` float64 ``[N, K]`` (NaN past the last crossing) and ``horizontal`` bool ``[N, K]``.
    """
    xz = np.asarray(xz, np.float64).reshape(-1, 2)
    n = len(xz)
    ys, flat = np.full((n, max_crossings), np.nan), np.zeros((n, max_crossings), bool)
    origin = np.stack([xz[:, 0], np.full(n, float(y_start)), xz[:, 1]], axis=1)
    alive = np.arange(n)
    cos_slope = np.cos(np.radians(FLOOR_SLOPE_DEG))
    up = np.array([[0.0, 1.0, 0.0]])
    for k in range(max_crossings):
        if len(alive) == 0:
            break
        hits = cast_rays(scene, origin[alive], np.repeat(up, len(alive), axis=0))
        alive = alive[hits.hit]
        ys[alive, k] = hits.position[hits.hit, 1]
        flat[alive, k] = np.abs(hits.normal[hits.hit, 1]) >= cos_slope
        origin[alive, 1] = ys[alive, k] + STEP_M
    return ys, flat


def walkable_floors(scene: mi.Scene, xz: np.ndarray, y_start: float, *, min_headroom: float = 2.0,
                    min_inside: float = 0.7) -> tuple[np.ndarray, np.ndarray]:
    """Walkable floors above each ``(x, z)``: ``floor`` and ``ceiling`` heights ``[N, K]``, NaN elsewhere."""
    ys, flat = vertical_crossings(scene, xz, y_start)
    gap = np.concatenate([ys[:, 1:] - ys[:, :-1], np.full((len(ys), 1), np.nan)], axis=1)
    candidate = flat & (gap >= min_headroom)  # NaN gaps (nothing above) compare False
    rows, cols = np.nonzero(candidate)
    xz = np.asarray(xz, np.float64).reshape(-1, 2)
    test_y = ys[rows, cols] + np.minimum(TEST_HEIGHT_M, gap[rows, cols] / 2.0)
    points = np.stack([xz[rows, 0], test_y, xz[rows, 1]], axis=1)
    ok = inside_fraction(scene, points) >= min_inside
    floor, ceiling = np.full(ys.shape, np.nan), np.full(ys.shape, np.nan)
    floor[rows[ok], cols[ok]] = ys[rows[ok], cols[ok]]
    ceiling[rows[ok], cols[ok]] = ys[rows[ok], cols[ok] + 1]
    return floor, ceiling


def floor_under(floors: np.ndarray, ceilings: np.ndarray, y_lo: float, y_hi: float) -> tuple[float, float] | None:
    """The lowest walkable (floor, ceiling) of one column with ``y_lo <= floor <= y_hi``, or None."""
    ok = np.isfinite(floors) & (floors >= y_lo) & (floors <= y_hi)
    if not ok.any():
        return None
    k = int(np.argmax(ok))
    return float(floors[k]), float(ceilings[k])


@dataclass
class FoundRoom:
    """A room found by ``find_rooms``: its cells' centres (x, z), floor and ceiling heights."""

    index: int
    cells: np.ndarray  # float64 [M, 2] cell centres (x, z)
    clearance: np.ndarray  # float64 [M] horizontal clearance at camera height
    floor_y: float
    ceiling_y: float
    cell_size: float
    bbox_min: tuple[float, float, float] = field(default=(0.0, 0.0, 0.0))
    bbox_max: tuple[float, float, float] = field(default=(0.0, 0.0, 0.0))

    @property
    def area(self) -> float:
        return float(len(self.cells) * self.cell_size**2)


def find_rooms(scene: mi.Scene, bbox: tuple[np.ndarray, np.ndarray], *, min_headroom: float = 2.0,
               min_inside: float = 0.7, min_room_area: float = 1.0, core_clearance: float = 0.5,
               cell_size: float = 0.25) -> list[FoundRoom]:
    """Rooms of a scene without any: connected walkable floor cells (see the module notes), largest first."""
    lo, hi = np.asarray(bbox[0], np.float64), np.asarray(bbox[1], np.float64)
    cell = max(cell_size, float(max(hi[0] - lo[0], hi[2] - lo[2])) / MAX_CELLS_PER_AXIS)
    nx, nz = max(1, int(np.ceil((hi[0] - lo[0]) / cell))), max(1, int(np.ceil((hi[2] - lo[2]) / cell)))
    gx, gz = np.meshgrid(lo[0] + (np.arange(nx) + 0.5) * cell, lo[2] + (np.arange(nz) + 0.5) * cell, indexing="ij")
    xz = np.stack([gx.ravel(), gz.ravel()], axis=1)
    floors, ceilings = walkable_floors(scene, xz, lo[1] - 1.0, min_headroom=min_headroom, min_inside=min_inside)
    col, lev = np.nonzero(np.isfinite(floors))
    fy, cy = floors[col, lev], ceilings[col, lev]
    points = np.stack([xz[col, 0], fy + np.minimum(LINK_HEIGHT_M, (cy - fy) / 2.0), xz[col, 1]], axis=1)
    clearance = horizontal_clearance(scene, points)
    core = clearance >= core_clearance  # doorways are narrower: rooms split there
    col, lev, fy, cy, clearance = col[core], lev[core], fy[core], cy[core], clearance[core]
    if len(col) == 0:
        return []
    ix, iz = col // nz, col % nz
    by_col: dict[int, list[int]] = {}
    for i, c in enumerate(col):
        by_col.setdefault(int(c), []).append(i)
    pairs = []
    for i in range(len(col)):
        for dx, dz in ((1, 0), (0, 1)):
            jx, jz = ix[i] + dx, iz[i] + dz
            if jx >= nx or jz >= nz:
                continue
            for j in by_col.get(int(jx * nz + jz), []):
                if abs(fy[j] - fy[i]) <= LEVEL_TOLERANCE_M and abs(cy[j] - cy[i]) <= LEVEL_TOLERANCE_M:
                    pairs.append((i, j))
    links = np.asarray(pairs, np.int64).reshape(-1, 2)
    for height in ("link", "lintel"):
        if not len(links):
            break
        a, b = links[:, 0], links[:, 1]
        y = fy[a] + LINK_HEIGHT_M if height == "link" else np.minimum(cy[a], cy[b]) - LINTEL_GAP_M
        start = np.stack([xz[col[a], 0], y, xz[col[a], 1]], axis=1)
        end = np.stack([xz[col[b], 0], y, xz[col[b], 1]], axis=1)
        hits = cast_rays(scene, start, end - start)
        links = links[hits.t >= cell * (1.0 - 1e-6)]
    graph = coo_matrix((np.ones(len(links)), (links[:, 0], links[:, 1])), shape=(len(col), len(col)))
    n_comp, comp = connected_components(graph, directed=False)
    rooms = []
    for c in range(n_comp):
        members = np.nonzero(comp == c)[0]
        if len(members) * cell * cell < min_room_area:
            continue
        cells = xz[col[members]]
        f, ceil = float(np.median(fy[members])), float(np.median(cy[members]))
        rooms.append(FoundRoom(-1, cells, clearance[members], f, ceil, cell,
                               (float(cells[:, 0].min() - cell / 2), f, float(cells[:, 1].min() - cell / 2)),
                               (float(cells[:, 0].max() + cell / 2), ceil, float(cells[:, 1].max() + cell / 2))))
    rooms.sort(key=lambda r: (-len(r.cells), r.bbox_min))
    for i, r in enumerate(rooms):
        r.index = i
    return rooms


HEADROOM_SHARE = 0.8  # of the scene's height: a 2 m box still has a floor, a table top in a 2.2 m room does not
CLEARANCE_SHARE = 0.15  # of the scene's narrower horizontal extent
ROOM_AREA_SHARE = 0.05  # of the scene's footprint
CELLS_ACROSS_MIN = 32  # cells across the narrower extent (at most ``cell_size`` wide)


@dataclass(frozen=True)
class FloorRules:
    """The floor, room and clearance rules for one scene (``scaled_floor_rules``)."""

    min_headroom: float = 2.0
    min_wall_distance: float = 0.5
    min_room_area: float = 1.0
    min_inside: float = 0.7
    cell_size: float = 0.25
    height_scale: float = 1.0  # camera heights are multiplied by this (a small room's viewer is shorter)


def scaled_floor_rules(bbox: tuple[np.ndarray, np.ndarray], *, min_headroom: float = 2.0,
                       min_wall_distance: float = 0.5, min_room_area: float = 1.0, min_inside: float = 0.7,
                       cell_size: float = 0.25) -> FloorRules:
    """The rules scaled to a scene smaller than a house; the configured values are the caps.

    Headroom is at most ``HEADROOM_SHARE`` of the scene's height, wall clearance at most
    ``CLEARANCE_SHARE`` of its narrower horizontal extent, the smallest room at most
    ``ROOM_AREA_SHARE`` of its footprint, and cells at most 1/``CELLS_ACROSS_MIN`` of the narrower
    extent; camera heights shrink with the headroom. A house-sized scene keeps the configured values.
    """
    lo, hi = np.asarray(bbox[0], np.float64), np.asarray(bbox[1], np.float64)
    size = np.maximum(hi - lo, 1e-6)
    narrow = float(min(size[0], size[2]))
    headroom = min(min_headroom, HEADROOM_SHARE * float(size[1]))
    return FloorRules(
        min_headroom=headroom,
        min_wall_distance=min(min_wall_distance, CLEARANCE_SHARE * narrow),
        min_room_area=min(min_room_area, ROOM_AREA_SHARE * float(size[0] * size[2])),
        min_inside=min_inside,
        cell_size=min(cell_size, narrow / CELLS_ACROSS_MIN),
        height_scale=headroom / min_headroom if min_headroom > 0 else 1.0,
    )
