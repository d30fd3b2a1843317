"""The "homes" style of procedural houses: furnished, textured rooms of several shapes and heights.

Layout (``generate_homes``; one ``numpy.random.default_rng(seed)`` drives every draw in a fixed
order, so a seed always gives the same house):

- rooms are the first n cells, row-major, of a grid with random column widths and row depths
  (neighbours share whole walls); every room has its own ceiling height; a room with a free
  exterior corner is made L-shaped with ``l_shape_probability`` (the corner is cut out: two
  shortened exterior walls, two new ones around the notch);
- a wall shared by two rooms rises to the taller ceiling and gets a doorway with an open door
  leaf (hinged at one jamb, swung 90° into the owning room); exterior walls get windows
  (standard, tall or small) with ``window_probability``, at least one per house: the opening is
  the "window" patch (the renderer leaves it open to the outdoor panorama), framed by a painted
  frame and sill, glazed (``glass_panes``) by one thin-glass sheet per light in the frame's
  outer plane, just outside the wall plane, with nothing opaque outside the glass;
- each room has a kind (living, bedroom, dining, study) and a program of furniture groups from
  ``svlight.scenes.procedural.furniture_library`` (a sofa with its coffee table, a bed with nightstands and
  table lamps, a dining table with chairs around it, a desk with its chair, shelves with books,
  cabinets, plants, rugs, pictures, floor lamps); each group is placed against a wall or free,
  by quarter turns, with its 3D box clear of the others, of the doors' swing, of windows and of
  the L notch;
- lights: ``lights_per_room`` ceiling fixtures (flush panels 1 cm below the ceiling or pendant
  lamps; the dining table gets a pendant above it) plus the program's floor and table lamps,
  whose shades are the emitters; every emitter is ``light_base_radiance`` times a warm-to-cool
  white of unit luminance;
- materials and textures come from ``svlight.scenes.procedural.finishes`` (one palette per house, a floor,
  wall and ceiling finish per room); textured shapes carry planar UVs in metres.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from svlight.scenes.procedural import furniture_library as lib
from svlight.scenes.procedural.furniture import Piece, place
from svlight.scenes.procedural.grid import Wall, door_hole, grid_layout, grid_walls, lamp_emission
from svlight.scenes.procedural.params import params_to_json
from svlight.scenes.procedural.finishes import Finish, TextureBank, add_finish, ceiling_finish, floor_finish, house_palette
from svlight.scenes.procedural.finishes import wall_finish
from svlight.scenes.record import Room, SceneRecord, Shape
from svlight.scenes.procedural.walls import Mesh, Rect2, box_mesh, merge_meshes, opening_mesh, planar_uvs, rectangle, wall_frame
from svlight.scenes.procedural.walls import hole_footprints, wall_mesh, wall_point

ROOM_KINDS = ("living", "bedroom", "dining", "study")
# (item, probability) in the order they are tried; items are furniture_library.build names.
PROGRAMS: dict[str, tuple[tuple[str, float], ...]] = {
    "living": (("sofa", 1.0), ("armchair", 0.8), ("shelf", 0.8), ("plant", 0.8), ("picture", 0.9), ("rug", 0.7),
               ("cabinet", 0.6), ("floor_lamp", 0.6), ("side_table", 0.5), ("armchair", 0.4), ("picture", 0.6),
               ("plant", 0.4)),
    "bedroom": (("bed", 1.0), ("wardrobe", 0.8), ("picture", 0.8), ("plant", 0.6), ("rug", 0.6), ("desk", 0.4),
                ("armchair", 0.4), ("shelf", 0.5), ("picture", 0.5), ("plant", 0.3)),
    "dining": (("dining", 1.0), ("cabinet", 0.8), ("picture", 0.8), ("plant", 0.7), ("shelf", 0.5),
               ("picture", 0.5), ("cabinet", 0.4), ("rug", 0.3), ("plant", 0.3)),
    "study": (("desk", 1.0), ("shelf", 0.9), ("armchair", 0.6), ("picture", 0.7), ("plant", 0.7), ("cabinet", 0.5),
              ("shelf", 0.5), ("floor_lamp", 0.4), ("rug", 0.4), ("plant", 0.3)),
}
LAMP_KINDS = ("floor_lamp", "table_lamp", "pendant")

_GAP = 0.08  # between furniture boxes, m
_WALL_GAP = 0.02
_FREE_GAP = 0.3  # free-standing pieces keep this far from the walls
_DOOR_CLEARANCE = 1.05  # covers the open leaf (doors are at most 0.95 m wide)
_WINDOW_CLEARANCE = 0.5
_LIGHT_DROP = 0.01
_FRAME = 0.05  # window frame bar width, m
# The pane sits this far outside the wall plane, flush with the frame's outer face. Nothing
# opaque may lie outside the pane near it: the pane's outer face mirrors the sun onto whatever
# does (an outer frame reveal did), a caustic that only BSDF sampling finds, and such rare paths
# of sun radiance made the sun-lit probes heavy-tailed (docs/render_calibration.md).
_GLASS_OUT = 0.02
_TOP = 100.0  # "full height" of a clearance zone


def generate_homes(house_id: str, seed: int, params: Any) -> SceneRecord:
    """One furnished house (``params``: ``svlight.scenes.procedural.ProceduralParams``)."""

    rng = np.random.default_rng(seed)
    cells, xs, zs, _ = grid_layout(rng, params)
    heights = [round(float(rng.uniform(*params.room_height)), 4) for _ in cells]
    kinds = ["living"] + [str(rng.choice(ROOM_KINDS[1:] + ("bedroom",))) for _ in cells[1:]]
    rooms = [Room(i, f"room{i}", (xs[c], 0.0, zs[r]), (xs[c + 1], heights[i], zs[r + 1]))
             for i, (r, c) in enumerate(cells)]
    walls = grid_walls(cells, xs, zs)
    notches = _cut_notches(rng, cells, xs, zs, walls, params)
    _openings(rng, walls, heights, params)

    record = SceneRecord(house_id=house_id, source="procedural", shapes=[], rooms=rooms)
    bank = TextureBank(rng)
    palette = house_palette(rng, bank)
    finishes = [(floor_finish(rng, bank, k), wall_finish(rng, bank), ceiling_finish(rng, bank)) for k in kinds]
    for room in rooms:
        _floor_and_ceiling(record, room, notches.get(room.index), finishes[room.index])
    openings = _architecture(record, walls, heights, finishes, palette, params)
    pieces_meta: list[dict[str, Any]] = []
    for room in rooms:
        n = notches.get(room.index)
        notch = [(n[0], 0.0, n[1], n[2], _TOP, n[3])] if n is not None else []
        placed = _furnish(rng, room, kinds[room.index], _zones(walls, room.index) + notch, params)
        placed += _ceiling_lights(rng, room, placed, params, notch)
        for name, piece in placed:
            _piece_shapes(record, name, piece, room.index, palette, lambda: lamp_emission(rng, params))
            lo, hi = piece.box()[:3], piece.box()[3:]
            pieces_meta.append({"name": name, "kind": piece.kind, "room": room.index,
                                "bbox_min": list(lo), "bbox_max": list(hi)})
    record.meta = {
        "generator": "svlight.scenes.procedural",
        "style": "homes",
        "seed": int(seed),
        "params": params_to_json(params),
        "grid": {"cells": [list(rc) for rc in cells], "x": xs, "z": zs, "heights": heights},
        "room_kinds": kinds,
        "notches": {str(k): list(v) for k, v in notches.items()},
        "openings": openings,
        "pieces": pieces_meta,
    }
    return record


# -- layout ------------------------------------------------------------------------


def _cut_notches(rng, cells, xs, zs, walls, params) -> dict[int, tuple[float, float, float, float]]:
    """L-shaped rooms: the notch (x0, z0, x1, z1) cut from a free exterior corner, walls adjusted."""

    index = set(cells)
    notches = {}
    for i, (r, c) in enumerate(cells):
        corners = [(sx, sz) for sx in (0, 1) for sz in (0, 1)
                   if not {(r, c + 2 * sx - 1), (r + 2 * sz - 1, c), (r + 2 * sz - 1, c + 2 * sx - 1)} & index]
        if not corners or rng.random() >= params.l_shape_probability:
            continue
        sx, sz = corners[int(rng.integers(len(corners)))]
        x0, x1, z0, z1 = xs[c], xs[c + 1], zs[r], zs[r + 1]
        nw = round(float(np.clip(rng.uniform(0.3, 0.45) * (x1 - x0), 0.9, x1 - x0 - 1.6)), 4)
        nd = round(float(np.clip(rng.uniform(0.3, 0.45) * (z1 - z0), 0.9, z1 - z0 - 1.6)), 4)
        if nw < 0.9 or nd < 0.9:
            continue
        nx0, nx1 = (x1 - nw, x1) if sx else (x0, x0 + nw)
        nz0, nz1 = (z1 - nd, z1) if sz else (z0, z0 + nd)
        xline, zline = (x1 if sx else x0), (z1 if sz else z0)
        for w in walls:
            if w.owner != i or w.other >= 0:
                continue
            if w.start[0] == w.end[0] == xline and w.start[1] == z0 and w.end[1] == z1:  # along +z
                w.start, w.end = ((xline, z0), (xline, nz0)) if sz else ((xline, nz1), (xline, z1))
            elif w.start[1] == w.end[1] == zline and w.start[0] == x0 and w.end[0] == x1:  # along +x
                w.start, w.end = ((x0, zline), (nx0, zline)) if sx else ((nx1, zline), (x1, zline))
        xn, zn = (nx0 if sx else nx1), (nz0 if sz else nz1)
        walls.append(Wall(i, -1, (xn, nz0), (xn, nz1), (-1.0 if sx else 1.0, 0.0, 0.0), [], []))
        walls.append(Wall(i, -1, (nx0, zn), (nx1, zn), (0.0, 0.0, -1.0 if sz else 1.0), [], []))
        notches[i] = (nx0, nz0, nx1, nz1)
    return notches


def _wall_height(wall, heights: list[float]) -> float:
    return max(heights[wall.owner], heights[wall.other]) if wall.other >= 0 else heights[wall.owner]


def _window_hole(rng: np.random.Generator, length: float, height: float) -> tuple[Rect2, str] | None:
    style = str(rng.choice(("standard", "tall", "small"), p=(0.55, 0.25, 0.2)))
    if style == "standard":
        sill, h, w = rng.uniform(0.8, 1.0), rng.uniform(1.0, 1.4), rng.uniform(0.9, 1.8)
    elif style == "tall":
        sill, h, w = rng.uniform(0.3, 0.5), rng.uniform(1.6, 2.1), rng.uniform(0.8, 1.4)
    else:
        sill, h, w = rng.uniform(1.1, 1.3), rng.uniform(0.5, 0.8), rng.uniform(0.5, 0.9)
    top = min(float(sill + h), height - 0.25)
    w = min(float(w), length - 0.8)
    if w < 0.5 or top - sill < 0.4:
        return None
    u0 = 0.4 + float(rng.uniform(0.0, 1.0)) * max(0.0, length - 0.8 - w)
    return (u0, float(sill), u0 + w, top), style


def _openings(rng: np.random.Generator, walls, heights: list[float], params) -> None:

    exterior = []
    for wall in walls:
        if wall.other >= 0:
            wall.holes.append(door_hole(rng, wall.length, min(heights[wall.owner], heights[wall.other])))
            wall.hole_kinds.append("door")
        else:
            exterior.append(wall)
            if rng.random() < params.window_probability:
                got = _window_hole(rng, wall.length, heights[wall.owner])
                if got is not None:
                    wall.holes.append(got[0])
                    wall.hole_kinds.append(f"window:{got[1]}")
    if not any(k.startswith("window") for w in exterior for k in w.hole_kinds):
        for k in rng.permutation(len(exterior)):
            got = _window_hole(rng, exterior[k].length, heights[exterior[k].owner])
            if got is not None:
                exterior[k].holes.append(got[0])
                exterior[k].hole_kinds.append(f"window:{got[1]}")
                break


# -- architecture --------------------------------------------------------------------


def _add(record: SceneRecord, name: str, label: str, mesh: Mesh, finish: Finish, room: int,
         emission=(0.0, 0.0, 0.0)) -> None:
    verts, faces = mesh
    uvs = planar_uvs(verts, faces, finish.metres_per_repeat) if finish.texture is not None else None
    record.shapes.append(Shape(name=name, label=label, vertices=verts.astype(np.float32), faces=faces.astype(np.int32),
                               reflectance=finish.reflectance(), emission=tuple(float(c) for c in emission), room=room,
                               uvs=uvs, material=add_finish(record, finish)))


def _floor_and_ceiling(record: SceneRecord, room: Room, notch, finishes) -> None:
    (x0, _, z0), (x1, h, z1) = room.bbox_min, room.bbox_max
    rects = [(x0, z0, x1, z1)]
    if notch is not None:  # the L: the full-depth strip beside the notch and the rest of its side
        nx0, nz0, nx1, nz1 = notch
        side = (x0, z0, nx0, z1) if nx1 == x1 else (nx1, z0, x1, z1)
        rest = (nx0, z0, nx1, nz0) if nz1 == z1 else (nx0, nz1, nx1, z1)
        rects = [side, rest]
    floor = merge_meshes(rectangle((a, 0.0, b), (0.0, 0.0, d - b), (c - a, 0.0, 0.0)) for a, b, c, d in rects)
    ceiling = merge_meshes(rectangle((a, h, b), (c - a, 0.0, 0.0), (0.0, 0.0, d - b)) for a, b, c, d in rects)
    _add(record, f"room{room.index}_floor", "floor", floor, finishes[0], room.index)
    _add(record, f"room{room.index}_ceiling", "ceiling", ceiling, finishes[2], room.index)


def _wall_box(origin, u, n, a0: float, b0: float, a1: float, b1: float, d0: float, d1: float) -> Mesh:
    """The axis-aligned box spanning wall coordinates [a0, a1] x [b0, b1] and depth [d0, d1] along n."""
    v = np.array([0.0, 1.0, 0.0])
    pts = np.array([wall_point(origin, u, v, a, b) + d * n for a in (a0, a1) for b in (b0, b1) for d in (d0, d1)])
    return box_mesh(pts.min(axis=0), pts.max(axis=0))


def _architecture(record, walls, heights, finishes, palette, params) -> list[dict[str, Any]]:
    """Walls, window patches, frames, glass and door leaves; returns the opening records."""
    openings: list[dict[str, Any]] = []
    count = [0] * len(heights)
    doors = [0] * len(heights)
    for wall in walls:
        height = _wall_height(wall, heights)
        name = f"room{wall.owner}_wall_{count[wall.owner]}"
        count[wall.owner] += 1
        mesh = wall_mesh(wall.start, wall.end, 0.0, height, wall.holes, wall.facing)
        _add(record, name, "wall", mesh, finishes[wall.owner][1], wall.owner)
        origin, u, _, _ = wall_frame(wall.start, wall.end, 0.0, wall.facing)
        n = np.asarray(wall.facing, np.float64)
        for k, (hole, kind) in enumerate(zip(wall.holes, wall.hole_kinds)):
            a0, b0, a1, b1 = hole
            corners = [wall_point(origin, u, np.array([0.0, 1.0, 0.0]), a, b).tolist()
                       for a, b in ((a0, b0), (a1, b0), (a1, b1), (a0, b1))]
            entry = {"kind": kind.split(":")[0], "rooms": [wall.owner] + ([wall.other] if wall.other >= 0 else []),
                     "wall": name, "corners": corners}
            if kind == "door":
                leaf = f"room{wall.owner}_door_{doors[wall.owner]}_leaf"
                doors[wall.owner] += 1
                _add(record, leaf, "door", _wall_box(origin, u, n, a0, 0.0, a0 + 0.04, b1 - 0.01, 0.005, a1 - a0),
                     palette["door"], wall.owner)
                entry["leaf"] = leaf
            else:
                w = f"window_{sum(o['kind'] == 'window' for o in openings)}"
                entry.update(shape=w, style=kind.split(":")[1])
                patch = opening_mesh(wall.start, wall.end, 0.0, height, wall.holes, k, wall.facing)
                record.shapes.append(Shape(name=w, label="window", vertices=patch[0].astype(np.float32),
                                           faces=patch[1].astype(np.int32), reflectance=(0.0, 0.0, 0.0),
                                           room=wall.owner))
                _add(record, f"{w}_frame", "other", _window_frame(origin, u, n, hole), palette["window_frame"],
                     wall.owner)
                if params.glass_panes:
                    glass = merge_meshes(_wall_sheet(origin, u, n, *pane, -_GLASS_OUT) for pane in _panes(hole))
                    _add(record, f"{w}_glass", "other", glass, palette["glass"], wall.owner)
            openings.append(entry)
    return openings


def _wall_sheet(origin, u, n, a0: float, b0: float, a1: float, b1: float, d: float) -> Mesh:
    """The rectangle [a0, a1] x [b0, b1] of wall coordinates at depth ``d`` along n (two triangles)."""
    v = np.array([0.0, 1.0, 0.0])
    corners = [wall_point(origin, u, v, a, b) + d * n for a, b in ((a0, b0), (a1, b0), (a1, b1), (a0, b1))]
    return rectangle(corners[0], corners[1] - corners[0], corners[3] - corners[0])


def _mullion(hole: Rect2) -> tuple[float, float] | None:
    """The mullion's span along the wall (windows wider than 1 m have one), else None."""
    a0, _, a1, _ = hole
    if a1 - a0 <= 1.0:
        return None
    m = 0.5 * (a0 + a1)
    return m - _FRAME / 2, m + _FRAME / 2


def _panes(hole: Rect2) -> list[Rect2]:
    """The clear openings between the frame's bars (and its mullion): one glass sheet each.

    A Mitsuba ``thindielectric`` surface is a whole pane (both interfaces), so each is one sheet,
    not a closed slab (whose two faces would make double glazing), and it ends at the bars instead
    of running through them (no interpenetrating surfaces for rays to leak between).
    """
    a0, b0, a1, b1 = hole
    f = _FRAME
    mullion = _mullion(hole)
    if mullion is None:
        return [(a0 + f, b0 + f, a1 - f, b1 - f)]
    return [(a0 + f, b0 + f, mullion[0], b1 - f), (mullion[1], b0 + f, a1 - f, b1 - f)]


def _window_frame(origin, u, n, hole: Rect2) -> Mesh:
    a0, b0, a1, b1 = hole
    f, d0, d1 = _FRAME, -_GLASS_OUT, 0.03  # the frame's outer face is the glass plane (see _GLASS_OUT)
    bars = [(a0, b0, a1, b0 + f), (a0, b1 - f, a1, b1), (a0, b0 + f, a0 + f, b1 - f), (a1 - f, b0 + f, a1, b1 - f)]
    mullion = _mullion(hole)
    if mullion is not None:
        bars.append((mullion[0], b0 + f, mullion[1], b1 - f))
    meshes = [_wall_box(origin, u, n, *bar, d0, d1) for bar in bars]
    meshes.append(_wall_box(origin, u, n, a0 - 0.05, b0 - 0.03, a1 + 0.05, b0, 0.0, 0.15))  # the inside sill
    return merge_meshes(meshes)


# -- furniture -----------------------------------------------------------------------


Box = tuple[float, float, float, float, float, float]


def _zones(walls, room: int) -> list[Box]:
    """3D boxes in front of this room's doors (the leaf's swing) and windows that stay free."""
    return [(x0, 0.0, z0, x1, _TOP, z1)
            for x0, z0, x1, z1 in hole_footprints(walls, room, _DOOR_CLEARANCE, _WINDOW_CLEARANCE, _GAP)]


def _hits(a: Box, b: Box, gap: float) -> bool:
    """Boxes closer than ``gap`` in plan while their heights overlap."""
    return (a[0] < b[3] + gap and b[0] < a[3] + gap and a[2] < b[5] + gap and b[2] < a[5] + gap
            and a[1] < b[4] and b[1] < a[4])


def _group_box(pieces) -> Box:
    boxes = np.array([p.box() for p in pieces])
    return (*boxes[:, :3].min(axis=0).tolist(), *boxes[:, 3:].max(axis=0).tolist())


def _try_place(rng, group: lib.Group, room: Room, blocked: list[Box], attempts: int = 30):
    x0, _, z0 = room.bbox_min
    x1, top, z1 = room.bbox_max
    for _ in range(attempts):
        k = int(rng.integers(0, 4))
        turned = [place(p, k, 0.0, 0.0) for p in group.pieces]
        bx0, by0, bz0, bx1, by1, bz1 = _group_box(turned)
        g = _WALL_GAP if group.against_wall else _FREE_GAP
        tx, tz = (x0 + g - bx0, x1 - g - bx1), (z0 + g - bz0, z1 - g - bz1)
        if tx[0] > tx[1] or tz[0] > tz[1] or by1 > top - 0.05:
            continue
        x, z = rng.uniform(*tx), rng.uniform(*tz)
        if group.against_wall:  # the back (-z turned k times: -z, -x, +z, +x) against that wall
            z = tz[0] if k == 0 else tz[1] if k == 2 else z
            x = tx[0] if k == 1 else tx[1] if k == 3 else x
        moved = [place(p, k, float(x), float(z)) for p in group.pieces]
        box = _group_box(moved)
        if not any(_hits(box, b, _GAP) for b in blocked):
            return moved
    return None


def _furnish(rng, room: Room, kind: str, zones: list[Box], params) -> list[tuple[str, Piece]]:
    lo, hi = params.furniture_per_room
    wanted = int(rng.integers(lo, hi + 1))
    program = list(PROGRAMS[kind])
    if rng.random() < params.lamp_probability:
        program.insert(2, ("floor_lamp", 1.0))
    blocked = list(zones)
    out: list[tuple[str, Piece]] = []
    counters: dict[str, int] = {}

    def furniture_count() -> int:
        return sum(p.kind not in LAMP_KINDS for _, p in out)

    for pass_ in range(2):  # a second pass tries the optional items again while the room is short
        for item, p in program[(1 if pass_ else 0):]:
            if furniture_count() >= wanted:
                break
            if rng.random() >= (p if pass_ == 0 else 0.5):
                continue
            moved = _try_place(rng, lib.build(item, rng), room, blocked)
            if moved is None:
                continue
            blocked.append(_group_box(moved))
            for piece in moved:
                n = counters.get(piece.kind, 0)
                counters[piece.kind] = n + 1
                out.append((f"room{room.index}_{piece.kind}_{n}", piece))
        if furniture_count() >= lo:
            break
    return out


def _ceiling_lights(rng, room: Room, placed: list[tuple[str, Piece]], params,
                    blocked: list[Box]) -> list[tuple[str, Piece]]:
    """Pendants (one above a dining table) and flush panels, clear of furniture, the notch and each other."""
    (x0, _, z0), (x1, h, z1) = room.bbox_min, room.bbox_max
    lo, hi = params.lights_per_room
    boxes = [p.box() for _, p in placed] + list(blocked)
    out: list[tuple[str, Piece]] = []
    tables = [p for n, p in placed if p.kind == "table"]
    panels = 0
    for i in range(int(rng.integers(lo, hi + 1))):
        pendant = (i == 0 and tables) or rng.random() < 0.4
        for attempt in range(40):
            if pendant:
                piece = lib.pendant(rng, h)
                if i == 0 and tables and attempt == 0:
                    tx0, _, tz0, tx1, _, tz1 = tables[0].box()
                    cx, cz = 0.5 * (tx0 + tx1), 0.5 * (tz0 + tz1)
                else:
                    cx, cz = rng.uniform(x0 + 0.6, x1 - 0.6), rng.uniform(z0 + 0.6, z1 - 0.6)
                piece = place(piece, 0, float(cx), float(cz))
                if any(_hits(piece.box(), b, 0.15) for b in boxes):
                    continue
                out.append((f"room{room.index}_pendant_{sum(p.kind == 'pendant' for _, p in out)}", piece))
                boxes.append(piece.box())
                break
            size = float(rng.uniform(0.3, 0.6))
            cx, cz = rng.uniform(x0 + 0.5, x1 - 0.5 - size), rng.uniform(z0 + 0.5, z1 - 0.5 - size)
            box = (cx, h - _LIGHT_DROP - 0.001, cz, cx + size, h, cz + size)
            if any(_hits(box, b, 0.2) for b in boxes):
                continue
            out.append((f"room{room.index}_light_{panels}", _panel(cx, cz, size, h)))
            panels += 1
            boxes.append(box)
            break
    return out


def _panel(cx: float, cz: float, size: float, h: float) -> Piece:
    """A flush ceiling fixture: a marker piece whose one part is the emissive quad (see _piece_shapes)."""
    from svlight.scenes.procedural.furniture import Part

    part = Part("panel", (cx, h - _LIGHT_DROP, cz), (cx + size, h - _LIGHT_DROP, cz + size), "light", True, "shade")
    return Piece("ceiling_light", (part,), against_wall=False)


def _piece_shapes(record: SceneRecord, name: str, piece: Piece, room: int, palette: dict[str, Finish],
                  emission) -> None:
    """One shape per (material slot, emissive) of a piece; a flush panel is its quad, facing down."""
    if piece.kind == "ceiling_light":
        (cx, y, cz), (ex, _, ez) = piece.parts[0].lo, piece.parts[0].hi
        quad = rectangle((cx, y, cz), (ex - cx, 0.0, 0.0), (0.0, 0.0, ez - cz))  # faces -Y
        _add(record, name, "light", quad, palette["shade"], room, emission())
        return
    groups: dict[tuple[str, bool], list] = {}
    for part in piece.parts:
        groups.setdefault((part.slot, part.emissive), []).append(part)
    for (slot, emissive), parts in groups.items():
        mesh = merge_meshes(p.mesh() for p in parts)
        suffix = "shade" if emissive else slot
        _add(record, f"{name}_{suffix}", parts[0].label, mesh, palette[slot], room,
             emission() if emissive else (0.0, 0.0, 0.0))
