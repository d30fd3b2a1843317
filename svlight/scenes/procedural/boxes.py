"""The ``boxes`` style of procedural houses: the original plain box rooms (kept for the committed smoke house).

Deterministic for a seed (one ``numpy.random.default_rng(seed)`` drives every draw, in a fixed
order). On the room grid of ``grid``: a shared wall gets a door opening, an exterior wall a
window opening with ``window_probability`` and a ``window`` patch filling it (the renderer treats
windows as portals to the outdoor panorama), at least one window per house; furniture footprints
avoid each other and the clearance in front of doors/windows; ceiling lights are small emissive
quads 1 cm below the ceiling facing down.

Architectural surfaces face into their room (a shared wall faces its owner): renderers
should treat geometry as two-sided.
"""

from __future__ import annotations

import colorsys
from typing import Any

import numpy as np

from svlight.scenes.procedural.furniture import KINDS, Piece, place, sample_piece, table
from svlight.scenes.procedural.grid import Wall, cut_openings, grid_layout, grid_walls, lamp_emission
from svlight.scenes.procedural.params import GENERATOR_VERSION, ProceduralParams, params_to_json
from svlight.scenes.procedural.walls import Mesh, Rect2, hole_footprints, opening_mesh, rectangle, wall_frame
from svlight.scenes.procedural.walls import wall_mesh, wall_point
from svlight.scenes.record import Room, SceneRecord, Shape

_GAP = 0.10  # between furniture footprints, m
_WALL_GAP = 0.02  # between a wall and the back of a piece placed against it, m
_DOOR_CLEARANCE = 0.9  # free depth in front of a door, m
_WINDOW_CLEARANCE = 0.5
_LIGHT_DROP = 0.01  # ceiling lights hang this far below the ceiling, m


def _wall_shapes(walls: list[Wall], height: float, colours: list[tuple[float, float, float]]):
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
            emission = lamp_emission(rng, params) if part.emissive else (0.0, 0.0, 0.0)
            refl = (0.8, 0.8, 0.8) if part.emissive else colour
            shapes.append(_shape(f"{pname}_{part.name}", part.label, part.mesh(), refl, emission, room.index))
        x0, z0, x1, z1 = piece.footprint()
        pieces.append({"name": pname, "kind": piece.kind, "room": room.index,
                       "bbox_min": [x0, 0.0, z0], "bbox_max": [x1, piece.height(), z1]})
    return shapes, pieces


def generate_boxes(house_id: str, seed: int, params: ProceduralParams = ProceduralParams()) -> SceneRecord:
    """One house of plain box rooms; the same (seed, params) always gives the same record."""
    rng = np.random.default_rng(seed)
    cells, xs, zs, height = grid_layout(rng, params)
    rooms = [
        Room(i, f"room{i}", (xs[c], 0.0, zs[r]), (xs[c + 1], height, zs[r + 1])) for i, (r, c) in enumerate(cells)
    ]
    walls = grid_walls(cells, xs, zs)
    cut_openings(rng, walls, height, params)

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


def _hole_corners(wall: Wall, hole: Rect2) -> list[list[float]]:
    origin, u, v, _ = wall_frame(wall.start, wall.end, 0.0, wall.facing)
    a0, b0, a1, b1 = hole
    return [wall_point(origin, u, v, a, b).tolist() for a, b in ((a0, b0), (a1, b0), (a1, b1), (a0, b1))]


# -- furniture -------------------------------------------------------------------


def _clearance_zones(walls: list[Wall], room: int) -> list[tuple[float, float, float, float]]:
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
                shapes.append(_shape(name, "light", quad, (0.8, 0.8, 0.8), lamp_emission(rng, params), room.index))
                break
    return shapes


def _grey_tinted(rng: np.random.Generator, lo: float, hi: float) -> tuple[float, float, float]:
    g = float(rng.uniform(lo, hi))
    return tuple(float(np.clip(g * rng.uniform(0.94, 1.0), lo, hi)) for _ in range(3))


def _shape(name: str, label: str, mesh: Mesh, reflectance, emission=(0.0, 0.0, 0.0), room: int = -1) -> Shape:
    verts, faces = mesh
    return Shape(name=name, label=label, vertices=verts.astype(np.float32), faces=faces.astype(np.int32),
                 reflectance=tuple(float(c) for c in reflectance), emission=tuple(float(c) for c in emission),
                 room=room)
