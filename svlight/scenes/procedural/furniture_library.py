"""The furniture library of the homes generator: pieces built from box parts with material slots.

Each builder takes a ``numpy.random.Generator`` and returns a ``Piece`` in the local frame of
``svlight.scenes.procedural.furniture`` (footprint centred on the origin, standing on y = 0, back towards
-z). Dimensions are drawn from the ranges of real furniture (metres). Parts name a material
``slot`` of the house palette (``svlight.scenes.procedural.finishes``); parts with one slot are merged into
one shape per piece. Emissive parts (lamp shades) carry the label "light".

Groups (``Group``) are pieces arranged together in one local frame — a bed with its nightstands,
a dining table with chairs around it, a desk with its chair — and are placed as one footprint.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from svlight.scenes.procedural.furniture import Part, Piece, place


PENDANT_CLEARANCE_M = 2.05


@dataclass(frozen=True)
class Group:
    pieces: tuple[Piece, ...]
    against_wall: bool


def _b(name: str, slot: str, x0: float, y0: float, z0: float, x1: float, y1: float, z1: float, **kw) -> Part:
    return Part(name, (x0, y0, z0), (x1, y1, z1), slot=slot, **kw)


def _legs(slot: str, w: float, d: float, h: float, leg: float, inset: float = 0.03) -> list[Part]:
    out = []
    for i, (sx, sz) in enumerate(((-1, -1), (1, -1), (1, 1), (-1, 1))):
        cx, cz = sx * (w - inset - leg / 2), sz * (d - inset - leg / 2)
        out.append(_b(f"leg_{i}", slot, cx - leg / 2, 0.0, cz - leg / 2, cx + leg / 2, h, cz + leg / 2))
    return out


def _lift(piece: Piece, dy: float) -> Piece:
    return Piece(piece.kind, tuple(Part(p.name, (p.lo[0], p.lo[1] + dy, p.lo[2]), (p.hi[0], p.hi[1] + dy, p.hi[2]),
                                        p.label, p.emissive, p.slot) for p in piece.parts), piece.against_wall)


def _move(piece: Piece, x: float, z: float, quarter_turns: int = 0) -> Piece:
    return place(piece, quarter_turns, x, z)


def table(rng: np.random.Generator, kind: str = "table", size: tuple[float, float] | None = None,
          height: float | None = None) -> Piece:
    w, d = size if size is not None else (rng.uniform(1.2, 1.8), rng.uniform(0.8, 1.0))
    h = height if height is not None else rng.uniform(0.72, 0.77)
    legs = "metal" if rng.random() < 0.3 else "wood"
    parts = [_b("top", "wood", -w / 2, h - 0.04, -d / 2, w / 2, h, d / 2)] + _legs(legs, w / 2, d / 2, h - 0.04, 0.05)
    return Piece(kind, tuple(parts), against_wall=False)


def coffee_table(rng: np.random.Generator) -> Piece:
    return table(rng, "coffee_table", (rng.uniform(0.8, 1.2), rng.uniform(0.5, 0.7)), rng.uniform(0.38, 0.46))


def side_table(rng: np.random.Generator) -> Piece:
    s = rng.uniform(0.4, 0.55)
    return table(rng, "side_table", (s, s), rng.uniform(0.5, 0.6))


def chair(rng: np.random.Generator) -> Piece:
    w, d, seat, back = rng.uniform(0.42, 0.5), rng.uniform(0.45, 0.52), rng.uniform(0.44, 0.47), rng.uniform(0.85, 0.95)
    x, z = w / 2, d / 2
    seat_slot = "fabric" if rng.random() < 0.5 else "wood"
    parts = _legs("wood", x, z, seat - 0.04, 0.035, 0.0)
    parts += [_b("seat", seat_slot, -x, seat - 0.04, -z, x, seat, z),
              _b("back", "wood", -x, seat, -z, x, back, -z + 0.03)]
    return Piece("chair", tuple(parts), against_wall=False)


def sofa(rng: np.random.Generator, kind: str = "sofa", width: float | None = None) -> Piece:
    w = width if width is not None else rng.uniform(1.6, 2.3)
    d, seat = rng.uniform(0.85, 0.95), rng.uniform(0.40, 0.45)
    back, arm, arm_h = 0.2, rng.uniform(0.12, 0.2), rng.uniform(0.55, 0.65)
    x, z, feet = w / 2, d / 2, 0.08
    parts = [_b(f"foot_{i}", "metal", sx * x - (0.04 if sx > 0 else 0), 0.0, sz * z - (0.04 if sz > 0 else 0),
                sx * x + (0.0 if sx > 0 else 0.04), feet, sz * z + (0.0 if sz > 0 else 0.04))
             for i, (sx, sz) in enumerate(((-1, -1), (1, -1), (1, 1), (-1, 1)))]
    parts += [_b("back", "fabric", -x, feet, -z, x, rng.uniform(0.78, 0.9), -z + back),
              _b("arm_0", "fabric", -x, feet, -z + back, -x + arm, arm_h, z),
              _b("arm_1", "fabric", x - arm, feet, -z + back, x, arm_h, z),
              _b("base", "fabric", -x + arm, feet, -z + back, x - arm, seat - 0.12, z)]
    n = max(1, int(round((w - 2 * arm) / 0.65)))
    edges = np.linspace(-x + arm, x - arm, n + 1)
    for i in range(n):
        parts.append(_b(f"cushion_{i}", "fabric2", edges[i] + 0.005, seat - 0.12, -z + back, edges[i + 1] - 0.005,
                        seat, z - 0.01))
    return Piece(kind, tuple(parts), against_wall=True)


def armchair(rng: np.random.Generator) -> Piece:
    return sofa(rng, "armchair", rng.uniform(0.75, 0.95))


def bed(rng: np.random.Generator) -> Piece:
    w, length = (rng.uniform(1.4, 1.8), 2.05) if rng.random() < 0.7 else (rng.uniform(0.9, 1.0), 2.0)
    x, z = w / 2, length / 2
    base, top = rng.uniform(0.25, 0.35), rng.uniform(0.5, 0.58)
    head = rng.uniform(0.9, 1.2)
    parts = [_b("headboard", "wood", -x, 0.0, -z, x, head, -z + 0.06),
             _b("frame", "wood", -x, 0.0, -z + 0.06, x, base, z),
             _b("mattress", "linen", -x + 0.02, base, -z + 0.07, x - 0.02, top - 0.03, z - 0.02),
             _b("blanket", "fabric", -x + 0.01, top - 0.05, -z + 0.7, x - 0.01, top, z - 0.01)]
    pillows = 2 if w > 1.2 else 1
    pw = (w - 0.1) / pillows
    for i in range(pillows):
        x0 = -x + 0.05 + i * pw
        parts.append(_b(f"pillow_{i}", "linen", x0 + 0.02, top - 0.03, -z + 0.12, x0 + pw - 0.02, top + 0.1, -z + 0.5))
    return Piece("bed", tuple(parts), against_wall=True)


def nightstand(rng: np.random.Generator) -> Piece:
    w, d, h = rng.uniform(0.4, 0.5), rng.uniform(0.35, 0.42), rng.uniform(0.5, 0.6)
    parts = [_b("body", "painted", -w / 2, 0.0, -d / 2, w / 2, h, d / 2),
             _b("front", "wood", -w / 2 + 0.02, 0.1, d / 2, w / 2 - 0.02, h - 0.05, d / 2 + 0.01),
             _b("handle", "metal", -0.05, h - 0.15, d / 2 + 0.01, 0.05, h - 0.13, d / 2 + 0.03)]
    return Piece("nightstand", tuple(parts), against_wall=True)


def desk(rng: np.random.Generator) -> Piece:
    w, d, h = rng.uniform(1.1, 1.6), rng.uniform(0.6, 0.75), rng.uniform(0.73, 0.76)
    x, z = w / 2, d / 2
    parts = [_b("top", "wood", -x, h - 0.03, -z, x, h, z),
             _b("side_0", "painted", -x, 0.0, -z, -x + 0.03, h - 0.03, z),
             _b("side_1", "painted", x - 0.03, 0.0, -z, x, h - 0.03, z),
             _b("drawers", "painted", x - 0.45, 0.0, -z, x - 0.03, h - 0.03, z - 0.02),
             _b("modesty", "painted", -x + 0.03, 0.3, -z, x - 0.45, h - 0.03, -z + 0.02)]
    return Piece("desk", tuple(parts), against_wall=True)


def cabinet(rng: np.random.Generator, tall: bool | None = None) -> Piece:
    tall = bool(rng.random() < 0.5) if tall is None else tall
    w = rng.uniform(0.9, 1.8) if tall else rng.uniform(0.8, 1.6)
    d, h = (rng.uniform(0.55, 0.62), rng.uniform(1.9, 2.2)) if tall else (rng.uniform(0.4, 0.5), rng.uniform(0.7, 0.9))
    x, z = w / 2, d / 2
    parts = [_b("body", "painted", -x, 0.0, -z, x, h, z)]
    n = max(2, int(round(w / 0.5)))
    edges = np.linspace(-x + 0.01, x - 0.01, n + 1)
    for i in range(n):
        parts.append(_b(f"door_{i}", "painted2", edges[i] + 0.003, 0.08, z, edges[i + 1] - 0.003, h - 0.02, z + 0.015))
        hx = edges[i + 1] - 0.05 if i % 2 == 0 else edges[i] + 0.03
        hy = h * 0.5 if tall else h - 0.15
        parts.append(_b(f"handle_{i}", "metal", hx, hy - 0.08, z + 0.015, hx + 0.02, hy + 0.08, z + 0.035))
    return Piece("cabinet", tuple(parts), against_wall=True)


def shelf(rng: np.random.Generator) -> Piece:
    """A bookshelf with books (three colours) and ceramic vases on its boards."""
    w, d, h = rng.uniform(0.6, 1.2), rng.uniform(0.28, 0.38), rng.uniform(1.2, 2.0)
    x, z, board = w / 2, d / 2, 0.02
    n = max(3, int(h / 0.35) + 1)
    parts = [_b("side_0", "wood", -x, 0.0, -z, -x + board, h, z), _b("side_1", "wood", x - board, 0.0, -z, x, h, z),
             _b("back", "wood", -x + board, 0.0, -z, x - board, h, -z + 0.01)]
    ys = [(h - board) * i / (n - 1) for i in range(n)]
    for i, y in enumerate(ys):
        parts.append(_b(f"board_{i}", "wood", -x + board, y, -z + 0.01, x - board, y + board, z))
    k = 0
    for y0, y1 in zip(ys[:-1], ys[1:]):
        room_h = y1 - y0 - board
        u = -x + board + 0.01
        while u < x - board - 0.06:
            if rng.random() < 0.25:  # a gap, or a vase
                if rng.random() < 0.5 and u + 0.12 < x - board:
                    vh = min(room_h - 0.02, rng.uniform(0.12, 0.25))
                    parts.append(_b(f"vase_{k}", "ceramic", u, y0 + board, -z + 0.05, u + 0.1, y0 + board + vh,
                                    -z + 0.15))
                    k += 1
                u += rng.uniform(0.08, 0.2)
                continue
            t = rng.uniform(0.02, 0.05)
            bh = min(room_h - 0.01, rng.uniform(0.16, 0.3))
            if u + t > x - board - 0.005 or bh < 0.05:
                break
            slot = ("book_a", "book_b", "book_c")[int(rng.integers(3))]
            parts.append(_b(f"book_{k}", slot, u, y0 + board, -z + 0.02, u + t, y0 + board + bh,
                            -z + 0.02 + rng.uniform(0.15, max(0.16, d - 0.06))))
            k += 1
            u += t + 0.002
    return Piece("shelf", tuple(parts), against_wall=True)


def plant(rng: np.random.Generator) -> Piece:
    p, ph = rng.uniform(0.22, 0.35), rng.uniform(0.25, 0.4)
    h = rng.uniform(0.7, 1.5)
    parts = [_b("pot", "pot", -p / 2, 0.0, -p / 2, p / 2, ph, p / 2),
             _b("stem", "wood", -0.015, ph, -0.015, 0.015, h * 0.9, 0.015)]
    for i in range(int(rng.integers(4, 8))):
        y = ph + (h - ph) * rng.uniform(0.3, 1.0)
        s = rng.uniform(0.12, 0.3)
        cx, cz = rng.uniform(-0.15, 0.15, size=2)
        parts.append(_b(f"leaf_{i}", "leaf", cx - s / 2, y - 0.05, cz - s / 2, cx + s / 2, y, cz + s / 2))
    return Piece("plant", tuple(parts), against_wall=False)


def rug(rng: np.random.Generator) -> Piece:
    w, d = rng.uniform(1.2, 2.4), rng.uniform(0.8, 1.7)
    return Piece("rug", (_b("pile", "rug", -w / 2, 0.0, -d / 2, w / 2, 0.012, d / 2),), against_wall=False)


def picture(rng: np.random.Generator) -> Piece:
    """A framed picture hung 1.2-1.6 m up (its back on the wall plane)."""
    w, h = rng.uniform(0.4, 1.0), rng.uniform(0.35, 0.8)
    y0, f, d = rng.uniform(1.2, 1.6) - h / 2, 0.04, 0.03
    x = w / 2
    slot = "frame_metal" if rng.random() < 0.3 else "frame_wood"
    parts = [_b("canvas", "canvas", -x + f, y0 + f, -d / 2, x - f, y0 + h - f, d / 2 - 0.005),
             _b("bar_0", slot, -x, y0, -d / 2, x, y0 + f, d / 2),
             _b("bar_1", slot, -x, y0 + h - f, -d / 2, x, y0 + h, d / 2),
             _b("bar_2", slot, -x, y0 + f, -d / 2, -x + f, y0 + h - f, d / 2),
             _b("bar_3", slot, x - f, y0 + f, -d / 2, x, y0 + h - f, d / 2)]
    return Piece("picture", tuple(parts), against_wall=True)


def floor_lamp(rng: np.random.Generator) -> Piece:
    h, s, sh = rng.uniform(1.5, 1.8), rng.uniform(0.3, 0.45), rng.uniform(0.25, 0.35)
    parts = [_b("base", "metal", -0.14, 0.0, -0.14, 0.14, 0.03, 0.14),
             _b("pole", "metal", -0.015, 0.03, -0.015, 0.015, h - sh, 0.015),
             _b("shade", "shade", -s / 2, h - sh, -s / 2, s / 2, h, s / 2, label="light", emissive=True)]
    return Piece("floor_lamp", tuple(parts), against_wall=False)


def table_lamp(rng: np.random.Generator) -> Piece:
    h, s, sh = rng.uniform(0.38, 0.55), rng.uniform(0.22, 0.32), rng.uniform(0.16, 0.22)
    parts = [_b("base", "ceramic", -0.07, 0.0, -0.07, 0.07, 0.12, 0.07),
             _b("stem", "metal", -0.01, 0.12, -0.01, 0.01, h - sh, 0.01),
             _b("shade", "shade", -s / 2, h - sh, -s / 2, s / 2, h, s / 2, label="light", emissive=True)]
    return Piece("table_lamp", tuple(parts), against_wall=False)


def pendant(rng: np.random.Generator, ceiling: float) -> Piece:
    """A pendant lamp hanging from a ceiling at height ``ceiling``: cord and a glowing shade."""
    drop, s, sh = rng.uniform(0.5, 0.8), rng.uniform(0.3, 0.5), rng.uniform(0.2, 0.3)
    # Above head and camera height (cameras stand up to 1.8 m): the shade's bottom at >= 2.05 m.
    drop = max(min(drop, ceiling - PENDANT_CLEARANCE_M), sh + 0.1)
    bottom = ceiling - drop
    parts = [_b("cord", "metal", -0.006, bottom + sh, -0.006, 0.006, ceiling - 0.001, 0.006),
             _b("shade", "shade", -s / 2, bottom, -s / 2, s / 2, bottom + sh, s / 2, label="light", emissive=True)]
    return Piece("pendant", tuple(parts), against_wall=False)


# -- groups ------------------------------------------------------------------------


def on_top(host: Piece, item: Piece, x: float = 0.0, z: float = 0.0) -> Piece:
    """``item`` standing on ``host``'s top at local (x, z) of the host's frame."""
    return _lift(_move(item, x, z), host.height())


def bed_group(rng: np.random.Generator) -> Group:
    b = bed(rng)
    x0, z0, x1, _ = b.footprint()
    pieces = [b]
    for side in (-1, 1):
        if rng.random() < 0.8:
            n = nightstand(rng)
            nx0, nz0, nx1, _ = n.footprint()
            cx = (x0 - 0.05 - nx1) if side < 0 else (x1 + 0.05 - nx0)
            stand = _move(n, cx, z0 - nz0)
            pieces.append(stand)
            if rng.random() < 0.8:
                lamp = table_lamp(rng)
                pieces.append(_lift(_move(lamp, cx, z0 - nz0 - 0.03), stand.height()))
    return Group(tuple(pieces), against_wall=True)


def dining_group(rng: np.random.Generator) -> Group:
    t = table(rng)
    x0, z0, x1, z1 = t.footprint()
    pieces = [t]
    per_side = max(1, int((x1 - x0) / 0.6))  # chairs are at most 0.5 m wide: 0.6 m apart
    xs = np.linspace(x0 + 0.3, x1 - 0.3, per_side) if per_side > 1 else np.array([0.5 * (x0 + x1)])
    for side, turns in ((1, 2), (-1, 0)):  # chairs face the table: their back away from it
        for cx in xs:
            c = chair(rng)
            _, cz0, _, cz1 = c.footprint()
            z = (z1 + 0.15 - cz0) if side > 0 else (z0 - 0.15 - cz1)
            # Quarter turns 2 puts the back towards +z for chairs on the +z side.
            pieces.append(_move(c, float(cx), z, turns if side > 0 else 0))
    if rng.random() < 0.5:
        for side, turns in ((-1, 1), (1, 3)):  # back towards -x / +x
            c = chair(rng)
            d = c.footprint()[3] - c.footprint()[1]
            x = x0 - 0.1 - d / 2 if side < 0 else x1 + 0.1 + d / 2
            pieces.append(_move(c, x, 0.0, turns))
    return Group(tuple(pieces), against_wall=False)


def desk_group(rng: np.random.Generator) -> Group:
    d = desk(rng)
    _, _, _, z1 = d.footprint()
    c = chair(rng)
    pieces = [d, _move(c, -0.15, z1 + 0.05 - c.footprint()[1], 2)]
    if rng.random() < 0.7:
        x0, z0, _, _ = d.footprint()
        pieces.append(_lift(_move(table_lamp(rng), x0 + 0.25, z0 + 0.2), d.height()))
    return Group(tuple(pieces), against_wall=True)


def sofa_group(rng: np.random.Generator) -> Group:
    s = sofa(rng)
    _, _, _, z1 = s.footprint()
    t = coffee_table(rng)
    return Group((s, _move(t, 0.0, z1 + 0.4 - t.footprint()[1])), against_wall=True)


def side_table_group(rng: np.random.Generator) -> Group:
    t = side_table(rng)
    return Group((t, _lift(table_lamp(rng), t.height())), against_wall=True)


SINGLE = {"armchair": armchair, "shelf": shelf, "cabinet": cabinet, "plant": plant, "rug": rug,
          "picture": picture, "floor_lamp": floor_lamp, "chair": chair, "table": table}
GROUPS = {"bed": bed_group, "dining": dining_group, "desk": desk_group, "sofa": sofa_group,
          "side_table": side_table_group}


def build(item: str, rng: np.random.Generator) -> Group:
    """A group for a room-program item: a named group, or one piece of the library."""
    if item in GROUPS:
        return GROUPS[item](rng)
    if item == "wardrobe":
        return Group((cabinet(rng, tall=True),), against_wall=True)
    if item in SINGLE:
        piece = SINGLE[item](rng)
        return Group((piece,), against_wall=piece.against_wall)
    raise ValueError(f"unknown furniture item {item!r}")
