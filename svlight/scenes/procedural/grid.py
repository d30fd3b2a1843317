"""The room grid both procedural styles start from: rooms, wall segments, door and window holes, lamp tints.

Rooms are the first n cells, row-major, of a grid with random column widths and row depths (so
neighbouring rooms share whole walls); each grid wall segment is emitted once, owned by the lower
room index and facing it. The draws happen in a fixed order: ``boxes`` and ``homes`` call these
functions in sequence on one generator, so moving a draw changes every house.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from svlight.scenes.procedural.params import ProceduralParams
from svlight.scenes.procedural.walls import Rect2

_LUMA = np.array([0.2126, 0.7152, 0.0722])
_WARM_WHITE = np.array([1.0, 0.78, 0.56])
_COOL_WHITE = np.array([0.80, 0.88, 1.0])


@dataclass
class Wall:
    owner: int
    other: int  # -1 for an exterior wall
    start: tuple[float, float]  # (x, z)
    end: tuple[float, float]
    facing: tuple[float, float, float]
    holes: list[Rect2]
    hole_kinds: list[str]

    @property
    def length(self) -> float:
        return float(np.hypot(self.end[0] - self.start[0], self.end[1] - self.start[1]))


def grid_layout(rng: np.random.Generator, params: ProceduralParams):
    """(cells [(row, col)], column edges x, row edges z, ceiling height)."""
    if params.n_rooms is not None and params.n_rooms > 0:
        n = int(params.n_rooms)
    else:
        lo, hi = int(params.min_rooms), int(max(params.min_rooms, params.max_rooms))
        n = int(rng.integers(lo, hi + 1))
    ncols = int(rng.integers(1, n + 1))
    nrows = -(-n // ncols)
    # Row-major fill keeps the rooms connected: a partial last row starts at column 0.
    cells = [(i // ncols, i % ncols) for i in range(n)]
    widths = rng.uniform(*params.room_size, size=ncols)
    depths = rng.uniform(*params.room_size, size=nrows)
    xs = [0.0, *np.round(np.cumsum(widths), 4).tolist()]
    zs = [0.0, *np.round(np.cumsum(depths), 4).tolist()]
    height = round(float(rng.uniform(*params.room_height)), 4)
    return cells, xs, zs, height


def grid_walls(cells: list[tuple[int, int]], xs: list[float], zs: list[float]) -> list[Wall]:
    """Every grid segment bordering at least one room, once."""
    index = {rc: i for i, rc in enumerate(cells)}
    nrows = max(r for r, _ in cells) + 1
    ncols = len(xs) - 1
    walls: list[Wall] = []
    for c in range(ncols + 1):  # lines x = xs[c]; the wall runs along +z
        for r in range(nrows):
            a, b = index.get((r, c - 1), -1), index.get((r, c), -1)
            walls += wall_segment(a, b, (xs[c], zs[r]), (xs[c], zs[r + 1]), (-1.0, 0.0, 0.0))
    for r in range(nrows + 1):  # lines z = zs[r]; the wall runs along +x
        for c in range(ncols):
            a, b = index.get((r - 1, c), -1), index.get((r, c), -1)
            walls += wall_segment(a, b, (xs[c], zs[r]), (xs[c + 1], zs[r]), (0.0, 0.0, -1.0))
    return walls


def wall_segment(a: int, b: int, start, end, toward_a) -> list[Wall]:
    """The wall between cell a (on the ``toward_a`` side) and cell b, either may be -1."""
    if a < 0 and b < 0:
        return []
    toward_b = tuple(-t for t in toward_a)
    if a >= 0 and b >= 0:
        owner, other = min(a, b), max(a, b)
        facing = toward_a if owner == a else toward_b
    else:
        owner, other = (a, -1) if a >= 0 else (b, -1)
        facing = toward_a if a >= 0 else toward_b
    return [Wall(owner, other, start, end, facing, [], [])]


def cut_openings(rng: np.random.Generator, walls: list[Wall], height: float, params: ProceduralParams) -> None:
    """A door in every shared wall; windows in exterior walls, at least one per house."""
    exterior = []
    for wall in walls:
        if wall.other >= 0:
            wall.holes.append(door_hole(rng, wall.length, height))
            wall.hole_kinds.append("door")
        else:
            exterior.append(wall)
            if rng.random() < params.window_probability:
                hole = window_hole(rng, wall.length, height)
                if hole is not None:
                    wall.holes.append(hole)
                    wall.hole_kinds.append("window")
    if not any("window" in w.hole_kinds for w in exterior):
        # Guarantee one: try the exterior walls in a random order until one is long enough.
        for k in rng.permutation(len(exterior)):
            hole = window_hole(rng, exterior[k].length, height)
            if hole is not None:
                exterior[k].holes.append(hole)
                exterior[k].hole_kinds.append("window")
                break


def door_hole(rng: np.random.Generator, length: float, height: float) -> Rect2:
    w = min(float(rng.uniform(0.85, 0.95)), length - 0.1)
    h = min(float(rng.uniform(2.0, 2.15)), height - 0.2)
    margin = max(0.05, min(0.3, (length - w) / 2))
    u0 = margin + float(rng.uniform(0.0, 1.0)) * max(0.0, length - 2 * margin - w)
    return (u0, 0.0, u0 + w, h)


def window_hole(rng: np.random.Generator, length: float, height: float) -> Rect2 | None:
    max_w = min(1.8, length - 0.8)
    sill = float(rng.uniform(0.8, 1.0))
    top = min(sill + float(rng.uniform(0.9, 1.4)), height - 0.25)
    if max_w < 0.5 or top - sill < 0.4:
        return None
    w = float(rng.uniform(min(0.8, max_w), max_w))
    u0 = 0.4 + float(rng.uniform(0.0, 1.0)) * max(0.0, length - 0.8 - w)
    return (u0, sill, u0 + w, top)


def lamp_emission(rng: np.random.Generator, params: ProceduralParams) -> tuple[float, float, float]:
    """Base radiance times a warm-to-cool white tint of unit luminance."""
    tint = _WARM_WHITE + rng.uniform(0.0, 1.0) * (_COOL_WHITE - _WARM_WHITE)
    tint = tint / float(_LUMA @ tint)
    return tuple(float(c) for c in params.light_base_radiance * tint)
