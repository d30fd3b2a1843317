"""The furniture library: plausible dimensions, parts that do not intersect inside a group."""

from __future__ import annotations

import numpy as np
import pytest

from svlight.scenes.procedural import furniture_library as lib

ITEMS = sorted(set(lib.SINGLE) | set(lib.GROUPS) | {"wardrobe"})


def _size(piece):
    x0, y0, z0, x1, y1, z1 = piece.box()
    return x1 - x0, y1 - y0, z1 - z0


@pytest.mark.parametrize("seed", range(5))
def test_dimensions_are_those_of_real_furniture(seed: int) -> None:
    rng = np.random.default_rng(seed)
    w, h, d = _size(lib.bed(rng))
    assert 0.9 <= w <= 1.8 and 1.95 <= d <= 2.1 and 0.9 <= h <= 1.25
    w, h, d = _size(lib.chair(rng))
    assert 0.4 <= w <= 0.5 and 0.85 <= h <= 0.95
    seat = next(p for p in lib.chair(rng).parts if p.name == "seat")
    assert 0.4 <= seat.hi[1] <= 0.5
    w, h, d = _size(lib.table(rng))
    assert 0.7 <= h <= 0.8 and 1.2 <= w <= 1.8
    w, h, d = _size(lib.sofa(rng))
    assert 1.6 <= w <= 2.3 and 0.8 <= h <= 0.9
    y = lib.picture(rng).box()
    assert 0.8 <= y[1] and y[4] <= 2.0  # hung at eye height


def _boxes_overlap(a, b) -> bool:
    return all(a.lo[i] < b.hi[i] - 1e-9 and b.lo[i] < a.hi[i] - 1e-9 for i in range(3))


@pytest.mark.parametrize("item", ITEMS)
def test_pieces_of_a_group_stand_apart(item: str) -> None:
    for seed in range(4):
        group = lib.build(item, np.random.default_rng(seed))
        for i, a in enumerate(group.pieces):
            for b in group.pieces[i + 1:]:
                assert not any(_boxes_overlap(p, q) for p in a.parts for q in b.parts), (item, a.kind, b.kind)
        assert all(min(np.subtract(p.hi, p.lo)) > 0 for piece in group.pieces for p in piece.parts)


def test_lamps_glow_from_their_shades_only() -> None:
    rng = np.random.default_rng(0)
    for lamp in (lib.floor_lamp(rng), lib.table_lamp(rng), lib.pendant(rng, 2.7)):
        glowing = [p for p in lamp.parts if p.emissive]
        assert [p.name for p in glowing] == ["shade"] and glowing[0].label == "light"
    assert lib.pendant(rng, 2.6).box()[1] >= lib.PENDANT_CLEARANCE_M - 1e-9
