"""Walkable floor, the inside test and rooms found by ray casting (sources without rooms)."""

from __future__ import annotations

import numpy as np
import pytest
from render_scenes import box_room, box_shapes, open_front_box, quad, use_render_variant

from svlight.placement.floor import find_rooms, inside_fraction, scaled_floor_rules, sphere_directions, walkable_floors
from svlight.mitsuba.scene_builder import build_scene
from svlight.scenes.record import SceneRecord


@pytest.fixture(scope="module", autouse=True)
def _variant():
    use_render_variant()


def _house(*extra) -> SceneRecord:
    """A 6 x 2.7 x 5 m box room with no rooms recorded (a foreign source) plus ``extra`` shapes."""
    room = box_room((0, 0, 0), (6.0, 2.7, 5.0), extra=extra)
    return SceneRecord("foreign", "mesh", room.shapes)


def test_sphere_directions_are_unit_and_balanced():
    d = sphere_directions(64)
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0)
    assert np.abs(d.mean(axis=0)).max() < 0.02


def test_inside_outside_and_under_the_floor():
    outlier = quad((3, -3, 2.5), (8, 0, 0), (0, 0, 8), name="stray")  # geometry far below the floor
    scene = build_scene(_house(outlier))
    inside = inside_fraction(scene, [[3.0, 1.5, 2.5], [3.0, -1.5, 2.5], [12.0, 1.0, 2.5]])
    assert inside[0] == 1.0 and inside[1] < 0.7 and inside[2] < 0.2


def test_the_floor_is_walkable_not_the_outlier_below_nor_a_table_top():
    outlier = quad((3, -3, 2.5), (8, 0, 0), (0, 0, 8), name="stray")
    table = box_shapes((1.0, 0.0, 1.0), (2.0, 0.8, 2.0), inward=False, name="table", label="furniture")
    scene = build_scene(_house(outlier, *table))
    floors, ceilings = walkable_floors(scene, [[4.0, 3.5], [1.5, 1.5], [12.0, 2.5]], -5.0)
    walk = [sorted(np.round(f[np.isfinite(f)], 3)) for f in floors]
    assert walk[0] == [0.0]  # the stray sheet below is horizontal but the point above it is outside
    assert ceilings[0][np.isfinite(ceilings[0])] == pytest.approx([2.7])
    assert walk[1] == [] and walk[2] == []  # over the table: 1.9 m headroom < 2 m; outside: no ceiling


def test_rooms_are_found_and_split_at_a_door():
    # A partition at x = 3 with a 0.8 m door (z 2.1..2.9) below a lintel at 2.0 m.
    wall = [quad((3, 1.35, 1.05), (0, 1.35, 0), (0, 0, 1.05)), quad((3, 1.35, 3.95), (0, 1.35, 0), (0, 0, 1.05)),
            quad((3, 2.35, 2.5), (0, 0.35, 0), (0, 0, 0.4))]
    outlier = quad((3, -3, 2.5), (8, 0, 0), (0, 0, 8), name="stray")
    record = _house(*wall, outlier)
    rooms = find_rooms(build_scene(record), record.bbox())
    assert len(rooms) == 2
    a, b = sorted(rooms, key=lambda r: r.bbox_min[0])
    assert a.bbox_max[0] <= 3.0 <= b.bbox_min[0]
    for r in rooms:
        assert r.floor_y == pytest.approx(0.0, abs=1e-5) and r.ceiling_y == pytest.approx(2.7, abs=1e-5)
        assert 6.0 < r.area < 15.0 and (r.clearance >= 0.5).all()


def test_no_floor_no_room():
    slab = quad((0, 0, 0), (2, 0, 0), (0, 0, 2))  # a lone sheet: no ceiling, not inside anything
    record = SceneRecord("slab", "mesh", [slab])
    assert find_rooms(build_scene(record), record.bbox()) == []


def test_rules_scale_with_a_small_scene_and_cap_at_the_config():
    small = scaled_floor_rules(((0, 0, 0), (2.0, 2.0, 2.0)))
    assert small.min_headroom == pytest.approx(1.6) and small.min_wall_distance == pytest.approx(0.3)
    assert small.min_room_area == pytest.approx(0.2) and small.height_scale == pytest.approx(0.8)
    assert small.cell_size == pytest.approx(2.0 / 32)
    house = scaled_floor_rules(((0, 0, 0), (6.0, 2.7, 5.0)), min_headroom=2.0, min_wall_distance=0.5)
    assert (house.min_headroom, house.min_wall_distance, house.min_room_area, house.height_scale) == (2.0, 0.5, 1.0, 1.0)


def test_a_2m_open_front_box_has_a_room_and_valid_views():
    from svlight.placement.viewpoints import house_rooms, sample_viewpoints

    record = open_front_box(2.0)
    scene = build_scene(record)
    assert house_rooms(scene, record) == []  # the house-sized rules: 2 m headroom, 0.5 m clearance
    r = scaled_floor_rules(record.bbox())
    rooms = house_rooms(scene, record, min_headroom=r.min_headroom, min_wall_distance=r.min_wall_distance,
                        min_room_area=r.min_room_area, cell_size=r.cell_size)
    assert len(rooms) == 1 and rooms[0][1].floor_y == pytest.approx(0.0, abs=1e-5)
    views = sample_viewpoints(scene, rooms[0][1], np.random.default_rng(3), 12, width=64, height=48,
                              height_range=(1.2 * r.height_scale, 1.8 * r.height_scale),
                              min_wall_distance=r.min_wall_distance, min_headroom=r.min_headroom)
    poses = [p for p, _ in views if p]
    assert len(poses) >= 3
    for p in poses:
        assert 0.0 < p["origin"][0] < 2.0 and 0.9 < p["origin"][1] < 1.95 and 0.0 < p["origin"][2] < 2.0
