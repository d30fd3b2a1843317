"""Procedural houses in two styles: ``homes`` (furnished, textured; ``svlight.scenes.homes``) and
``boxes`` (the original plain box rooms, kept for the committed smoke house), described here.

``generate_house`` is deterministic for a seed (one ``numpy.random.default_rng(seed)``
drives every draw, in a fixed order). Layout:

- rooms are the first n cells, row-major, of a grid with random column widths and row
  depths (so neighbouring rooms share whole walls); one ceiling height per house;
- each grid wall segment is emitted once: a shared wall (owned by the lower room index,
  facing it) gets a door opening, an exterior wall (facing its room) gets a window
  opening with ``window_probability`` and a ``window`` patch filling it (the renderer
  treats windows as portals to the outdoor panorama); at least one window per house;
- furniture footprints avoid each other and the clearance in front of doors/windows;
- ceiling lights are small emissive quads 1 cm below the ceiling facing down.

Architectural surfaces face into their room (a shared wall faces its owner): renderers
should treat geometry as two-sided.
"""

from __future__ import annotations

import colorsys
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from svlight.scenes.furniture import KINDS, Piece, place, sample_piece, table
from svlight.scenes.record import Room, SceneRecord, Shape
from svlight.scenes.walls import Mesh, Rect2, hole_footprints, opening_mesh, rectangle, wall_frame, wall_mesh, wall_point

GENERATOR_VERSION = 2  # bump when the same (params, seed) would give a different house

_LUMA = np.array([0.2126, 0.7152, 0.0722])
_WARM_WHITE = np.array([1.0, 0.78, 0.56])
_COOL_WHITE = np.array([0.80, 0.88, 1.0])
_GAP = 0.10  # between furniture footprints, m
_WALL_GAP = 0.02  # between a wall and the back of a piece placed against it, m
_DOOR_CLEARANCE = 0.9  # free depth in front of a door, m
_WINDOW_CLEARANCE = 0.5
_LIGHT_DROP = 0.01  # ceiling lights hang this far below the ceiling, m


@dataclass(frozen=True)
class ProceduralParams:
    min_rooms: int = 1
    max_rooms: int = 4
    room_size: tuple[float, float] = (3.0, 6.0)  # column width / row depth range, m
    room_height: tuple[float, float] = (2.5, 3.0)
    furniture_per_room: tuple[int, int] = (6, 14)
    window_probability: float = 0.6  # per exterior wall
    lamp_probability: float = 0.3
    light_base_radiance: float = 0.05
    lights_per_room: tuple[int, int] = (1, 2)
    n_rooms: int | None = None  # force a room count
    style: str = "homes"  # "homes" (svlight.scenes.homes) or "boxes" (plain box rooms, below)
    l_shape_probability: float = 0.4  # homes: per room with a free exterior corner
    glass_panes: bool = True  # homes: a thin glass pane in every window


@dataclass
class _Wall:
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


def params_to_json(params: ProceduralParams) -> dict[str, Any]:
    """Params as canonical JSON-able data (tuples as lists)."""
    return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(params).items()}


def generate_house(house_id: str, seed: int, params: ProceduralParams = ProceduralParams()) -> SceneRecord:
    """One procedural house; the same (seed, params) always gives the same record."""
    if params.style == "homes":
        from svlight.scenes.homes import generate_homes

        return generate_homes(house_id, seed, params)
    if params.style != "boxes":
        raise ValueError(f"procedural style {params.style!r} is not one of homes, boxes")
    rng = np.random.default_rng(seed)
    cells, xs, zs, height = _layout(rng, params)
    rooms = [
        Room(i, f"room{i}", (xs[c], 0.0, zs[r]), (xs[c + 1], height, zs[r + 1])) for i, (r, c) in enumerate(cells)
    ]
    walls = _walls(cells, xs, zs)
    _cut_openings(rng, walls, height, params)

    shapes: list[Shape] = []
    wall_colour = [_grey_tinted(rng, 0.5, 0.8) for _ in rooms]
    for room in rooms:
        shapes += _floor_and_ceiling(rng, room)
    wall_shapes, openings = _wall_shapes(walls, height, wall_colour)
    shapes += wall_shapes
    pieces_meta: list[dict[str, Any]] = []
    for room in rooms:
        furniture, pieces = _furniture_shapes(rng, room, _clearance_zones(walls, room.index), params)
        shapes += furniture + _ceiling_lights(rng, room, params)
        pieces_meta += pieces

    meta = {
        "generator": "svlight.scenes.procedural",
        "generator_version": GENERATOR_VERSION,
        "seed": int(seed),
        "params": params_to_json(params),
        "grid": {"cells": [list(rc) for rc in cells], "x": xs, "z": zs, "height": height},
        "openings": openings,
        "pieces": pieces_meta,
    }
    return SceneRecord(house_id=house_id, source="procedural", shapes=shapes, rooms=rooms, meta=meta)


def _wall_shapes(walls: list[_Wall], height: float, colours: list[tuple[float, float, float]]):
    """(wall and window shapes, opening records for meta) of every wall, each emitted once."""
    shapes: list[Shape] = []
    openings: list[dict[str, Any]] = []
    wall_count = [0] * len(colours)
    for wall in walls:
        mesh = wall_mesh(wall.start, wall.end, 0.0, height, wall.holes, wall.facing)
        name = f"room{wall.owner}_wall_{wall_count[wall.owner]}"
        wall_count[wall.owner] += 1
        shapes.append(_shape(name, "wall", mesh, colours[wall.owner], room=wall.owner))
        for k, (hole, kind) in enumerate(zip(wall.holes, wall.hole_kinds)):
            entry = {"kind": kind, "rooms": [wall.owner] + ([wall.other] if wall.other >= 0 else []),
                     "wall": name, "corners": _hole_corners(wall, hole)}
            if kind == "window":
                entry["shape"] = f"window_{sum(o['kind'] == 'window' for o in openings)}"
                patch = opening_mesh(wall.start, wall.end, 0.0, height, wall.holes, k, wall.facing)
                shapes.append(_shape(entry["shape"], "window", patch, (0.0, 0.0, 0.0), room=wall.owner))
            openings.append(entry)
    return shapes, openings


def _furniture_shapes(rng: np.random.Generator, room: Room, zones, params: ProceduralParams):
    """(part shapes, piece records for meta) of one room's furniture."""
    shapes: list[Shape] = []
    pieces: list[dict[str, Any]] = []
    counters: dict[str, int] = {}
    for piece in _furnish(rng, room, zones, params):
        n = counters.get(piece.kind, 0)
        counters[piece.kind] = n + 1
        pname = f"room{room.index}_{piece.kind}_{n}"
        colour = _furniture_colour(rng, piece.kind)
        for part in piece.parts:
            emission = _emission(rng, params) if part.emissive else (0.0, 0.0, 0.0)
            refl = (0.8, 0.8, 0.8) if part.emissive else colour
            shapes.append(_shape(f"{pname}_{part.name}", part.label, part.mesh(), refl, emission, room.index))
        x0, z0, x1, z1 = piece.footprint()
        pieces.append({"name": pname, "kind": piece.kind, "room": room.index,
                       "bbox_min": [x0, 0.0, z0], "bbox_max": [x1, piece.height(), z1]})
    return shapes, pieces


# -- layout ---------------------------------------------------------------------


def _layout(rng: np.random.Generator, params: ProceduralParams):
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


def _walls(cells: list[tuple[int, int]], xs: list[float], zs: list[float]) -> list[_Wall]:
    """Every grid segment bordering at least one room, once."""
    index = {rc: i for i, rc in enumerate(cells)}
    nrows = max(r for r, _ in cells) + 1
    ncols = len(xs) - 1
    walls: list[_Wall] = []
    for c in range(ncols + 1):  # lines x = xs[c]; the wall runs along +z
        for r in range(nrows):
            a, b = index.get((r, c - 1), -1), index.get((r, c), -1)
            walls += _segment(a, b, (xs[c], zs[r]), (xs[c], zs[r + 1]), (-1.0, 0.0, 0.0))
    for r in range(nrows + 1):  # lines z = zs[r]; the wall runs along +x
        for c in range(ncols):
            a, b = index.get((r - 1, c), -1), index.get((r, c), -1)
            walls += _segment(a, b, (xs[c], zs[r]), (xs[c + 1], zs[r]), (0.0, 0.0, -1.0))
    return walls


def _segment(a: int, b: int, start, end, toward_a) -> list[_Wall]:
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
    return [_Wall(owner, other, start, end, facing, [], [])]


def _cut_openings(rng: np.random.Generator, walls: list[_Wall], height: float, params: ProceduralParams) -> None:
    """A door in every shared wall; windows in exterior walls, at least one per house."""
    exterior = []
    for wall in walls:
        if wall.other >= 0:
            wall.holes.append(_door_hole(rng, wall.length, height))
            wall.hole_kinds.append("door")
        else:
            exterior.append(wall)
            if rng.random() < params.window_probability:
                hole = _window_hole(rng, wall.length, height)
                if hole is not None:
                    wall.holes.append(hole)
                    wall.hole_kinds.append("window")
    if not any("window" in w.hole_kinds for w in exterior):
        # Guarantee one: try the exterior walls in a random order until one is long enough.
        for k in rng.permutation(len(exterior)):
            hole = _window_hole(rng, exterior[k].length, height)
            if hole is not None:
                exterior[k].holes.append(hole)
                exterior[k].hole_kinds.append("window")
                break


def _door_hole(rng: np.random.Generator, length: float, height: float) -> Rect2:
    w = min(float(rng.uniform(0.85, 0.95)), length - 0.1)
    h = min(float(rng.uniform(2.0, 2.15)), height - 0.2)
    margin = max(0.05, min(0.3, (length - w) / 2))
    u0 = margin + float(rng.uniform(0.0, 1.0)) * max(0.0, length - 2 * margin - w)
    return (u0, 0.0, u0 + w, h)


def _window_hole(rng: np.random.Generator, length: float, height: float) -> Rect2 | None:
    max_w = min(1.8, length - 0.8)
    sill = float(rng.uniform(0.8, 1.0))
    top = min(sill + float(rng.uniform(0.9, 1.4)), height - 0.25)
    if max_w < 0.5 or top - sill < 0.4:
        return None
    w = float(rng.uniform(min(0.8, max_w), max_w))
    u0 = 0.4 + float(rng.uniform(0.0, 1.0)) * max(0.0, length - 0.8 - w)
    return (u0, sill, u0 + w, top)


def _hole_corners(wall: _Wall, hole: Rect2) -> list[list[float]]:
    origin, u, v, _ = wall_frame(wall.start, wall.end, 0.0, wall.facing)
    a0, b0, a1, b1 = hole
    return [wall_point(origin, u, v, a, b).tolist() for a, b in ((a0, b0), (a1, b0), (a1, b1), (a0, b1))]


# -- furniture -------------------------------------------------------------------


def _clearance_zones(walls: list[_Wall], room: int) -> list[tuple[float, float, float, float]]:
    """Footprints (x0, z0, x1, z1) in front of this room's doors and windows that stay free."""
    return hole_footprints(walls, room, _DOOR_CLEARANCE, _WINDOW_CLEARANCE, _GAP)


def _overlaps(a, b, gap: float = 0.0) -> bool:
    return a[0] < b[2] + gap and b[0] < a[2] + gap and a[1] < b[3] + gap and b[1] < a[3] + gap


def _furnish(rng: np.random.Generator, room: Room, zones, params: ProceduralParams) -> list[Piece]:
    lo, hi = params.furniture_per_room
    wanted = [str(rng.choice(KINDS)) for _ in range(int(rng.integers(lo, hi + 1)))]
    if rng.random() < params.lamp_probability:
        wanted.append("lamp")
    placed: list[Piece] = []
    for kind in wanted:
        piece = _try_place(rng, sample_piece(kind, rng), room, zones, placed)
        if piece is not None:
            placed.append(piece)
    if lo >= 1 and not placed:
        # Crowded by doors and windows: a small table still fits almost anywhere.
        piece = _try_place(rng, table(0.8, 0.6, 0.74), room, zones, placed, attempts=200)
        if piece is not None:
            placed.append(piece)
    return placed


def _try_place(rng: np.random.Generator, piece: Piece, room: Room, zones, placed: list[Piece],
               attempts: int = 40) -> Piece | None:
    x0, _, z0 = room.bbox_min
    x1, _, z1 = room.bbox_max
    for _ in range(attempts):
        k = int(rng.integers(0, 4))
        turned = place(piece, k, 0.0, 0.0)
        fx0, fz0, fx1, fz1 = turned.footprint()
        g = _WALL_GAP if piece.against_wall else 0.3
        tx_range = (x0 + g - fx0, x1 - g - fx1)
        tz_range = (z0 + g - fz0, z1 - g - fz1)
        if tx_range[0] > tx_range[1] or tz_range[0] > tz_range[1]:
            continue
        tx, tz = rng.uniform(*tx_range), rng.uniform(*tz_range)
        if piece.against_wall:
            # The back (local -z) turned by k quarter turns faces -z, -x, +z, +x: push it to that wall.
            tz = tz_range[0] if k == 0 else tz_range[1] if k == 2 else tz
            tx = tx_range[0] if k == 1 else tx_range[1] if k == 3 else tx
        candidate = place(piece, k, float(tx), float(tz))
        fp = candidate.footprint()
        if any(_overlaps(fp, z) for z in zones) or any(_overlaps(fp, p.footprint(), _GAP) for p in placed):
            continue
        return candidate
    return None


def _furniture_colour(rng: np.random.Generator, kind: str) -> tuple[float, float, float]:
    if kind == "lamp":
        g = float(rng.uniform(0.05, 0.3))
        return (g, g, g)
    h, s, v = rng.uniform(0.0, 1.0), rng.uniform(0.15, 0.7), rng.uniform(0.15, 0.7)
    return tuple(round(float(c), 6) for c in colorsys.hsv_to_rgb(h, s, v))


# -- surfaces and lights ---------------------------------------------------------


def _floor_and_ceiling(rng: np.random.Generator, room: Room) -> list[Shape]:
    (x0, _, z0), (x1, h, z1) = room.bbox_min, room.bbox_max
    dx, dz = x1 - x0, z1 - z0
    g = float(rng.uniform(0.25, 0.5))
    floor_col = tuple(float(np.clip(g * t, 0.2, 0.5)) for t in (1.0, rng.uniform(0.8, 1.0), rng.uniform(0.6, 1.0)))
    ceil_col = _grey_tinted(rng, 0.7, 0.9)
    floor = rectangle((x0, 0.0, z0), (0.0, 0.0, dz), (dx, 0.0, 0.0))  # faces +Y
    ceiling = rectangle((x0, h, z0), (dx, 0.0, 0.0), (0.0, 0.0, dz))  # faces -Y
    return [
        _shape(f"room{room.index}_floor", "floor", floor, floor_col, room=room.index),
        _shape(f"room{room.index}_ceiling", "ceiling", ceiling, ceil_col, room=room.index),
    ]


def _ceiling_lights(rng: np.random.Generator, room: Room, params: ProceduralParams) -> list[Shape]:
    (x0, _, z0), (x1, h, z1) = room.bbox_min, room.bbox_max
    lo, hi = params.lights_per_room
    placed: list[tuple[float, float, float, float]] = []
    shapes = []
    for _ in range(int(rng.integers(lo, hi + 1))):
        size = float(rng.uniform(0.3, 0.6))
        margin = min(0.5, 0.5 * ((x1 - x0) - size), 0.5 * ((z1 - z0) - size))
        for _ in range(40):
            cx = x0 + margin + float(rng.uniform(0.0, 1.0)) * max(0.0, (x1 - x0) - 2 * margin - size)
            cz = z0 + margin + float(rng.uniform(0.0, 1.0)) * max(0.0, (z1 - z0) - 2 * margin - size)
            fp = (cx, cz, cx + size, cz + size)
            if not any(_overlaps(fp, p, 0.2) for p in placed):
                placed.append(fp)
                quad = rectangle((cx, h - _LIGHT_DROP, cz), (size, 0.0, 0.0), (0.0, 0.0, size))  # faces -Y
                name = f"room{room.index}_light_{len(shapes)}"
                shapes.append(_shape(name, "light", quad, (0.8, 0.8, 0.8), _emission(rng, params), room.index))
                break
    return shapes


def _emission(rng: np.random.Generator, params: ProceduralParams) -> tuple[float, float, float]:
    """Base radiance times a warm-to-cool white tint of unit luminance."""
    tint = _WARM_WHITE + rng.uniform(0.0, 1.0) * (_COOL_WHITE - _WARM_WHITE)
    tint = tint / float(_LUMA @ tint)
    return tuple(float(c) for c in params.light_base_radiance * tint)


def _grey_tinted(rng: np.random.Generator, lo: float, hi: float) -> tuple[float, float, float]:
    g = float(rng.uniform(lo, hi))
    return tuple(float(np.clip(g * rng.uniform(0.94, 1.0), lo, hi)) for _ in range(3))


def _shape(name: str, label: str, mesh: Mesh, reflectance, emission=(0.0, 0.0, 0.0), room: int = -1) -> Shape:
    verts, faces = mesh
    return Shape(name=name, label=label, vertices=verts.astype(np.float32), faces=faces.astype(np.int32),
                 reflectance=tuple(float(c) for c in reflectance), emission=tuple(float(c) for c in emission),
                 room=room)
