"""The 3D-FRONT source on a fixture house that reproduces what real house files hold (see
``threedfront_fixtures``): unpublished entries, bogus normals, opening reveals, bay windows,
centimetre models, numeric strings, UVTransform, glass parts, lamps through the ceiling, broken
meshes; plus placement, the missing-file policy, listing and digests."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from threedfront_fixtures import (
    CEILING_LAMP, FLOOR_JID, FLOOR_TEXTURE, HOUSE_UID, LAMP, PENDANT, PICTURE, SOFA, SOFA_TEXTURE, TABLE,
    EMPTY_MESH, UNPUBLISHED, UNRESOLVED, house_json, write_front_dataset)
from svlight.scenes.record import SceneError, SceneRecord, Shape, Texture
from svlight.scenes.sources import list_houses, load_house
from svlight.scenes.threedfront import load_front_house
from svlight.scenes.threedfront.orient import face_normals
from svlight.scenes.threedfront.transform import place_points, quaternion_matrix
from svlight.pipeline.config import preset_config


@pytest.fixture(scope="module")
def dataset(tmp_path_factory) -> dict[str, Path]:
    return write_front_dataset(tmp_path_factory.mktemp("front"))


def _section(d: dict[str, Path], **over) -> dict:
    return {"future_path": str(d["future"]), "texture_path": str(d["textures"]), **over}


@pytest.fixture(scope="module")
def record(dataset) -> SceneRecord:
    return load_front_house(dataset["front"] / f"{HOUSE_UID}.json", _section(dataset))


def _by_label(rec: SceneRecord, label: str) -> list:
    return [s for s in rec.shapes if s.label == label]


def test_quaternions_are_x_y_z_w_as_scipy_reads_them() -> None:
    rng = np.random.default_rng(3)
    for q in rng.normal(size=(5, 4)):
        q /= np.linalg.norm(q)
        assert np.allclose(quaternion_matrix(tuple(q)), Rotation.from_quat(q).as_matrix(), atol=1e-12)
    # 90 degrees about +Y turns model +X to world -Z, after the per-axis scale, before the translation.
    s = np.sin(np.pi / 4)
    out = place_points(np.array([[1.0, 0.0, 0.0]]), np.array([1.0, 2.0, 3.0]), np.array([0, s, 0, s]),
                       np.array([2.0, 1.0, 1.0]))
    assert np.allclose(out, [[1.0, 2.0, 1.0]])


def test_normals_stay_perpendicular_under_non_uniform_scale() -> None:
    from svlight.scenes.threedfront.transform import place_normals

    # A 45-degree slope in x-y with its normal; squash x by 3 and turn 30 degrees about +Y.
    tri = np.array([[0.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    n = np.array([[1.0, -1.0, 0.0]]) / np.sqrt(2)
    pos, scale = np.array([0.5, 0, 0]), np.array([3.0, 1, 1])
    rot = np.array([0, np.sin(np.pi / 12), 0, np.cos(np.pi / 12)])
    w = place_points(tri, pos, rot, scale)
    m = place_normals(n, rot, scale)[0]
    assert np.isclose(np.linalg.norm(m), 1.0)
    assert np.allclose([(w[1] - w[0]) @ m, (w[2] - w[0]) @ m], 0.0, atol=1e-12)


def test_labels_rooms_openings_and_unpublished_entries(record: SceneRecord) -> None:
    assert record.house_id == HOUSE_UID and record.source == "3dfront"
    assert [r.name for r in record.rooms] == ["LivingRoom-101", "Bedroom-102"]
    assert record.meta["room_types"] == ["LivingRoom", "Bedroom"]
    assert np.allclose(record.rooms[0].bbox_min, (0, 0, 0)) and np.allclose(record.rooms[0].bbox_max, (4, 2.6, 3))
    assert np.allclose(record.rooms[1].bbox_min, (4, 0, 0)) and np.allclose(record.rooms[1].bbox_max, (7, 2.6, 3))
    assert {s.label for s in record.shapes} == {"floor", "ceiling", "wall", "window", "door", "furniture", "light"}
    # The Window mesh is the opening's reveals: kept solid; its portal spans the opening mid-wall.
    (reveals,) = [s for s in record.shapes if s.name.endswith("/Window/m-window")]
    assert reveals.label == "wall" and len(reveals.faces) == 8
    pane, portal = sorted(_by_label(record, "window"), key=lambda s: s.name)
    assert portal.room == 0 and portal.name.endswith("m-window/opening")
    assert np.allclose(portal.vertices.min(0), (1.5, 0.9, -0.1))
    assert np.allclose(portal.vertices.max(0), (2.5, 2.0, -0.1))
    (door,) = _by_label(record, "door")
    assert np.allclose(door.vertices.min(0), (3.95, 0.0, 1.0)) and np.allclose(door.vertices.max(0), (4.05, 2.1, 1.9))
    assert len(_by_label(record, "floor")) == 2 and {s.room for s in _by_label(record, "floor")} == {0, 1}
    # Entries without "valid" (a door and a window, never published) are counted, not errors; so
    # is a door placed with no entry at all, and a mesh entry with no geometry.
    assert record.meta["unpublished"] == 3 and record.meta["unpublished_entries"] == 2
    assert record.meta["unresolved_refs"] == [f"LivingRoom-101/furniture/9: {UNRESOLVED}"]
    assert record.meta["empty_meshes"] == [EMPTY_MESH]
    assert not any(u in s.name for s in record.shapes for u in (*UNPUBLISHED, UNRESOLVED, "bottomFace"))
    assert record.meta["skipped"] == [] and record.meta["skipped_count"] == 0
    assert record.meta["outside"] == []


def test_only_a_present_true_valid_key_publishes_an_entry(tmp_path: Path) -> None:
    from svlight.scenes.threedfront.house_json import parse_house

    data = house_json()
    data["furniture"][0]["valid"] = "yes"  # not the literal true the toolbox keeps
    path = tmp_path / "h.json"
    path.write_text(json.dumps(data))
    f = parse_house(path).furniture
    assert not f["f-sofa"].valid and not f[UNPUBLISHED[0]].valid and f["f-lamp"].valid


def test_bay_window_keeps_its_boards_and_frames_and_opens_only_the_panes(record: SceneRecord) -> None:
    pane = next(s for s in record.shapes if s.name.endswith("m-bay/pane"))
    solid = next(s for s in record.shapes if s.name.endswith("BayWindow/m-bay"))
    assert pane.label == "window" and len(pane.faces) == 6  # front and two side panes
    assert solid.label == "wall" and len(solid.faces) == 8  # seat board, header, mullion, transom
    n, _ = face_normals(solid.vertices, solid.faces)
    flat = np.abs(n[:, 1]) > 0.7
    c = solid.vertices[solid.faces].mean(axis=1)
    assert np.all(n[flat & (c[:, 1] < 1.0), 1] > 0) and np.all(n[flat & (c[:, 1] > 2.0), 1] < 0)  # seat up, header down
    assert record.meta["facing"]["bay_pane_faces"] == 6


def test_faces_shade_the_way_their_geometry_says_not_the_file_normals(record: SceneRecord) -> None:
    from svlight.scenes.threedfront.checks import house_checks

    checks = house_checks(record)
    assert checks["floor_up"] >= 0.99 and checks["ceiling_down"] >= 0.99 and checks["walls_into_room"] >= 0.99
    assert checks["wall_faces"] >= 20
    # The file's normals were all wrong for floors, and the floors wound downwards: every face was turned.
    facing = record.meta["facing"]
    assert facing["file_normals_floor_agree"] == 0 and facing["file_normals_floor_faces"] == 4
    assert facing["flipped_floor"] == 4 and facing["flipped_wall"] > 0
    assert all(s.normals is None for s in record.shapes if s.label in ("floor", "ceiling", "wall"))
    # Reveals face into their opening.
    reveals = next(s for s in record.shapes if s.name.endswith("/Window/m-window"))
    n, _ = face_normals(reveals.vertices, reveals.faces)
    centre = 0.5 * (reveals.vertices.min(0) + reveals.vertices.max(0))
    assert np.all(np.einsum("ij,ij->i", n, centre - reveals.vertices[reveals.faces].mean(axis=1)) > 0)


def test_the_facing_checks_can_fail(record: SceneRecord) -> None:
    """The guard sees a record wound as the file was: floors down, half the walls backwards."""
    from dataclasses import replace as dc_replace

    from svlight.scenes.threedfront.checks import house_checks

    shapes = [dc_replace(s, faces=s.faces[:, ::-1].copy()) if s.label in ("floor", "ceiling") else s
              for s in record.shapes]
    wall = next(i for i, s in enumerate(shapes) if "/WallInner/" in s.name)
    shapes[wall] = dc_replace(shapes[wall], faces=shapes[wall].faces[:, ::-1].copy())
    bad = house_checks(SceneRecord(record.house_id, record.source, shapes, record.rooms))
    assert bad["floor_up"] == 0.0 and bad["ceiling_down"] == 0.0 and bad["walls_into_room"] < 0.99


def test_centimetre_models_are_scaled_and_recorded(record: SceneRecord, tmp_path: Path) -> None:
    parts = [s for s in record.shapes if "furniture/4/" in s.name]
    v = np.concatenate([s.vertices for s in parts])
    assert np.allclose(np.ptp(v, axis=0), (0.8, 0.58, 0.04), atol=1e-4)
    assert dict(record.meta["scaled_models"]) == {PICTURE: "centimetres: extent 80 is 100x the entry's size"}
    # Without the entry's bbox the size alone gives it away.
    data = house_json()
    del next(f for f in data["furniture"] if f["jid"] == PICTURE)["bbox"]
    d = write_front_dataset(tmp_path, {"h": data})
    rec = load_front_house(d["front"] / "h.json", _section(d))
    assert "no size to compare" in dict(rec.meta["scaled_models"])[PICTURE]
    from svlight.scenes.threedfront.checks import house_checks

    assert house_checks(rec)["oversized"] == 0 and house_checks(rec)["outside_envelope"] == 0


def test_entry_sizes_as_extents_corners_or_half_size(tmp_path: Path) -> None:
    from svlight.scenes.threedfront.house_json import parse_house

    data = house_json()
    entry = next(f for f in data["furniture"] if f["jid"] == PICTURE)
    corners = [[x, y, z] for x in (-0.4, 0.4) for y in (0.0, 0.58) for z in (-0.02, 0.02)]
    entry["bbox"] = corners
    path = tmp_path / "h.json"
    path.write_text(json.dumps(data))
    assert np.allclose(parse_house(path).furniture["f-picture"].bbox, (0.8, 0.58, 0.04))
    del entry["bbox"]
    entry["size"] = [0.4, 0.29, 0.02]  # half extents, as some writers put it
    d = write_front_dataset(tmp_path / "d", {"h": data})
    rec = load_front_house(d["front"] / "h.json", _section(d))
    assert "x the entry's size" in dict(rec.meta["scaled_models"])[PICTURE]


def test_units_rule() -> None:
    from svlight.scenes.threedfront.units import model_scale

    assert model_scale(np.array([0.9, 0.76, 0.46]), (0.9, 0.76, 0.46)) == (1.0, "")
    assert model_scale(np.array([90.0, 76.0, 46.0]), (0.46, 0.9, 0.76))[0] == 0.01  # axes in any order
    assert model_scale(np.array([3.0, 2.5, 0.1]), None) == (1.0, "")  # a large wardrobe in metres
    assert model_scale(np.array([12.0, 5.0, 1.0]), None)[0] == 0.01


def test_materials_as_the_file_says(record: SceneRecord, tmp_path: Path) -> None:
    floor = next(s for s in record.shapes if s.name.endswith("m-floor-lr"))
    assert np.allclose(floor.uvs.max(0), (2.0, 2.0))  # UVTransform tiles the floor texture twice
    assert record.meta["dropped_maps"] == ["material mat-wall: normal map "
                                           "https://example.invalid/i/9a8b-wall-normal/normal.jpg"]
    (glass,) = [s for s in record.shapes if s.name.endswith("/glass_001")]
    assert glass.material.kind == "thin_dielectric" and record.meta["glass_parts"] == 1
    legs = next(s for s in record.shapes if s.name.endswith("furniture/6/solid_002"))
    assert legs.material.kind == "diffuse"
    # A texture is found by its material's jid even where its URL names another folder.
    from svlight.scenes.threedfront.house_loader import mesh_texture_file

    d = write_front_dataset(tmp_path)
    assert mesh_texture_file(str(d["textures"]), "https://x.invalid/i/other/a.jpg", FLOOR_JID) == \
        d["textures"] / FLOOR_JID / "texture.png"
    assert mesh_texture_file(str(d["textures"]), f"https://x.invalid/i/{FLOOR_JID}/a.jpg") == \
        d["textures"] / FLOOR_JID / "texture.png"
    # Colours are albedos no brighter than white paint: the ceiling's (250, 250, 250) and the
    # real houses' many (255, 255, 255) reflect 90%, not 96-100%; a wall's hue is kept.
    from svlight.scenes.record import srgb_to_linear
    from svlight.scenes.threedfront.house_loader import MAX_ALBEDO

    ceiling = next(s for s in record.shapes if s.name.endswith("m-ceil-lr"))
    assert np.allclose(ceiling.material.base_color, (MAX_ALBEDO,) * 3)
    wall = next(s for s in record.shapes if s.name.endswith("m-wall-lr"))
    assert np.allclose(wall.material.base_color, srgb_to_linear(np.array([230, 225, 215]) / 255.0), atol=1e-6)


def test_numeric_strings_are_numbers(record: SceneRecord) -> None:
    ceiling = next(s for s in record.shapes if s.name.endswith("m-ceil-br"))
    assert np.allclose(ceiling.vertices.min(0), (4, 2.6, 0)) and len(ceiling.faces) == 2


def test_lamps_hang_below_their_ceiling(record: SceneRecord) -> None:
    from svlight.scenes.threedfront.checks import house_checks

    lamps = {m["jid"]: m for m in record.meta["lamps"]}
    assert lamps[CEILING_LAMP]["lowered_m"] == pytest.approx(0.51, abs=1e-4)
    assert lamps[LAMP]["lowered_m"] == 0.0 and lamps[PENDANT]["lowered_m"] == 0.0  # touching is not above
    shade = next(s for s in record.shapes if "furniture/5/" in s.name and s.label == "light")
    assert shade.vertices[:, 1].max() == pytest.approx(2.59, abs=1e-5)
    checks = house_checks(record)
    assert checks["lamps"] == 3 and checks["lamps_below_ceiling"] == 3


def _broken_mesh_house(kind: str) -> dict:
    data = house_json(f"broken-{kind}")
    mesh = next(m for m in data["mesh"] if m["uid"] == "m-wall-br")
    if kind == "empty":
        mesh["xyz"], mesh["faces"] = [], []
    elif kind == "index":
        mesh["faces"][-1] = 999
    else:
        mesh["xyz"][4] = float("nan")
    return data


def test_an_emptied_wall_is_counted_not_an_error_under_either_policy(tmp_path: Path) -> None:
    d = write_front_dataset(tmp_path, {"b": _broken_mesh_house("empty")})
    for missing in ("fail", "skip"):
        rec = load_front_house(d["front"] / "b.json", _section(d, missing=missing))
        assert rec.meta["empty_meshes"] == ["m-wall-br", EMPTY_MESH] and rec.meta["skipped_count"] == 0
        assert not any("m-wall-br" in s.name for s in rec.shapes) and len(rec.rooms) == 2


@pytest.mark.parametrize("kind,why", [("index", "face index out of range"), ("nan", "non-finite coordinates")])
def test_a_broken_mesh_fails_or_skips_only_itself(tmp_path: Path, kind: str, why: str) -> None:
    d = write_front_dataset(tmp_path, {"b": _broken_mesh_house(kind)})
    house = d["front"] / "b.json"
    with pytest.raises(SceneError) as err:
        load_front_house(house, _section(d))
    msg = str(err.value)
    assert str(house) in msg and f"house broken-{kind}" in msg and "uid m-wall-br" in msg and why in msg
    assert "\n" not in msg
    rec = load_front_house(house, _section(d, missing="skip"))
    assert rec.meta["skipped_count"] == 1 and "uid m-wall-br" in rec.meta["skipped"][0]
    assert not any("m-wall-br" in s.name for s in rec.shapes)
    assert any("m-bay" in s.name for s in rec.shapes) and len(rec.rooms) == 2  # the rest of the house stays
    arrays = [s.vertices for s in rec.shapes]
    assert all(np.isfinite(a).all() for a in arrays)  # nothing non-finite reaches the renderer


def test_a_broken_model_fails_or_skips_only_itself(tmp_path: Path) -> None:
    d = write_front_dataset(tmp_path)
    obj = d["future"] / TABLE / "raw_model.obj"
    obj.write_text(obj.read_text().replace("v  ", "v  nan ", 1).replace("v  nan ", "v  ", 0))
    text = obj.read_text().splitlines()
    i = next(k for k, line in enumerate(text) if line.startswith("v "))
    text[i] = "v  nan 0.74 -0.45"
    obj.write_text("\n".join(text) + "\n")
    house = d["front"] / f"{HOUSE_UID}.json"
    with pytest.raises(SceneError) as err:
        load_front_house(house, _section(d))
    msg = str(err.value)
    assert str(obj) in msg and f"house {HOUSE_UID}" in msg and "furniture f-table" in msg
    rec = load_front_house(house, _section(d, missing="skip"))
    assert rec.meta["skipped_count"] == 1 and not any("furniture/6/" in s.name for s in rec.shapes)
    assert any(s.name.endswith("furniture/0/seat") for s in rec.shapes)


def test_placements_outside_the_house_are_dropped_and_listed(tmp_path: Path) -> None:
    data = house_json()
    child = next(c for c in data["scene"]["room"][0]["children"] if c["ref"] == "f-sofa")
    child["pos"] = [30.0, 0.0, 2.4]
    d = write_front_dataset(tmp_path, {"h": data})
    rec = load_front_house(d["front"] / "h.json", _section(d))
    assert len(rec.meta["outside"]) == 1 and "furniture f-sofa" in rec.meta["outside"][0]
    assert not any(s.name.startswith("LivingRoom-101/furniture/0/") for s in rec.shapes)


def test_lamps_emit_from_their_shades_only(record: SceneRecord) -> None:
    lights = [s for s in _by_label(record, "light")]
    assert len(lights) == 3 and all(s.emitter_two_sided for s in lights)
    assert all(s.emission == pytest.approx((0.12, 0.12, 0.12)) for s in lights)
    assert not any(s.is_emitter for s in record.shapes if s.label != "light")  # the MTL's Ke is ignored
    floor_lamp = next(s for s in lights if "furniture/1/" in s.name)
    assert floor_lamp.vertices[:, 1].min() >= 1.2 - 1e-6  # its shade (1.2 .. 1.6 m), not pole or base
    pendant = next(s for s in lights if s.room == 1)
    assert "lampshade" in pendant.name and np.allclose(pendant.vertices[:, 1].min(), 1.7)
    rules = {m["jid"]: m["rule"] for m in record.meta["lamps"]}
    assert rules[LAMP].startswith("standing lamp") and rules[PENDANT] == "named parts" and len(rules) == 3


def test_sofa_is_textured_instanced_and_placed(record: SceneRecord) -> None:
    parts = [s for s in record.shapes if s.label == "furniture" and s.name.split("/")[-1] in ("seat", "back")]
    assert len(parts) == 4  # two placements of the sofa, two parts each
    keys = {s.material.base_color_texture for s in parts}
    assert keys == {Texture.key_of(SOFA_TEXTURE)} and np.array_equal(record.textures[keys.pop()].pixels, SOFA_TEXTURE)
    assert all(s.uvs is not None and len(s.uvs) == len(s.vertices) for s in parts)
    lo = np.min([s.vertices.min(0) for s in parts if s.room == 0], axis=0)
    hi = np.max([s.vertices.max(0) for s in parts if s.room == 0], axis=0)
    assert np.allclose(lo, (1.0, 0.0, 1.95)) and np.allclose(hi, (3.0, 0.9, 2.85))
    # The bedroom's copy: x scaled by 0.8, then turned 90 degrees about +Y: 0.9 m along x, 1.6 m along z.
    lo = np.min([s.vertices.min(0) for s in parts if s.room == 1], axis=0)
    hi = np.max([s.vertices.max(0) for s in parts if s.room == 1], axis=0)
    assert np.allclose(hi - lo, (0.9, 0.9, 1.6), atol=1e-5)
    floor = _by_label(record, "floor")[0]
    assert np.array_equal(record.textures[floor.material.base_color_texture].pixels, FLOOR_TEXTURE)


def test_round_trip_through_arrays(record: SceneRecord) -> None:
    back = SceneRecord.from_arrays(*record.to_arrays())
    assert [s.name for s in back.shapes] == [s.name for s in record.shapes]
    assert back.meta["lamps"] == record.meta["lamps"] and len(back.textures) == len(record.textures)


def _broken(tmp: Path) -> dict[str, Path]:
    return write_front_dataset(tmp, {"good": house_json("good"),
                                     "broken": house_json("broken", sofa_jid="no-such-sofa")})


def test_missing_model_fails_the_house_naming_the_file(tmp_path: Path) -> None:
    d = _broken(tmp_path)
    with pytest.raises(SceneError) as err:
        load_front_house(d["front"] / "broken.json", _section(d))
    msg = str(err.value)
    assert "\n" not in msg and str(d["future"] / "no-such-sofa" / "raw_model.obj") in msg


def test_skip_policy_drops_the_object_and_counts_it(tmp_path: Path) -> None:
    d = _broken(tmp_path)
    (d["future"] / LAMP / "texture.png").unlink()
    rec = load_front_house(d["front"] / "broken.json", _section(d, missing="skip"))
    assert rec.meta["skipped_count"] == 3  # the sofa whose model is missing, placed twice, and the lamp
    assert any("no-such-sofa/raw_model.obj" in s for s in rec.meta["skipped"])
    assert any(f"{LAMP}/texture.png" in s for s in rec.meta["skipped"])
    assert not any(s.name.endswith(("/seat", "/back")) for s in rec.shapes)
    with pytest.raises(SceneError, match="texture.png"):
        load_front_house(d["front"] / "good.json", _section(d))


def test_missing_category_and_mesh_texture_are_reported(tmp_path: Path) -> None:
    d = write_front_dataset(tmp_path)
    info = [e for e in json.loads((d["future"] / "model_info.json").read_text()) if e["model_id"] != "pendant-0003"]
    (d["future"] / "model_info.json").write_text(json.dumps(info))
    house = d["front"] / f"{HOUSE_UID}.json"
    with pytest.raises(SceneError, match="no category for model pendant-0003") as err:
        load_front_house(house, _section(d))
    assert str(d["future"] / "model_info.json") in str(err.value)
    with pytest.raises(SceneError, match="3D-FRONT texture of material mat-floor not found"):
        load_front_house(house, _section(d, texture_path=str(tmp_path / "elsewhere")))
    # Without a texture folder the meshes keep their colours, and the record says so.
    write_front_dataset(tmp_path)
    rec = load_front_house(house, _section(d, texture_path=""))
    assert _by_label(rec, "floor")[0].material.base_color_texture is None
    assert any("texture_path is empty" in n for n in rec.meta["notes"])


def test_bad_house_files_name_the_file_and_key(tmp_path: Path) -> None:
    d = write_front_dataset(tmp_path)
    bad = house_json("bad")
    bad["mesh"][0]["faces"] = bad["mesh"][0]["faces"][:-1]
    path = d["front"] / "bad.json"
    path.write_text(json.dumps(bad))
    with pytest.raises(SceneError, match=r"bad\.json: house bad: mesh\[0\] \(uid m-floor-lr, type Floor\): "
                                         r"'faces' holds 5 indices"):
        load_front_house(path, _section(d))
    path.write_text("{not json")
    with pytest.raises(SceneError, match="invalid JSON"):
        load_front_house(path, _section(d))
    with pytest.raises(SceneError, match="future_path is empty"):
        load_front_house(d["front"] / f"{HOUSE_UID}.json", {"future_path": ""})


def test_sources_list_and_load_with_content_digests(tmp_path: Path) -> None:
    d = _broken(tmp_path)
    cfg = preset_config("smoke", {"scenes": {"source": "3dfront", "paths": [str(d["front"])],
                                             "threedfront": _section(d)}}).scenes
    refs = list_houses(cfg)
    assert [r.house_id for r in refs] == ["broken", "good"] and all(r.source == "3dfront" for r in refs)
    good = refs[1]
    assert load_house(good, cfg).house_id == "good"
    # Editing a model the house places changes its digest: the listed unit refuses the stale files.
    png = (d["future"] / SOFA / "texture.png").read_bytes()
    (d["future"] / SOFA / "texture.png").write_bytes(png + b"\0")
    assert list_houses(cfg)[1].digest != good.digest
    with pytest.raises(SceneError, match="changed since it was listed"):
        load_house(good, cfg)
    empty = tmp_path / "empty"
    empty.mkdir()
    cfg.paths = [str(empty)]
    with pytest.raises(SceneError, match="holds no 3D-FRONT house files"):
        list_houses(cfg)
    cfg.paths = [str(d["front"])]
    cfg.threedfront.future_path = str(tmp_path / "nowhere")
    with pytest.raises(SceneError, match="future_path: .*nowhere is not a folder"):
        list_houses(cfg)


def test_options_key_houses_through_their_digest_not_the_config_slice(dataset) -> None:
    from svlight.pipeline.config import keyed_slice
    from svlight.scenes.threedfront import FrontOptions, house_digest

    house = dataset["front"] / f"{HOUSE_UID}.json"
    base = house_digest(house, FrontOptions.of(_section(dataset)))[1]
    assert house_digest(house, FrontOptions.of(_section(dataset, lamp_radiance=0.5)))[1] != base
    assert house_digest(house, FrontOptions.of(_section(dataset, missing="skip")))[1] != base
    assert house_digest(house, FrontOptions.of(_section(dataset, future_path=str(dataset["future"]) + "/")))[1] == base
    # Procedural, mesh and XML builds keep their ingest keys: the section is not in the scenes slice.
    cfg = preset_config("paper", {"scenes": {"threedfront": {"lamp_radiance": 0.5}}})
    assert "threedfront" not in keyed_slice(cfg, ("scenes",))["scenes"]


def test_config_file_paths_are_relative_to_the_file(tmp_path: Path) -> None:
    from svlight.pipeline.config import load_config

    (tmp_path / "cfg.toml").write_text('[scenes]\nsource = "3dfront"\npaths = ["data/3D-FRONT"]\n'
                                       '[scenes.threedfront]\nfuture_path = "data/3D-FUTURE-model"\nmissing = "skip"\n')
    front = load_config(tmp_path / "cfg.toml").scenes.threedfront
    assert front.future_path == str((tmp_path / "data" / "3D-FUTURE-model").resolve())
    assert front.texture_path == "" and front.missing == "skip"
    (tmp_path / "bad.toml").write_text('[scenes.threedfront]\nmissing = "ignore"\n')
    with pytest.raises(Exception, match="scenes.threedfront.missing"):
        load_config(tmp_path / "bad.toml")


def test_the_record_renders_straight_from_the_loader(record: SceneRecord) -> None:
    """Its white-tinted 8-bit textures come from PIL read-only: the scene builder must still take them."""
    pytest.importorskip("mitsuba")
    from render_scenes import use_render_variant
    from svlight.mitsuba.camera_render import render_camera
    from svlight.mitsuba.variant import is_jit_variant

    use_render_variant()
    if not is_jit_variant():
        pytest.skip("renders need a JIT variant")
    assert not next(iter(record.textures.values())).pixels.flags.writeable
    # From the living room's door side towards the sofa and the floor lamp.
    pose = {"origin": [3.0, 1.4, 0.6], "target": [2.0, 0.6, 2.6], "up": [0.0, 1.0, 0.0], "fov_deg": 70.0}
    rgb = render_camera(record, pose, width=16, height=12, spp=4, aov_spp=1)["rgb"]
    assert np.isfinite(rgb).all() and float(np.median(rgb)) > 0


def test_a_corrupt_model_texture_follows_the_policy(tmp_path: Path) -> None:
    d = write_front_dataset(tmp_path)
    (d["future"] / SOFA / "texture.png").write_bytes(b"not a png")
    house = d["front"] / f"{HOUSE_UID}.json"
    with pytest.raises(SceneError, match="unreadable texture image") as err:
        load_front_house(house, _section(d))
    assert str(d["future"] / SOFA / "texture.png") in str(err.value)
    rec = load_front_house(house, _section(d, missing="skip"))
    assert rec.meta["skipped_count"] == 2 and all("unreadable texture" in s for s in rec.meta["skipped"])


def test_house_file_categories_stand_in_for_model_info(tmp_path: Path) -> None:
    from svlight.scenes.threedfront.house_json import parse_house

    data = house_json()
    data["furniture"][0]["category"] = "Three-seat / Multi-seat Sofa"
    data["furniture"][1]["title"] = "floor lamp/Nordic brass 1.6 m"
    path = tmp_path / "h.json"
    path.write_text(json.dumps(data))
    f = parse_house(path).furniture
    assert f["f-sofa"].category == "Three-seat / Multi-seat Sofa" and f["f-lamp"].category == "floor lamp"
    d = write_front_dataset(tmp_path / "d", {"h": data})
    (d["future"] / "model_info.json").unlink()  # without it the house file's own words decide
    rec = load_front_house(d["front"] / "h.json", _section(d, missing="skip"))
    assert [m["category"] for m in rec.meta["lamps"]] == ["floor lamp"]
    assert rec.meta["skipped_count"] == 3  # the pendant, the ceiling lamp and the table have no words of their own
    assert any("no category for model pendant-0003" in r for r in rec.meta["skipped"])


def test_real_3dfuture_models_when_fetched() -> None:
    """The six real models the 3D-FUTURE toolbox publishes (scripts/fetch_3dfront_samples.sh; not committed)."""
    import os

    from svlight.scenes.threedfront.catalogue import read_model
    from svlight.scenes.threedfront.units import model_scale

    root = os.environ.get("SVLIGHT_3DFRONT_SAMPLES", "")
    future = Path(root) / "3D-FUTURE-model"
    if not root or not (future / "598194f0-6b03-4e15-a76a-683b43a55f09").is_dir():
        pytest.skip("set SVLIGHT_3DFRONT_SAMPLES to the folder scripts/fetch_3dfront_samples.sh wrote")
    table = json.loads((future / "model_info_toolbox.json").read_text())
    scaled = {}
    real = ("0e0c9349-3e73-4623-bee0-feb9cab75dd8", "1c992756-170b-4f94-aaac-788c02cfb649",
            "598194f0-6b03-4e15-a76a-683b43a55f09", "79c5f514-a006-4e6d-a66f-8d4009cdedfb",
            "84e2d46f-02fd-4503-99b4-d8abf7f6ea8b", "d3eb636c-fd8e-4fcb-a102-49812171f23a")
    for d in (future / jid for jid in real):
        parts = read_model(future, d.name)
        v = np.concatenate([p.vertices for p in parts])
        assert np.isfinite(v).all() and all(p.uvs is not None for p in parts)
        box = (table.get(d.name) or {}).get("boundingBox")
        size = None if box is None else (box["xLen"] / 100, box["zLen"] / 100, box["yLen"] / 100)
        scaled[d.name[:8]] = model_scale(np.ptp(v, axis=0), size)[0]
    assert scaled == {"0e0c9349": 1.0, "1c992756": 1.0, "598194f0": 0.01, "79c5f514": 1.0, "84e2d46f": 1.0,
                      "d3eb636c": 1.0}
    glass = [p.name for p in read_model(future, "d3eb636c-fd8e-4fcb-a102-49812171f23a")]
    assert "glass_001" in glass


def test_orientation_rules_on_their_own() -> None:
    from svlight.scenes.threedfront.orient import Footprint, orient_faces

    # A 4 x 3 room's floor; a wall quad at z = 0 wound to face -z (out of the room) is turned to +z.
    floor = Footprint(np.array([[[0, 0], [4, 0], [4, 3]], [[0, 0], [4, 3], [0, 3]]], float))
    wall = np.array([[0, 0, 0], [0, 2.6, 0], [4, 2.6, 0], [4, 0, 0]], float)
    faces = np.array([[0, 1, 2], [0, 2, 3]])
    out, flipped = orient_faces(wall, faces, "into_room", floor, (0.0, 2.6))
    n, _ = face_normals(wall, out)
    assert flipped == 2 and np.all(n[:, 2] > 0.99)
    # An outer face (no floor on either side) of WallOuter faces away from the room's centre.
    outer = wall - np.array([0, 0, 0.2])
    out, _ = orient_faces(outer, faces[:, ::-1], "into_room", floor, (0.0, 2.6), outward=True)
    assert np.all(face_normals(outer, out)[0][:, 2] < -0.99)
    # A flat face of a wall: up below mid-height (a sill), down above it (a beam's underside).
    sill = np.array([[0, 0.9, 0], [0, 0.9, 0.2], [1, 0.9, 0.2]], float)
    head = sill + np.array([0, 1.2, 0])
    assert face_normals(sill, orient_faces(sill, np.array([[0, 2, 1]]), "into_room", floor, (0, 2.6))[0])[0][0, 1] > 0
    assert face_normals(head, orient_faces(head, np.array([[0, 1, 2]]), "into_room", floor, (0, 2.6))[0])[0][0, 1] < 0
    with pytest.raises(ValueError, match="unknown orientation rule"):
        orient_faces(wall, faces, "sideways")


def test_a_coffered_ceilings_steps_face_into_the_room() -> None:
    # Real Ceiling / CustomizedCeiling meshes of 3D-FRONT houses are coffers: a dropped band at
    # 2.6 m round a recess at 2.8 m, joined by upright step faces (about half of their faces in
    # the 12 published houses measured). Flat faces face down; the steps face the room's centre,
    # where they are seen from (the record's winding is what exports and one-sided emitters read).
    from svlight.scenes.threedfront.checks import house_checks
    from svlight.scenes.threedfront.orient import Footprint, orient_faces

    floor = Footprint(np.array([[[0, 0], [4, 0], [4, 3]], [[0, 0], [4, 3], [0, 3]]], float))
    x0, x1, z0, z1, lo, hi = 0.5, 3.5, 0.5, 2.5, 2.6, 2.8
    v = np.array([[x0, lo, z0], [x1, lo, z0], [x1, lo, z1], [x0, lo, z1],
                  [x0, hi, z0], [x1, hi, z0], [x1, hi, z1], [x0, hi, z1]], float)
    steps = np.array([[0, 1, 5], [0, 5, 4], [1, 2, 6], [1, 6, 5], [2, 3, 7], [2, 7, 6], [3, 0, 4], [3, 4, 7]])
    recess = np.array([[4, 5, 6], [4, 6, 7]])
    faces = np.concatenate([steps[::2, ::-1], steps[1::2], recess])  # mixed winding, as in the files
    out, _ = orient_faces(v, faces, "down", floor, (0.0, hi))
    n, _ = face_normals(v, out)
    c = v[out].mean(axis=1)
    assert np.all(n[-2:, 1] < -0.99)
    towards = np.einsum("ij,ij->i", n[:8][:, [0, 2]], np.array([2.0, 1.5]) - c[:8][:, [0, 2]])
    assert np.all(towards > 0)
    floor_v = np.array([[0, 0, 0], [4, 0, 0], [4, 0, 3], [0, 0, 3]], float)
    shapes = [Shape(name="r/Floor/f", label="floor", room=0, vertices=floor_v.astype(np.float32),
                    faces=np.array([[0, 2, 1], [0, 3, 2]], np.int32)),
              Shape(name="r/Ceiling/c", label="ceiling", room=0, vertices=v.astype(np.float32),
                    faces=out.astype(np.int32))]
    checks = house_checks(SceneRecord(house_id="c", source="3dfront", shapes=shapes, rooms=[]))
    assert checks["ceiling_down"] == 1.0 and checks["ceiling_faces"] == 2
    assert checks["steps_into_room"] == 1.0 and checks["step_faces"] == 8
    shapes[1].faces = faces.astype(np.int32)  # as the file wound them: the check sees it
    assert house_checks(SceneRecord(house_id="c", source="3dfront", shapes=shapes, rooms=[]))["steps_into_room"] == 0.5


def test_bay_panes_are_told_from_frames_by_size_and_connection() -> None:
    from svlight.scenes.threedfront.openings import bay_panes, opening_portal

    def quads(qs):
        v, f = [], []
        for p0, u, w in qs:
            p0, u, w = (np.asarray(a, float) for a in (p0, u, w))
            b = len(v)
            v += [p0, p0 + u, p0 + u + w, p0 + w]
            f += [[b, b + 1, b + 2], [b, b + 2, b + 3]]
        return np.array(v), np.array(f)

    # One plane holds a pane and, apart from it, two crossing strips: the strips stay frames.
    v, f = quads([((0, 0.5, 0), (0, 0, 1.0), (0, 1.5, 0)),  # pane, 1.0 x 1.5 m
                  ((0, 0.5, 2.0), (0, 0, 0.05), (0, 1.5, 0)),  # mullion 5 cm wide
                  ((0, 1.2, 1.5), (0, 0, 1.0), (0, 0.05, 0))])  # transom 5 cm high, crossing it
    assert bay_panes(v, f).tolist() == [True, True, False, False, False, False]
    # Tiny reveals span no opening; a window's give a quad across it.
    tiny, tf = quads([((0, 0, 0), (0.1, 0, 0), (0, 0.1, 0))])
    assert opening_portal(tiny, tf) is None


def test_a_door_to_the_outside_gets_a_portal_an_inner_one_does_not(tmp_path: Path) -> None:
    from threedfront_fixtures import _mesh_entry

    data = house_json()
    z0, z1, top = 0.5, 1.4, 2.1  # a balcony door through the living room's x = 0 wall (0.2 m thick)
    data["mesh"].append(_mesh_entry("m-door-out", "Door", "mat-door", [
        ((-0.2, 0, z0), (0.2, 0, 0), (0, top, 0)), ((-0.2, 0, z1), (0, top, 0), (0.2, 0, 0)),
        ((-0.2, top, z0), (0.2, 0, 0), (0, 0, z1 - z0))]))
    data["scene"]["room"][0]["children"].append({"ref": "m-door-out", "instanceid": "mesh/9", "pos": [0, 0, 0],
                                                 "rot": [0, 0, 0, 1], "scale": [1, 1, 1]})
    d = write_front_dataset(tmp_path, {"h": data})
    rec = load_front_house(d["front"] / "h.json", _section(d))
    portals = {s.name.split("/")[-2] for s in rec.shapes if s.label == "window" and s.name.endswith("/opening")}
    assert portals == {"m-window", "m-door-out"}  # not the inner door m-door
    out = next(s for s in rec.shapes if s.name.endswith("m-door-out/opening"))
    assert np.allclose(out.vertices[:, 0], -0.1) and np.allclose(out.vertices.max(0)[[1, 2]], (top, z1))


def test_published_houses_ingest_and_face_right_on_the_default_config(tmp_path: Path) -> None:
    """The must-holds of issue 17 on the real house files scripts/fetch_3dfront_samples.sh copies."""
    import os

    from svlight.scenes.threedfront.checks import house_checks
    from threedfront_fixtures import write_standin_models

    root = Path(os.environ.get("SVLIGHT_3DFRONT_SAMPLES", "") or "/nonexistent")
    files = sorted((root / "3D-FRONT-real").glob("*.json"))
    if not files:
        pytest.skip("set SVLIGHT_3DFRONT_SAMPLES to a folder fetch_3dfront_samples.sh wrote with the houses' clone")
    write_standin_models(root / "3D-FRONT-real", root / "3D-FUTURE-model", tmp_path / "future")
    for f in files:
        data = json.loads(f.read_text())
        rec = load_front_house(f, {"future_path": str(tmp_path / "future")})  # missing = "fail"
        c, m = house_checks(rec), rec.meta
        unpublished = sum(1 for e in data["furniture"] if e.get("valid") is not True)
        assert m["skipped_count"] == 0 and m["unpublished_entries"] == unpublished, f.name
        assert c["floor_up"] >= 0.99 and c["ceiling_down"] >= 0.99 and c["walls_into_room"] >= 0.99, (f.name, c)
        assert c["outside_envelope"] == 0 and c["oversized"] == 0, (f.name, c)
        assert c["lamps_below_ceiling"] == c["lamps"], (f.name, c)
        assert all(np.isfinite(s.vertices).all() for s in rec.shapes)


def test_overlays_on_the_shell_are_lifted_off_it_towards_the_room(tmp_path: Path) -> None:
    # Real files lay customised feature walls, customised ceilings, baseboards and door pockets
    # coplanar with the shell behind them (140 m² within 1 mm in one published house; 3 m² left
    # after the lift): the two surfaces would z-fight. The overlay ends up OVERLAY_M in front.
    from svlight.scenes.threedfront.orient import OVERLAY_M
    from threedfront_fixtures import _mesh_entry

    data = house_json("overlay")
    panel = _mesh_entry("m-feature", "CustomizedFeatureWall", "mat-wall", [((1, 0.5, 3), (0, 1.5, 0), (2, 0, 0))])
    data["mesh"].append(panel)
    data["scene"]["room"][0]["children"].append(
        {"ref": "m-feature", "instanceid": "mesh/9", "pos": [0, 0, 0], "rot": [0, 0, 0, 1], "scale": [1, 1, 1]})
    d = write_front_dataset(tmp_path, {"h": data})
    rec = load_front_house(d["front"] / "h.json", _section(d))
    (shape,) = [s for s in rec.shapes if s.name.endswith("m-feature")]
    wall = next(s for s in rec.shapes if s.name.endswith("m-wall-lr"))
    assert np.allclose(shape.vertices[:, 2], 3.0 - OVERLAY_M, atol=1e-6)  # into the room (z < 3)
    assert np.isclose(wall.vertices[:, 2].max(), 3.0)  # the shell stays where it is
    n, _ = face_normals(shape.vertices, shape.faces)
    assert np.all(n[:, 2] < -0.99)  # and faces the room
