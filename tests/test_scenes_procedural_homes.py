"""Procedural houses of the homes style: shapes, openings, furniture without intersections, materials."""

from __future__ import annotations

import numpy as np
import pytest
from test_scenes_procedural import _first_hit, _sphere_dirs, _triangles

from svlight.scenes.procedural.homes import LAMP_KINDS
from svlight.scenes.procedural import ProceduralParams, generate_house
from svlight.scenes.record import LABELS, SceneRecord
from svlight.scenes.validate import validate_record

SEEDS = range(6)


def _clear(s) -> bool:
    """Looked through: window openings and glass panes."""
    return s.is_window or (s.material is not None and s.material.kind == "thin_dielectric")


def test_same_seed_same_house_textures_included_and_other_seeds_differ() -> None:
    a, b, c = generate_house("h", 3), generate_house("h", 3), generate_house("h", 4)
    assert [s.name for s in a.shapes] == [s.name for s in b.shapes] and a.meta == b.meta
    assert sorted(a.textures) == sorted(b.textures) and sorted(a.textures) != sorted(c.textures)
    assert all(np.array_equal(x.vertices, y.vertices) and x.material == y.material for x, y in zip(a.shapes, b.shapes))


@pytest.mark.parametrize("seed", SEEDS)
def test_house_is_valid_and_round_trips(seed: int) -> None:
    record = generate_house(f"h{seed}", seed)
    validate_record(record, f"seed {seed}")
    assert {"wall", "floor", "ceiling", "window", "furniture", "light", "door"} <= {s.label for s in record.shapes}
    assert {s.label for s in record.shapes} <= set(LABELS)
    for s in record.shapes:
        if s.material is not None and s.material.base_color_texture is not None:
            assert s.uvs is not None and s.uvs.shape == (len(s.vertices), 2)
            assert s.material.base_color_texture in record.textures
    back = SceneRecord.from_arrays(*record.to_arrays())
    assert [s.material for s in back.shapes] == [s.material for s in record.shapes]
    assert sorted(back.textures) == sorted(record.textures)


def test_ceiling_heights_vary_and_some_rooms_are_l_shaped() -> None:
    records = [generate_house("h", s, ProceduralParams(n_rooms=3)) for s in range(8)]
    assert any(len({r.bbox_max[1] for r in rec.rooms}) > 1 for rec in records)
    notched = [(rec, int(k)) for rec in records for k in rec.meta["notches"]]
    assert notched
    for rec, k in notched[:3]:
        x0, z0, x1, z1 = rec.meta["notches"][str(k)]
        floor = next(s for s in rec.shapes if s.name == f"room{k}_floor")
        centre = np.array([[0.5 * (x0 + x1), 1.0, 0.5 * (z0 + z1)]])
        # No floor under the notch; the room's floor covers the rest of its box.
        assert not np.isfinite(_first_hit(centre, np.array([[0.0, -1.0, 0.0]]), _triangles(rec, lambda s: s is floor)))
        lo = rec.rooms[k].bbox_min
        assert floor.vertices[:, [0, 2]].min(0).tolist() == pytest.approx([lo[0], lo[2]])


@pytest.mark.parametrize("seed", [0, 1, 5])
def test_rooms_are_closed_except_for_windows(seed: int) -> None:
    record = generate_house("h", seed, ProceduralParams(n_rooms=3, l_shape_probability=1.0))
    solid = _triangles(record, lambda s: not _clear(s))
    windows = _triangles(record, lambda s: s.is_window)
    dirs = _sphere_dirs(200)
    escaped_total = 0
    for room in record.rooms:
        lo, hi = np.array(room.bbox_min), np.array(room.bbox_max)
        notch = record.meta["notches"].get(str(room.index))
        x = (lo[0] + hi[0]) / 2 if notch is None else (lo[0] + 0.5 if notch[0] > lo[0] else hi[0] - 0.5)
        origins = np.tile([x, 2.0, (lo[2] + hi[2]) / 2], (len(dirs), 1))
        t = _first_hit(origins, dirs, solid)
        escaped = ~np.isfinite(t)
        escaped_total += int(escaped.sum())
        if escaped.any():
            assert np.all(np.isfinite(_first_hit(origins[escaped], dirs[escaped], windows)))
    assert escaped_total > 0


def _overlap3(a, b) -> bool:
    return all(a["bbox_min"][i] < b["bbox_max"][i] - 1e-6 and b["bbox_min"][i] < a["bbox_max"][i] - 1e-6
               for i in range(3))


@pytest.mark.parametrize("seed", SEEDS)
def test_furniture_inside_apart_clear_of_doors_and_notches(seed: int) -> None:
    record = generate_house("h", seed)
    pieces = record.meta["pieces"]
    for p in pieces:
        room = record.rooms[p["room"]]
        verts = np.concatenate([s.vertices for s in record.shapes if s.name.startswith(p["name"] + "_")
                                or s.name == p["name"]])
        assert np.all(verts >= np.array(room.bbox_min) - 1e-4) and np.all(verts <= np.array(room.bbox_max) + 1e-4)
        notch = record.meta["notches"].get(str(p["room"]))
        if notch is not None:
            zone = {"bbox_min": [notch[0], -1, notch[1]], "bbox_max": [notch[2], 99, notch[3]]}
            assert not _overlap3(zone, p), p["name"]
    for i, a in enumerate(pieces):
        for b in pieces[i + 1:]:
            assert not _overlap3(a, b), (a["name"], b["name"])
    for door in (o for o in record.meta["openings"] if o["kind"] == "door"):
        c = np.array(door["corners"])
        n = np.cross(c[1] - c[0], c[3] - c[0])
        n /= np.linalg.norm(n)
        centre = c.mean(axis=0)
        centre[1] = 1.0
        solid = _triangles(record, lambda s: not _clear(s))
        for sign in (1.0, -1.0):  # walk through the doorway: the leaf stands aside
            assert _first_hit((centre - sign * 0.5 * n)[None], (sign * n)[None], solid)[0] > 1.0, door


def test_rooms_are_furnished_with_many_categories_and_textured_materials() -> None:
    counts, cats, textured, kinds = [], [], set(), set()
    for seed in range(5):
        record = generate_house("h", seed)
        for room in record.rooms:
            mine = [p for p in record.meta["pieces"] if p["room"] == room.index and p["kind"] not in LAMP_KINDS]
            counts.append(len(mine))
            cats.append(len({p["kind"] for p in mine}))
        textured |= {s.material.name for s in record.shapes if s.material and s.material.base_color_texture}
        kinds |= {s.material.kind for s in record.shapes if s.material}
        assert any(p["kind"] in LAMP_KINDS for p in record.meta["pieces"])
    assert np.median(counts) >= 6 and np.median(cats) >= 4
    assert {"wood_planks", "tiles", "plaster", "fabric", "carpet"} <= textured | {"tiles"} and len(textured) >= 5
    assert {"diffuse", "plastic", "principled", "conductor", "thin_dielectric"} <= kinds


def test_windows_have_frames_and_one_glass_sheet_per_light_with_nothing_opaque_outside_it() -> None:
    record = generate_house("h", 2)
    windows = [s for s in record.shapes if s.is_window]
    assert windows
    for w in windows:
        frame = next(s for s in record.shapes if s.name == f"{w.name}_frame")
        glass = next(s for s in record.shapes if s.name == f"{w.name}_glass")
        assert frame.label == glass.label == "other" and glass.material.kind == "thin_dielectric"
        lo, hi = w.vertices.min(0), w.vertices.max(0)
        axis = int(np.argmin(hi - lo))  # the wall normal
        plane = float(lo[axis])
        g = glass.vertices.reshape(-1, 3)
        # One sheet (a thindielectric surface is a whole pane), 2 cm outside the wall plane; a
        # closed slab would be two panes (double glazing).
        assert np.ptp(g[:, axis]) == 0.0 and 0.0 < abs(g[0, axis] - plane) <= 0.03
        assert len(glass.faces) in (2, 4)  # one light, or two beside a mullion
        # The glass ends at the frame's bars: inside the opening, inset by the bar width.
        others = [k for k in range(3) if k != axis]
        assert np.all(g[:, others] >= lo[others] + 0.05 - 1e-5) and np.all(g[:, others] <= hi[others] - 0.05 + 1e-5)
        # Nothing of the frame lies outside the glass plane: the pane would mirror the sun onto it.
        outward = np.sign(g[0, axis] - plane)
        depth = (frame.vertices.reshape(-1, 3)[:, axis] - g[0, axis]) * outward
        assert depth.max() <= 1e-6
    assert not any(s.name.endswith("_glass") for s in
                   generate_house("h", 2, ProceduralParams(glass_panes=False)).shapes)
