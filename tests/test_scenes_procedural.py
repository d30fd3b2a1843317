"""Procedural houses of the boxes style: determinism, closed rooms, openings, furniture, lights.

The homes style is tested in test_scenes_procedural_homes.py."""

from __future__ import annotations

import re

import numpy as np
import pytest

from svlight.scenes.procedural import ProceduralParams, generate_house
from svlight.scenes.record import LABELS, SceneRecord
from svlight.scenes.validate import validate_record
from svlight.scenes.procedural.walls import face_normals

SEEDS = range(12)
BOXES = ProceduralParams(style="boxes", furniture_per_room=(1, 4))


def _triangles(record: SceneRecord, keep=lambda s: True) -> np.ndarray:
    return np.concatenate([s.vertices.astype(np.float64)[s.faces] for s in record.shapes if keep(s)])


def _first_hit(origins: np.ndarray, dirs: np.ndarray, tris: np.ndarray, eps: float = 1e-9) -> np.ndarray:
    """Distance to the nearest triangle per ray (inf on a miss): Möller–Trumbore, edges inclusive."""
    e1, e2 = tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0]
    best = np.full(len(dirs), np.inf)
    for i, (o, d) in enumerate(zip(origins, dirs)):
        p = np.cross(d, e2)
        det = np.einsum("ij,ij->i", e1, p)
        ok = np.abs(det) > 1e-14
        inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
        s = o - tris[:, 0]
        u = np.einsum("ij,ij->i", s, p) * inv
        q = np.cross(s, e1)
        v = (q @ d) * inv
        t = np.einsum("ij,ij->i", e2, q) * inv
        hit = ok & (u >= -eps) & (v >= -eps) & (u + v <= 1 + eps) & (t > 1e-7)
        if hit.any():
            best[i] = t[hit].min()
    return best


def _sphere_dirs(n: int) -> np.ndarray:
    k = np.arange(n) + 0.5
    z = 1 - 2 * k / n
    phi = np.pi * (1 + 5**0.5) * k
    r = np.sqrt(1 - z * z)
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)


def _same(a: SceneRecord, b: SceneRecord) -> bool:
    if [s.name for s in a.shapes] != [s.name for s in b.shapes] or a.meta != b.meta:
        return False
    return all(
        np.array_equal(x.vertices, y.vertices) and np.array_equal(x.faces, y.faces)
        and x.reflectance == y.reflectance and x.emission == y.emission and x.label == y.label
        for x, y in zip(a.shapes, b.shapes)
    )


def test_same_seed_gives_the_same_house_and_other_seeds_differ() -> None:
    a, b = generate_house("h", 7, BOXES), generate_house("h", 7, BOXES)
    assert _same(a, b)
    others = [generate_house("h", s, BOXES) for s in (8, 9)]
    assert not any(_same(a, o) for o in others)
    assert len({round(float(o.bbox()[1][0]), 6) for o in [a, *others]}) == 3


@pytest.mark.parametrize("seed", SEEDS)
def test_house_is_valid_labelled_and_named(seed: int) -> None:
    record = generate_house(f"h{seed}", seed, BOXES)
    validate_record(record, f"seed {seed}")
    labels = {s.label for s in record.shapes}
    assert {"wall", "floor", "ceiling", "window", "furniture"} <= labels <= set(LABELS)
    assert len({s.name for s in record.shapes}) == len(record.shapes)
    pattern = re.compile(r"^(room\d+_(wall_\d+|floor|ceiling|light_\d+|[a-z]+_\d+_[a-z]+(_\d+)?)|window_\d+)$")
    assert all(pattern.match(s.name) for s in record.shapes), [s.name for s in record.shapes]
    assert all(0 <= s.room < len(record.rooms) for s in record.shapes)
    assert 1 <= len(record.rooms) <= 4
    assert record.meta["seed"] == seed and record.meta["params"]["max_rooms"] == 4
    for s in record.shapes:
        if s.label == "wall":
            assert all(0.5 <= c <= 0.8 for c in s.reflectance)
        if s.label == "floor":
            assert all(0.2 <= c <= 0.5 for c in s.reflectance)


def test_every_house_has_a_window_even_when_windows_are_unlikely() -> None:
    params = ProceduralParams(style="boxes", furniture_per_room=(1, 4), window_probability=0.0)
    for seed in range(20):
        windows = [s for s in generate_house("h", seed, params).shapes if s.is_window]
        assert len(windows) == 1


def test_room_count_can_be_forced_and_rooms_tile_the_floor() -> None:
    for n in (1, 2, 3, 5):
        params = ProceduralParams(style="boxes", furniture_per_room=(1, 4), n_rooms=n, max_rooms=2)
        record = generate_house("h", 11, params)
        assert len(record.rooms) == n
        for room in record.rooms:
            floor = next(s for s in record.shapes if s.name == f"room{room.index}_floor")
            np.testing.assert_allclose(floor.vertices.min(0), room.bbox_min, atol=1e-5)
            np.testing.assert_allclose(floor.vertices.max(0), (room.bbox_max[0], 0.0, room.bbox_max[2]), atol=1e-5)
            size = np.subtract(room.bbox_max, room.bbox_min)
            assert 3.0 <= size[0] <= 6.0 and 3.0 <= size[2] <= 6.0 and 2.5 <= size[1] <= 3.0


@pytest.mark.parametrize("seed", [0, 3, 5])
def test_rooms_are_closed_except_for_windows(seed: int) -> None:
    record = generate_house("h", seed, ProceduralParams(style="boxes", furniture_per_room=(1, 4), n_rooms=3))
    solid = _triangles(record, lambda s: not s.is_window)
    windows = _triangles(record, lambda s: s.is_window)
    dirs = _sphere_dirs(300)
    escaped_total = 0
    for room in record.rooms:
        lo, hi = np.array(room.bbox_min), np.array(room.bbox_max)
        # Above every piece of furniture, below the ceiling lights.
        origin = np.array([(lo[0] + hi[0]) / 2, hi[1] - 0.3, (lo[2] + hi[2]) / 2])
        origins = np.tile(origin, (len(dirs), 1))
        t_solid = _first_hit(origins, dirs, solid)
        escaped = ~np.isfinite(t_solid)
        escaped_total += int(escaped.sum())
        # Every ray that leaves the house crosses a window, before any solid surface.
        if escaped.any():
            t_win = _first_hit(origins[escaped], dirs[escaped], windows)
            assert np.all(np.isfinite(t_win))
    assert escaped_total > 0  # windows are real holes


def test_doors_are_open_between_rooms() -> None:
    record = generate_house("h", 4, ProceduralParams(style="boxes", furniture_per_room=(1, 4), n_rooms=4))
    solid = _triangles(record, lambda s: not s.is_window)
    doors = [o for o in record.meta["openings"] if o["kind"] == "door"]
    assert len(doors) >= 3  # a connected 4-room grid has at least 3 shared walls
    for door in doors:
        corners = np.array(door["corners"])
        normal = np.cross(corners[1] - corners[0], corners[3] - corners[0])
        normal /= np.linalg.norm(normal)
        centre = corners.mean(axis=0)
        centre[1] = 1.0
        for sign in (1.0, -1.0):
            # 0.5 m in front of the door (its clearance is free of furniture), straight through it.
            start = centre - sign * 0.5 * normal
            t = _first_hit(start[None], (sign * normal)[None], solid)[0]
            assert t > 0.5 + 0.5, (door, t)
    shared = [s for s in record.shapes if s.label == "wall" and len(s.faces) > 2]
    assert all(len(s.faces) % 2 == 0 for s in shared)


def test_no_coincident_architecture() -> None:
    record = generate_house("h", 2, ProceduralParams(style="boxes", furniture_per_room=(1, 4), n_rooms=4))
    arch = [s for s in record.shapes if s.label in ("wall", "floor", "ceiling", "window")]

    def plane(shape):
        v = shape.vertices.astype(np.float64)
        axis = int(np.argmin(np.ptp(v, axis=0)))
        return axis, round(float(v[0, axis]), 5)

    def inside(point, tri, axis) -> bool:
        keep = [i for i in range(3) if i != axis]
        p, a, b, c = point[keep], tri[0][keep], tri[1][keep], tri[2][keep]
        def cross2(e, f):
            return e[0] * f[1] - e[1] * f[0]

        d = [cross2(b - a, p - a), cross2(c - b, p - b), cross2(a - c, p - c)]
        return all(x > 1e-9 for x in d) or all(x < -1e-9 for x in d)

    for i, a in enumerate(arch):
        for b in arch[i + 1 :]:
            if plane(a) != plane(b):
                continue
            axis = plane(a)[0]
            tri_b = b.vertices.astype(np.float64)[b.faces]
            for centroid in a.vertices.astype(np.float64)[a.faces].mean(axis=1):
                assert not any(inside(centroid, t, axis) for t in tri_b), (a.name, b.name)
    # Each shared wall is emitted once: one wall shape per door.
    doors = [o for o in record.meta["openings"] if o["kind"] == "door"]
    assert len({d["wall"] for d in doors}) == len(doors)


def _boxes(record: SceneRecord) -> list[dict]:
    return record.meta["pieces"]


def _overlap(a, b) -> bool:
    return a["bbox_min"][0] < b["bbox_max"][0] and b["bbox_min"][0] < a["bbox_max"][0] and \
        a["bbox_min"][2] < b["bbox_max"][2] and b["bbox_min"][2] < a["bbox_max"][2]


@pytest.mark.parametrize("seed", SEEDS)
def test_furniture_inside_its_room_apart_and_clear_of_doors(seed: int) -> None:
    record = generate_house("h", seed, BOXES)
    pieces = _boxes(record)
    assert all(any(p["room"] == r.index for p in pieces) for r in record.rooms)  # >= 1 piece per room
    for p in pieces:
        room = record.rooms[p["room"]]
        shapes = [s for s in record.shapes if s.name.startswith(p["name"] + "_")]
        verts = np.concatenate([s.vertices for s in shapes])
        assert np.all(verts >= np.array(room.bbox_min) - 1e-5) and np.all(verts <= np.array(room.bbox_max) + 1e-5)
        np.testing.assert_allclose(verts.min(0)[[0, 2]], np.array(p["bbox_min"])[[0, 2]], atol=1e-5)
        assert all(s.room == p["room"] for s in shapes)
    for i, a in enumerate(pieces):
        for b in pieces[i + 1 :]:
            assert not _overlap(a, b), (a["name"], b["name"])
    for door in (o for o in record.meta["openings"] if o["kind"] == "door"):
        c = np.array(door["corners"])
        n = np.cross(c[1] - c[0], c[3] - c[0])
        n /= np.linalg.norm(n)
        ends = np.concatenate([c[:2] - 0.5 * n, c[:2] + 0.5 * n])  # 0.5 m in front of the door, both sides
        zone = {"bbox_min": ends.min(0), "bbox_max": ends.max(0)}
        assert not any(_overlap(zone, p) for p in pieces), door


def test_tables_have_free_space_under_the_top() -> None:
    params = ProceduralParams(style="boxes", n_rooms=2, furniture_per_room=(3, 4))
    tables = []
    for seed in range(6):
        record = generate_house("h", seed, params)
        tables += [(record, p) for p in _boxes(record) if p["kind"] == "table"]
    assert tables
    for record, p in tables[:4]:
        solid = _triangles(record, lambda s: not s.is_window)
        top = next(s for s in record.shapes if s.name == p["name"] + "_top")
        y_under = float(top.vertices[:, 1].min()) - 0.01
        lo, hi = np.array(p["bbox_min"]), np.array(p["bbox_max"])
        xs = np.linspace(lo[0] + 0.15, hi[0] - 0.15, 3)
        zs = np.linspace(lo[2] + 0.15, hi[2] - 0.15, 3)
        origins = np.array([[x, y_under, z] for x in xs for z in zs])
        down = _first_hit(origins, np.tile([0.0, -1.0, 0.0], (len(origins), 1)), solid)
        np.testing.assert_allclose(down, y_under, atol=1e-5)  # the floor, nothing in between
        up = _first_hit(origins, np.tile([0.0, 1.0, 0.0], (len(origins), 1)), solid)
        np.testing.assert_allclose(up, 0.01, atol=1e-5)  # the underside of the top


def test_ceiling_lights_hang_1cm_below_the_ceiling_facing_down() -> None:
    params = ProceduralParams(style="boxes", furniture_per_room=(1, 4), light_base_radiance=0.2,
                              lights_per_room=(2, 2))
    record = generate_house("h", 1, params)
    lights = [s for s in record.shapes if re.match(r"room\d+_light_\d+$", s.name)]
    assert len(lights) == 2 * len(record.rooms)
    for s in lights:
        height = record.rooms[s.room].bbox_max[1]
        np.testing.assert_allclose(s.vertices[:, 1], height - 0.01, atol=1e-5)
        np.testing.assert_allclose(face_normals(s.vertices, s.faces), [[0, -1, 0]] * len(s.faces), atol=1e-9)
        luminance = np.dot([0.2126, 0.7152, 0.0722], s.emission)
        assert luminance == pytest.approx(0.2) and s.label == "light"
        assert max(s.emission) / min(s.emission) < 2.0  # a white, not a colour
    tints = {tuple(np.round(np.array(s.emission) / max(s.emission), 4)) for s in lights}
    assert len(tints) > 1


def test_floor_lamps_have_an_emissive_shade() -> None:
    params = ProceduralParams(style="boxes", furniture_per_room=(1, 4), lamp_probability=1.0, n_rooms=2)
    record = generate_house("h", 0, params)
    shades = [s for s in record.shapes if s.name.endswith("_shade")]
    assert len(shades) >= 1 and all(s.label == "light" and s.is_emitter for s in shades)
    poles = [s for s in record.shapes if s.name.endswith("_pole")]
    assert all(s.label == "furniture" and not s.is_emitter for s in poles)


def test_small_rooms_still_give_valid_houses() -> None:
    params = ProceduralParams(style="boxes", room_size=(1.5, 2.0), room_height=(2.2, 2.3), max_rooms=6,
                              furniture_per_room=(0, 3))
    for seed in range(10):
        validate_record(generate_house("h", seed, params), f"seed {seed}")
