"""Furniture assembled from axis-aligned boxes.

Pieces are built in a local frame: footprint centred on the origin in (x, z), standing
on y = 0, the back (the side that goes against a wall) towards -z. ``place`` turns a
piece by quarter turns about +Y and moves it, so every part stays an axis-aligned box
and footprints / overlaps are exact box tests.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from svlight.scenes.procedural.walls import Mesh, box_mesh

KINDS = ("table", "shelf", "bed", "sofa")


@dataclass(frozen=True)
class Part:
    """One box of a piece: ``name`` is the suffix after the piece name (e.g. ``leg_3``)."""

    name: str
    lo: tuple[float, float, float]
    hi: tuple[float, float, float]
    label: str = "furniture"
    emissive: bool = False
    slot: str = "body"  # the material slot of the house palette (svlight.scenes.procedural.finishes)

    def mesh(self) -> Mesh:
        return box_mesh(self.lo, self.hi)


@dataclass(frozen=True)
class Piece:
    kind: str
    parts: tuple[Part, ...]
    against_wall: bool  # True: placed with its back (-z side) against a wall

    def footprint(self) -> tuple[float, float, float, float]:
        """(x0, z0, x1, z1) of all parts."""
        lo = np.min([p.lo for p in self.parts], axis=0)
        hi = np.max([p.hi for p in self.parts], axis=0)
        return float(lo[0]), float(lo[2]), float(hi[0]), float(hi[2])

    def height(self) -> float:
        return float(max(p.hi[1] for p in self.parts))

    def box(self) -> tuple[float, float, float, float, float, float]:
        """(x0, y0, z0, x1, y1, z1) of all parts."""
        lo = np.min([p.lo for p in self.parts], axis=0)
        hi = np.max([p.hi for p in self.parts], axis=0)
        return (float(lo[0]), float(lo[1]), float(lo[2]), float(hi[0]), float(hi[1]), float(hi[2]))


def _box(name: str, x0: float, y0: float, z0: float, x1: float, y1: float, z1: float, **kw) -> Part:
    return Part(name, (x0, y0, z0), (x1, y1, z1), **kw)


def table(width: float, depth: float, height: float, top: float = 0.04, leg: float = 0.05) -> Piece:
    """Top slab on four corner legs: the space under the top is free."""
    w, d = width / 2, depth / 2
    inset = 0.04
    parts = [_box("top", -w, height - top, -d, w, height, d)]
    for i, (sx, sz) in enumerate(((-1, -1), (1, -1), (1, 1), (-1, 1))):
        cx, cz = sx * (w - inset - leg / 2), sz * (d - inset - leg / 2)
        parts.append(_box(f"leg_{i}", cx - leg / 2, 0.0, cz - leg / 2, cx + leg / 2, height - top, cz + leg / 2))
    return Piece("table", tuple(parts), against_wall=False)


def shelf(width: float, depth: float, height: float, board: float = 0.02, n_boards: int | None = None) -> Piece:
    """Two sides, a thin back and evenly spaced boards (bottom and top included)."""
    w, d = width / 2, depth / 2
    back = 0.01
    n = n_boards if n_boards is not None else max(2, int(height / 0.35) + 1)
    parts = [
        _box("side_0", -w, 0.0, -d, -w + board, height, d),
        _box("side_1", w - board, 0.0, -d, w, height, d),
        _box("back", -w + board, 0.0, -d, w - board, height, -d + back),
    ]
    for i in range(n):
        y = (height - board) * i / (n - 1)
        parts.append(_box(f"board_{i}", -w + board, y, -d + back, w - board, y + board, d))
    return Piece("shelf", tuple(parts), against_wall=True)


def bed(width: float, length: float, base_height: float = 0.45, head_height: float = 1.0) -> Piece:
    """Mattress base with a headboard at the back."""
    w, d = width / 2, length / 2
    head = 0.06
    parts = [
        _box("headboard", -w, 0.0, -d, w, head_height, -d + head),
        _box("base", -w, 0.0, -d + head, w, base_height, d),
    ]
    return Piece("bed", tuple(parts), against_wall=True)


def sofa(width: float, depth: float, seat_height: float = 0.42, back_height: float = 0.85) -> Piece:
    """Seat base, backrest at the back, two arms."""
    w, d = width / 2, depth / 2
    back, arm, arm_h = 0.2, 0.15, 0.6
    parts = [
        _box("back", -w, 0.0, -d, w, back_height, -d + back),
        _box("arm_0", -w, 0.0, -d + back, -w + arm, arm_h, d),
        _box("arm_1", w - arm, 0.0, -d + back, w, arm_h, d),
        _box("base", -w + arm, 0.0, -d + back, w - arm, seat_height, d),
    ]
    return Piece("sofa", tuple(parts), against_wall=True)


def floor_lamp(height: float = 1.7, shade: float = 0.35, shade_height: float = 0.3) -> Piece:
    """Base plate, thin pole and an emissive box shade (label "light")."""
    s, b, p = shade / 2, 0.15, 0.02
    parts = [
        _box("base", -b, 0.0, -b, b, 0.03, b),
        _box("pole", -p, 0.03, -p, p, height - shade_height, p),
        _box("shade", -s, height - shade_height, -s, s, height, s, label="light", emissive=True),
    ]
    return Piece("lamp", tuple(parts), against_wall=False)


def sample_piece(kind: str, rng: np.random.Generator) -> Piece:
    """A piece of ``kind`` with dimensions drawn from plausible ranges (metres)."""
    u = rng.uniform
    if kind == "table":
        return table(u(0.8, 1.6), u(0.6, 1.0), u(0.70, 0.78))
    if kind == "shelf":
        return shelf(u(0.6, 1.2), u(0.3, 0.4), u(1.2, 2.0))
    if kind == "bed":
        return bed(u(0.9, 1.8), u(1.9, 2.1))
    if kind == "sofa":
        return sofa(u(1.5, 2.2), u(0.8, 0.95))
    if kind == "lamp":
        return floor_lamp(u(1.5, 1.8))
    raise ValueError(f"unknown furniture kind {kind!r}")


def place(piece: Piece, quarter_turns: int, x: float, z: float) -> Piece:
    """Turn by quarter_turns x 90° about +Y (counter-clockwise seen from above), then move to (x, z).

    One quarter turn takes the back from -z to -x.
    """
    k = quarter_turns % 4
    moved = []
    for p in piece.parts:
        (x0, y0, z0), (x1, y1, z1) = p.lo, p.hi
        for _ in range(k):
            # (x, z) -> (z, -x) is +90° about +Y: -z goes to -x.
            x0, z0, x1, z1 = z0, -x1, z1, -x0
        moved.append(replace(p, lo=(x0 + x, y0, z0 + z), hi=(x1 + x, y1, z1 + z)))
    return replace(piece, parts=tuple(moved))
